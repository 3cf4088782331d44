#include "pebbledem/study/curve.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include <fmt/format.h>
#include <Eigen/Dense>

#include "pebbledem/core/config.h"
#include "pebbledem/core/csv.h"
#include "pebbledem/core/error.h"
#include "study_tables.h"

namespace pebbledem::study {
namespace fs = std::filesystem;

namespace {

// Table 1 of the paper (reference/paper.md), x strain in %, y pressure in kPa.
constexpr Polynomial5 kPaperLaboratory{{0.02614, -0.1935, -0.02807, 3.908, -2.677, 0.6594}};
constexpr Polynomial5 kPaperSimulation1{{0.1836, -2.635, 13.05, -24.02, 18.15, -2.664}};
constexpr Polynomial5 kPaperSimulation2{{0.06367, -0.8841, 4.241, -5.78, 3.305, -0.1568}};
constexpr double kPaperFinalStrainPercent = 5.65;

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

ReferenceCurve FromPolynomial(std::string name, const Polynomial5& p, double lo, double hi) {
  ReferenceCurve r;
  r.name = std::move(name);
  r.polynomial = p;
  r.pressure_kPa = [p](double x) { return p(x); };
  r.min_strain_percent = lo;
  r.max_strain_percent = hi;
  return r;
}

ReferenceCurve FromCsv(const fs::path& file) {
  const NumericTable table = ReadNumericCsv(file);
  std::size_t strain = table.columns.size();
  std::size_t pressure = table.columns.size();
  for (std::size_t i = 0; i < table.columns.size(); ++i) {
    const std::string c = Lower(table.columns[i]);
    if (strain == table.columns.size() && c.find("strain") != std::string::npos) strain = i;
    if (pressure == table.columns.size() && c.find("pressure") != std::string::npos) pressure = i;
  }
  if (strain == table.columns.size() || pressure == table.columns.size()) {
    throw Error::BadField(file.string(),
                          "header",
                          "expected a strain column and a pressure column (e.g. strain_percent, "
                          "pressure_kPa)");
  }
  Curve curve;
  for (std::size_t r = 0; r < table.rows.size(); ++r) {
    const double x = table.rows[r][strain];
    const double y = table.rows[r][pressure];
    if (!std::isfinite(x) || !std::isfinite(y)) {
      throw Error::BadField(file.string(),
                            fmt::format("row {}", r + 2),
                            "expected a number in both the strain and the pressure column");
    }
    if (!curve.strain_percent.empty() && x <= curve.strain_percent.back()) {
      throw Error::BadValue(file.string(),
                            fmt::format("row {} {}", r + 2, table.columns[strain]),
                            fmt::format("{}", x),
                            "strains increasing from row to row");
    }
    curve.strain_percent.push_back(x);
    curve.pressure_kPa.push_back(y);
  }
  if (curve.strain_percent.size() < 2) {
    throw Error::BadFile(file.string(), "expected at least two rows of strain and pressure");
  }
  ReferenceCurve ref;
  ref.name = file.string();
  ref.min_strain_percent = curve.MinStrain();
  ref.max_strain_percent = curve.MaxStrain();
  if (curve.strain_percent.size() >= 6) ref.polynomial = FitPolynomial5(curve);
  ref.pressure_kPa = [curve](double x) { return curve.At(x); };
  return ref;
}

ReferenceCurve FromToml(const fs::path& file) {
  ConfigReader config = ConfigReader::FromFile(file);
  const std::vector<double> a = config.NumberList("coefficients", {});
  if (a.size() != 6) {
    throw Error::BadField(file.string(),
                          "coefficients",
                          fmt::format("has {} numbers: expected the six of eq. (5), a1 (x^5) to "
                                      "a6 (constant)",
                                      a.size()));
  }
  const double lo = config.Number("min_strain_percent", 0.0, Range::NonNegative());
  const double hi =
      config.Number("max_strain_percent", kPaperFinalStrainPercent, Range::Positive());
  if (hi <= lo) {
    throw Error::BadValue(
        file.string(), "max_strain_percent", fmt::format("{}", hi), "more than min_strain_percent");
  }
  config.RejectUnknownKeys();
  Polynomial5 p;
  std::copy(a.begin(), a.end(), p.a.begin());
  return FromPolynomial(file.string(), p, lo, hi);
}

}  // namespace

double Curve::Peak() const {
  return pressure_kPa.empty() ? 0.0 : *std::max_element(pressure_kPa.begin(), pressure_kPa.end());
}

double Curve::At(double x) const {
  if (x <= strain_percent.front()) return pressure_kPa.front();
  if (x >= strain_percent.back()) return pressure_kPa.back();
  const auto it = std::upper_bound(strain_percent.begin(), strain_percent.end(), x);
  const std::size_t i = static_cast<std::size_t>(it - strain_percent.begin());
  const double t = (x - strain_percent[i - 1]) / (strain_percent[i] - strain_percent[i - 1]);
  return pressure_kPa[i - 1] + t * (pressure_kPa[i] - pressure_kPa[i - 1]);
}

double Polynomial5::operator()(double x) const {
  double y = 0.0;
  for (double c : a) y = y * x + c;  // Horner, a1 first
  return y;
}

Polynomial5 FitPolynomial5(const Curve& curve) {
  const std::size_t n = curve.strain_percent.size();
  if (n < 6) {
    throw Error(fmt::format("an eq. (5) fit needs at least 6 points of the curve, got {}", n));
  }
  Eigen::MatrixXd v(static_cast<Eigen::Index>(n), 6);
  Eigen::VectorXd y(static_cast<Eigen::Index>(n));
  for (std::size_t i = 0; i < n; ++i) {
    const auto r = static_cast<Eigen::Index>(i);
    double power = 1.0;
    for (int j = 5; j >= 0; --j) {
      v(r, j) = power;
      power *= curve.strain_percent[i];
    }
    y(r) = curve.pressure_kPa[i];
  }
  const Eigen::VectorXd a = v.colPivHouseholderQr().solve(y);
  Polynomial5 p;
  for (int j = 0; j < 6; ++j) p.a[static_cast<std::size_t>(j)] = a(j);
  return p;
}

ReferenceCurve PaperLaboratoryReference() {
  return FromPolynomial("paper-laboratory", kPaperLaboratory, 0.0, kPaperFinalStrainPercent);
}

ReferenceCurve PaperSimulationReference(int which) {
  return FromPolynomial(fmt::format("paper-simulation-{}", which),
                        which == 1 ? kPaperSimulation1 : kPaperSimulation2,
                        0.0,
                        kPaperFinalStrainPercent);
}

ReferenceCurve LoadReference(std::string_view spec) {
  if (spec == "paper" || spec == "paper-laboratory") return PaperLaboratoryReference();
  const fs::path file(spec);
  const std::string ext = Lower(file.extension().string());
  if (ext == ".csv") return FromCsv(file);
  if (ext == ".toml") return FromToml(file);
  throw Error::BadValue("--reference",
                        "reference",
                        std::string(spec),
                        "\"paper\", a .csv file of strain and pressure, or a .toml file with "
                        "eq. (5) coefficients");
}

std::size_t NumericTable::Column(std::string_view name) const {
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (columns[i] == name) return i;
  }
  throw Error::BadField(source, name, "no such column in the header");
}

std::vector<double> NumericTable::Values(std::string_view name) const {
  const std::size_t c = Column(name);
  std::vector<double> out;
  out.reserve(rows.size());
  for (const auto& row : rows) out.push_back(row[c]);
  return out;
}

std::vector<std::string> NumericTable::Words(std::string_view name) const {
  for (const auto& [column, cells] : words) {
    if (columns[column] == name) return cells;
  }
  return {};
}

NumericTable ReadNumericCsv(const fs::path& file, const std::vector<std::string>& text_columns) {
  std::ifstream in(file);
  if (!in) throw Error::BadFile(file.string(), "cannot be read (expected a CSV file)");
  NumericTable table;
  table.source = file.string();
  int line_number = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::string trimmed = Trim(line);
    if (trimmed.empty() || trimmed.front() == '#') continue;
    std::vector<std::string> cells = SplitCsvLine(line);
    if (table.columns.empty()) {
      table.columns = std::move(cells);
      for (std::size_t i = 0; i < table.columns.size(); ++i) {
        if (std::find(text_columns.begin(), text_columns.end(), table.columns[i]) !=
            text_columns.end()) {
          table.words.emplace_back(i, std::vector<std::string>{});
        }
      }
      continue;
    }
    if (cells.size() != table.columns.size()) {
      throw Error::BadField(file.string(),
                            fmt::format("line {}", line_number),
                            fmt::format("has {} values: expected {}, one per header column",
                                        cells.size(),
                                        table.columns.size()));
    }
    for (auto& [column, words] : table.words) words.push_back(cells[column]);
    std::vector<double> row;
    row.reserve(cells.size());
    for (std::size_t i = 0; i < cells.size(); ++i) {
      const bool word = std::any_of(
          table.words.begin(), table.words.end(), [i](const auto& w) { return w.first == i; });
      if (cells[i].empty() || word) {
        // An empty cell: no value (e.g. a ratio with a zero divisor); or a word.
        row.push_back(std::numeric_limits<double>::quiet_NaN());
        continue;
      }
      const std::optional<double> v = ParseFiniteNumber(cells[i]);
      if (!v) {
        throw Error::BadValue(file.string(),
                              fmt::format("line {} {}", line_number, table.columns[i]),
                              cells[i],
                              "a finite number");
      }
      row.push_back(*v);
    }
    table.rows.push_back(std::move(row));
  }
  if (table.columns.empty()) throw Error::BadFile(file.string(), "is empty: expected a header");
  return table;
}

Curve ReadPressureStrain(const fs::path& run_folder) {
  const NumericTable table = ReadNumericCsv(run_folder / "pressure_strain.csv");
  Curve curve;
  curve.strain_percent = table.Values("strain_percent");
  curve.pressure_kPa = table.Values("pressure_kPa");
  if (curve.strain_percent.empty()) {
    throw Error::BadFile(table.source, "has no rows: the run did not reach the compression");
  }
  for (std::size_t i = 0; i < curve.strain_percent.size(); ++i) {
    const bool increasing = i == 0 || curve.strain_percent[i] > curve.strain_percent[i - 1];
    if (!std::isfinite(curve.strain_percent[i]) || !std::isfinite(curve.pressure_kPa[i]) ||
        !increasing) {
      throw Error::BadField(table.source,
                            fmt::format("row {}", i + 2),
                            "expected increasing strains and a pressure in every row");
    }
  }
  return curve;
}

double Rmse(const std::function<double(double)>& f,
            const std::function<double(double)>& g,
            double lo,
            double hi,
            double step) {
  if (!(hi > lo) || !(step > 0.0)) {
    throw Error(fmt::format(
        "RMSE over [{}, {}] % strain with step {}: the curves have no common range", lo, hi, step));
  }
  // Both ends included; the last interval may be shorter than the step by rounding only.
  const auto intervals = static_cast<long>(std::llround((hi - lo) / step));
  const long n = std::max(intervals, 1L) + 1;
  double sum = 0.0;
  for (long i = 0; i < n; ++i) {
    const double x = lo + (hi - lo) * static_cast<double>(i) / static_cast<double>(n - 1);
    const double d = f(x) - g(x);
    sum += d * d;
  }
  return std::sqrt(sum / static_cast<double>(n));
}

double Rmse(const Curve& simulated, const ReferenceCurve& reference, double step) {
  const double lo = std::max(simulated.MinStrain(), reference.min_strain_percent);
  const double hi = std::min(simulated.MaxStrain(), reference.max_strain_percent);
  return Rmse(
      [&simulated](double x) { return simulated.At(x); }, reference.pressure_kPa, lo, hi, step);
}

}  // namespace pebbledem::study
