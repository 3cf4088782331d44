#pragma once
// The one reader of the CSV files a run, library or study folder holds (pressure_strain.csv,
// calibration.csv, the micro-analysis tables, summary.csv), and of a user's reference curve:
// the cells of each line as text. Numbers and columns are the caller's (study's NumericTable,
// the report's columns).
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace pebbledem {

// A cell (or any text) that is wholly a finite number, as std::stod reads one ("1e-3", "-2.5");
// nothing for anything else ("", "1.2x", "nan", "inf", out of range). The one number parser of
// the CSV tables' readers and the command line.
std::optional<double> ParseFiniteNumber(std::string_view text);

// One line split into its cells: a cell in double quotes may hold commas and doubled quotes
// (RFC 4180, as summary.csv's photo_set paths are written); an unquoted cell is trimmed of the
// blanks around it; a trailing comma ends in an empty cell; a '\r' at the end (a file saved on
// Windows) is dropped.
std::vector<std::string> SplitCsvLine(std::string_view line);

// The file's lines that are not empty, each split. Throws pebbledem::Error naming the file when
// it cannot be read.
std::vector<std::vector<std::string>> ReadCsvCells(const std::filesystem::path& file);

// `earlier`'s lines, then `added`'s without its header line (the same table's columns): a
// library's table with the rows of the pebbles `process --add` brings.
std::string AppendCsvRows(const std::string& earlier, const std::string& added);

}  // namespace pebbledem
