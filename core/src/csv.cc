#include "pebbledem/core/csv.h"

#include <cctype>
#include <cmath>
#include <exception>
#include <fstream>

#include "pebbledem/core/error.h"

namespace pebbledem {
namespace {

std::string Trimmed(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}

}  // namespace

std::optional<double> ParseFiniteNumber(std::string_view text) {
  const std::string s(text);
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(s, &used);
  } catch (const std::exception&) {
    return std::nullopt;
  }
  if (used == 0 || used != s.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::vector<std::string> SplitCsvLine(std::string_view line) {
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  std::vector<std::string> cells(1);
  std::vector<bool> quoted_cell(1, false);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        cells.back() += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        cells.back() += c;
      }
    } else if (c == '"') {
      quoted = true;
      quoted_cell.back() = true;
    } else if (c == ',') {
      cells.emplace_back();
      quoted_cell.push_back(false);
    } else {
      cells.back() += c;
    }
  }
  for (std::size_t k = 0; k < cells.size(); ++k) {
    if (!quoted_cell[k]) cells[k] = Trimmed(cells[k]);
  }
  return cells;
}

std::vector<std::vector<std::string>> ReadCsvCells(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error::BadFile(file.string(), "cannot be read (expected a CSV file)");
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    rows.push_back(SplitCsvLine(line));
  }
  if (in.bad()) throw Error::BadFile(file.string(), "cannot be read (expected a CSV file)");
  return rows;
}

std::string AppendCsvRows(const std::string& earlier, const std::string& added) {
  const std::size_t header_end = added.find('\n');
  return earlier + (header_end == std::string::npos ? std::string() : added.substr(header_end + 1));
}

}  // namespace pebbledem
