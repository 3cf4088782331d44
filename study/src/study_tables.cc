#include "study_tables.h"

#include <cctype>
#include <cmath>
#include <fstream>
#include <map>

#include <fmt/format.h>

#include "pebbledem/core/atomic_file.h"
#include "pebbledem/core/error.h"

namespace pebbledem::study {
namespace fs = std::filesystem;

namespace {

// Section 3.2 and Table 2 of the paper (reference/paper.md).
constexpr double kPaperRatios[3] = {1.1, 1.3, 1.5};
constexpr double kPaperPeaks_kPa[3] = {38.80, 17.72, 3.78};
constexpr double kPaperStrains[6] = {0.0, 1.13, 2.26, 3.39, 4.52, 5.65};
constexpr double kPaperTable2[3][3][6] = {
    // tangential
    {{0.0119, 0.0176, 0.0605, 0.1140, 0.1614, 0.1778},
     {0.0169, 0.0234, 0.0479, 0.0831, 0.0987, 0.1367},
     {0.0238, 0.0267, 0.0400, 0.0460, 0.0610, 0.0666}},
    // normal
    {{0.0535, 0.0697, 0.2115, 0.4020, 0.5780, 0.6259},
     {0.0730, 0.0904, 0.1688, 0.2957, 0.3529, 0.4883},
     {0.0949, 0.1042, 0.1456, 0.1613, 0.2137, 0.2331}},
    // resultant
    {{0.0551, 0.0722, 0.2210, 0.4198, 0.6032, 0.6538},
     {0.0752, 0.0938, 0.1763, 0.3086, 0.3684, 0.5097},
     {0.0983, 0.1080, 0.1517, 0.1685, 0.2233, 0.2436}}};
constexpr const char* kTable2Columns[3] = {
    "mean_tangential_N", "mean_normal_N", "mean_resultant_N"};
constexpr const char* kTable2Names[3] = {
    "mean tangential force", "mean normal force", "mean resultant force"};
constexpr double kPaperShareTangential = 0.08;  // section 3.2: ~8 % of the squared resultant
constexpr double kPaperShareNormal = 0.92;

std::vector<std::string> Lines(const fs::path& file) {
  std::ifstream in(file);
  std::vector<std::string> out;
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (!line.empty()) out.push_back(line);
  }
  return out;
}

}  // namespace

std::vector<std::pair<double, double>> PaperSizeStudyPeaks() {
  std::vector<std::pair<double, double>> out;
  for (int k = 0; k < 3; ++k) out.emplace_back(kPaperRatios[k], kPaperPeaks_kPa[k]);
  return out;
}

std::string Trim(std::string_view s) {
  std::size_t b = 0;
  std::size_t e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return std::string(s.substr(b, e - b));
}

double Mean(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return v.empty() ? std::nan("") : s / static_cast<double>(v.size());
}

double StandardDeviation(const std::vector<double>& v) {
  if (v.size() < 2) return 0.0;
  const double m = Mean(v);
  double s = 0.0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size() - 1));
}

std::string FormatNumber(double v) {
  return std::isfinite(v) ? fmt::format("{:.6g}", v) : "";
}

std::string CsvCell(std::string_view text) {
  if (text.find_first_of(",\"\n") == std::string_view::npos) return std::string(text);
  std::string out = "\"";
  for (char c : text) {
    if (c == '"') out += '"';
    out += c == '\n' ? ' ' : c;
  }
  return out + "\"";
}

std::string SummaryTable(const std::string& key, const std::vector<RunOutcome>& outcomes) {
  std::vector<std::string> order;
  std::map<std::string, std::vector<const RunOutcome*>> by_value;
  for (const RunOutcome& o : outcomes) {
    if (by_value.find(o.spec.value) == by_value.end()) order.push_back(o.spec.value);
    by_value[o.spec.value].push_back(&o);
  }
  std::string out = fmt::format(
      "{},runs,valid,peak_mean_kPa,peak_std_kPa,peak_min_kPa,peak_max_kPa,"
      "final_share_tangential_sq,final_share_normal_sq,peak_friction_angle_mean_deg\n",
      key);
  for (const std::string& value : order) {
    std::vector<double> peaks;
    std::vector<double> share_t;
    std::vector<double> share_n;
    std::vector<double> angles;
    for (const RunOutcome* o : by_value[value]) {
      if (!o->finished || !o->valid) continue;  // the means are of valid runs only
      peaks.push_back(o->peak_kPa);
      if (std::isfinite(o->peak_friction_angle_deg)) angles.push_back(o->peak_friction_angle_deg);
      const fs::path table2 = o->folder / "contact_forces.csv";
      if (fs::exists(table2)) {
        const NumericTable t = ReadNumericCsv(table2);
        if (!t.rows.empty()) {
          share_t.push_back(t.rows.back()[t.Column("share_tangential_sq")]);
          share_n.push_back(t.rows.back()[t.Column("share_normal_sq")]);
        }
      }
    }
    const auto [lo, hi] = peaks.empty() ? std::pair{std::nan(""), std::nan("")}
                                        : std::pair{*std::min_element(peaks.begin(), peaks.end()),
                                                    *std::max_element(peaks.begin(), peaks.end())};
    out += fmt::format("{},{},{},{},{},{},{},{},{},{}\n",
                       CsvCell(value),
                       by_value[value].size(),
                       peaks.size(),
                       FormatNumber(Mean(peaks)),
                       peaks.empty() ? "" : FormatNumber(StandardDeviation(peaks)),
                       FormatNumber(lo),
                       FormatNumber(hi),
                       FormatNumber(Mean(share_t)),
                       FormatNumber(Mean(share_n)),
                       FormatNumber(Mean(angles)));
  }
  return out;
}

std::string CurvesTable(const std::string& key, const std::vector<RunOutcome>& outcomes) {
  std::string out = fmt::format("{},seed,strain_percent,pressure_kPa\n", key);
  for (const RunOutcome& o : outcomes) {
    if (!o.finished) continue;
    for (std::size_t i = 0; i < o.curve.strain_percent.size(); ++i) {
      out += fmt::format("{},{},{:.6g},{:.6g}\n",
                         CsvCell(o.spec.value),
                         o.spec.seed,
                         o.curve.strain_percent[i],
                         o.curve.pressure_kPa[i]);
    }
  }
  return out;
}

std::string ConcatenatedRunTables(const std::string& key,
                                  const std::vector<RunOutcome>& outcomes,
                                  const std::vector<std::string>& files,
                                  const std::vector<double>& strains) {
  std::string header;
  std::string rows;
  for (const RunOutcome& o : outcomes) {
    if (!o.finished) continue;
    for (std::size_t f = 0; f < files.size(); ++f) {
      const std::vector<std::string> lines = Lines(o.folder / files[f]);
      if (lines.empty()) continue;
      std::string prefix = fmt::format("{},{},", CsvCell(o.spec.value), o.spec.seed);
      std::string head_prefix = key + ",seed,";
      if (!strains.empty()) {
        prefix += fmt::format("{},", strains[f]);
        head_prefix += "strain_percent,";
      }
      if (header.empty()) header = head_prefix + lines.front() + "\n";
      for (std::size_t i = 1; i < lines.size(); ++i) rows += prefix + lines[i] + "\n";
    }
  }
  return header.empty() ? key + ",seed\n" : header + rows;
}

void WriteComparison(const fs::path& dir,
                     const std::string& title,
                     const std::vector<ComparisonRow>& rows,
                     const std::vector<std::string>& notes) {
  std::string csv = "quantity,condition,unit,paper,pebbledem,pebbledem_over_paper\n";
  std::string md = fmt::format(
      "# {}\n\n| quantity | condition | paper | pebbledem | ratio |\n"
      "|---|---|---|---|---|\n",
      title);
  for (const ComparisonRow& r : rows) {
    const bool have = r.pebbledem.has_value() && std::isfinite(*r.pebbledem);
    const std::string ours = have ? fmt::format("{:.4g}", *r.pebbledem) : "";
    const std::string ratio =
        have && r.paper != 0.0 ? fmt::format("{:.3g}", *r.pebbledem / r.paper) : "";
    csv += fmt::format("{},{},{},{:.6g},{},{}\n",
                       CsvCell(r.quantity),
                       CsvCell(r.condition),
                       CsvCell(r.unit),
                       r.paper,
                       have ? fmt::format("{:.6g}", *r.pebbledem) : "",
                       ratio);
    const std::string unit = r.unit.empty() ? "" : " " + r.unit;
    md += fmt::format("| {} | {} | {:.4g}{} | {} | {} |\n",
                      r.quantity,
                      r.condition,
                      r.paper,
                      unit,
                      have ? ours + unit : "not run",
                      ratio);
  }
  if (!notes.empty()) md += "\n";
  for (const std::string& n : notes) md += "- " + n + "\n";
  WriteTextAtomically(dir / "comparison.csv", csv);
  WriteTextAtomically(dir / "comparison.md", md);
}

void WriteSizeComparison(const fs::path& dir, const std::vector<RunOutcome>& outcomes) {
  std::vector<ComparisonRow> rows;
  // Runs at each of the paper's ratios (every seed).
  std::vector<const RunOutcome*> at[3];
  for (const RunOutcome& o : outcomes) {
    for (int r = 0; r < 3; ++r) {
      if (o.finished && o.valid && std::abs(o.spec.number - kPaperRatios[r]) < 1e-9) {
        at[r].push_back(&o);
      }
    }
  }
  double peak[3];
  for (int r = 0; r < 3; ++r) {
    std::vector<double> peaks;
    for (const RunOutcome* o : at[r]) peaks.push_back(o->peak_kPa);
    peak[r] = Mean(peaks);
    rows.push_back({"peak pressure",
                    fmt::format("size ratio {}", kPaperRatios[r]),
                    kPaperPeaks_kPa[r],
                    peak[r],
                    "kPa"});
  }
  for (int r = 1; r < 3; ++r) {
    rows.push_back({"peak pressure / peak at size ratio 1.1",
                    fmt::format("size ratio {}", kPaperRatios[r]),
                    kPaperPeaks_kPa[r] / kPaperPeaks_kPa[0],
                    peak[r] / peak[0],
                    ""});
  }
  std::vector<double> share_t;
  std::vector<double> share_n;
  for (int r = 0; r < 3; ++r) {
    std::vector<NumericTable> tables;
    for (const RunOutcome* o : at[r]) {
      if (fs::exists(o->folder / "contact_forces.csv")) {
        tables.push_back(ReadNumericCsv(o->folder / "contact_forces.csv"));
      }
    }
    for (int f = 0; f < 3; ++f) {
      for (int s = 0; s < 6; ++s) {
        std::vector<double> values;
        for (const NumericTable& t : tables) {
          for (const auto& row : t.rows) {
            if (std::abs(row[t.Column("strain_percent")] - kPaperStrains[s]) > 1e-6) continue;
            values.push_back(row[t.Column(kTable2Columns[f])]);
            if (f == 0 && s > 0) {
              share_t.push_back(row[t.Column("share_tangential_sq")]);
              share_n.push_back(row[t.Column("share_normal_sq")]);
            }
          }
        }
        rows.push_back(
            {kTable2Names[f],
             fmt::format("size ratio {}, strain {} %", kPaperRatios[r], kPaperStrains[s]),
             kPaperTable2[f][r][s],
             Mean(values),
             "N"});
      }
    }
  }
  rows.push_back({"share of squared tangential force",
                  "all ratios, strain > 0",
                  kPaperShareTangential,
                  Mean(share_t),
                  ""});
  rows.push_back({"share of squared normal force",
                  "all ratios, strain > 0",
                  kPaperShareNormal,
                  Mean(share_n),
                  ""});
  WriteComparison(dir,
                  "Size study against Liu, Liu & Bai (2024), section 3.2 and Table 2",
                  rows,
                  {"pebbledem: the mean over the seeds of the runs at each of the paper's size "
                   "ratios; an empty cell: no run at that ratio.",
                   "The paper's figures are as printed (reference/paper.md); the shares are its "
                   "\"about 8 % / 92 %\"."});
}

}  // namespace pebbledem::study
