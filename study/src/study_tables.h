#pragma once
// The tables the study commands write, and the paper's figures they are set beside (private to
// the study library).

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "pebbledem/study/study.h"

namespace pebbledem::study {

// A CSV cell: quoted if it holds a comma, a quote or a line break.
std::string CsvCell(std::string_view text);

// `s` without spaces and tabs at either end.
std::string Trim(std::string_view s);
// The mean (NaN for none) and the sample standard deviation (0 for fewer than two).
double Mean(const std::vector<double>& v);
double StandardDeviation(const std::vector<double>& v);

// "%.6g", or an empty cell for NaN.
std::string FormatNumber(double v);

// Per value of the key (in order of first appearance): runs finished, peak mean, standard
// deviation, min and max, and the final checkpoint's shares of squared forces.
std::string SummaryTable(const std::string& key, const std::vector<RunOutcome>& outcomes);
// Every finished run's curve: key, seed, strain_percent, pressure_kPa.
std::string CurvesTable(const std::string& key, const std::vector<RunOutcome>& outcomes);
// The files named (in each run folder) one after the other, each row prefixed with the key's
// value and the seed, and with strain_percent if `strains` (one per file) is given.
std::string ConcatenatedRunTables(const std::string& key,
                                  const std::vector<RunOutcome>& outcomes,
                                  const std::vector<std::string>& files,
                                  const std::vector<double>& strains);

// One line of a comparison with the paper.
struct ComparisonRow {
  std::string quantity;
  std::string condition;  // "size ratio 1.1, strain 3.39 %", ...
  double paper = 0.0;
  std::optional<double> pebbledem;  // empty: not run in this study
  std::string unit;
};
// comparison.csv and comparison.md in `dir`.
void WriteComparison(const std::filesystem::path& dir,
                     const std::string& title,
                     const std::vector<ComparisonRow>& rows,
                     const std::vector<std::string>& notes);

// The size study (section 3.2) against the paper: peaks, Table 2 and the force shares.
void WriteSizeComparison(const std::filesystem::path& dir, const std::vector<RunOutcome>& outcomes);

}  // namespace pebbledem::study
