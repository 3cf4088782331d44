#include "pebbledem/report/report.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <fmt/format.h>

#include "pebbledem/core/atomic_file.h"
#include "pebbledem/core/error.h"
#include "pebbledem/report/figure.h"
#include "pebbledem/study/curve.h"

namespace pebbledem::report {
namespace fs = std::filesystem;

namespace {

constexpr std::array<const char*, 6> kCheckpoints = {
    "0.00", "1.13", "2.26", "3.39", "4.52", "5.65"};

std::string ReadText(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error::BadFile(file.string(), "cannot be read");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string Escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '&':
        out += "&amp;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

// A CSV file's rows as text cells (quoted cells may hold commas and doubled quotes).
std::vector<std::vector<std::string>> ReadCsvCells(const fs::path& file) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(ReadText(file));
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::vector<std::string> cells(1);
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
      } else if (c == ',') {
        cells.emplace_back();
      } else {
        cells.back() += c;
      }
    }
    rows.push_back(std::move(cells));
  }
  return rows;
}

// A named column of CSV cells as numbers (NaN where a cell is not one). Throws
// pebbledem::Error naming the file if there is no such column.
std::vector<double> NumberColumn(const std::vector<std::vector<std::string>>& rows,
                                 const std::string& name,
                                 const fs::path& file) {
  if (rows.empty()) throw Error::BadFile(file.string(), "is empty: expected a header row");
  const auto& header = rows.front();
  const auto at = std::find(header.begin(), header.end(), name);
  if (at == header.end()) throw Error::BadField(file.string(), name, "no such column");
  const auto c = static_cast<std::size_t>(at - header.begin());
  std::vector<double> out;
  for (std::size_t r = 1; r < rows.size(); ++r) {
    double v = std::nan("");
    if (c < rows[r].size() && !rows[r][c].empty()) {
      char* end = nullptr;
      const double parsed = std::strtod(rows[r][c].c_str(), &end);
      if (end != rows[r][c].c_str() && *end == '\0') v = parsed;
    }
    out.push_back(v);
  }
  return out;
}

std::string HtmlTable(const fs::path& file, const std::string& caption) {
  if (!fs::is_regular_file(file)) return "";
  const auto rows = ReadCsvCells(file);
  if (rows.empty()) return "";
  std::string html = "<table><caption>" + Escape(caption) + " <small>(" +
                     Escape(file.filename().string()) + ")</small></caption>\n<tr>";
  for (const std::string& h : rows.front()) html += "<th>" + Escape(h) + "</th>";
  html += "</tr>\n";
  for (std::size_t r = 1; r < rows.size(); ++r) {
    html += "<tr>";
    for (const std::string& c : rows[r]) html += "<td>" + Escape(c) + "</td>";
    html += "</tr>\n";
  }
  return html + "</table>\n";
}

// An SVG file's markup, without the XML prologue, to place inline.
std::string InlineSvg(const fs::path& svg) {
  std::string text = ReadText(svg);
  const std::size_t start = text.find("<svg");
  return start == std::string::npos ? "" : text.substr(start);
}

struct Page {
  std::string title;
  std::vector<std::string> sections;
  std::vector<fs::path> figures;
};

void AddFigure(Page& page, const Figure& f, const fs::path& folder, const std::string& caption) {
  Draw(f, folder);
  const fs::path svg = folder / (f.name + ".svg");
  page.figures.push_back(svg);
  page.sections.push_back(fmt::format(
      "<figure id=\"{}\">{}<figcaption>{} <small>({}.svg, {}.png)</small></figcaption></figure>\n",
      f.name,
      InlineSvg(svg),
      Escape(caption),
      f.name,
      f.name));
}

// --- a run folder -------------------------------------------------------------------------------

void RunFigures(const fs::path& dir, const fs::path& out, Page& page) {
  const study::Curve curve = study::ReadPressureStrain(dir);
  const study::ReferenceCurve lab = study::PaperLaboratoryReference();
  Figure ps;
  ps.name = "pressure_strain";
  ps.title = "Pressure-strain curve";
  ps.x_label = "strain (%)";
  ps.y_label = "pressure (kPa)";
  ps.series.push_back(
      {"simulated (this run)", curve.strain_percent, curve.pressure_kPa, Style::kLines});
  Series ref{"laboratory (paper, Table 1)", {}, {}, Style::kDashed};
  for (int k = 0; k <= 113; ++k) {
    const double x = lab.max_strain_percent * k / 113.0;
    ref.x.push_back(x);
    ref.y.push_back(lab.pressure_kPa(x));
  }
  ps.series.push_back(std::move(ref));
  const double rmse = study::Rmse(curve, lab);
  ps.notes.push_back(fmt::format("RMSE against the laboratory curve: {:.2f} kPa", rmse));
  ps.notes.push_back(fmt::format("peak {:.2f} kPa", curve.Peak()));
  AddFigure(page,
            ps,
            out,
            "Pressure on the plate against strain, with the paper's laboratory curve "
            "(Figures 6-9 and 19).");

  Figure pdf;
  pdf.name = "force_pdf";
  pdf.title = "Normalised contact forces";
  pdf.x_label = "normal force / mean normal force (-)";
  pdf.y_label = "probability density (-)";
  for (const char* s : kCheckpoints) {
    const fs::path file = dir / fmt::format("force_pdf_{}.csv", s);
    if (!fs::is_regular_file(file)) continue;
    // Columns f_over_mean_from, f_over_mean_to ("inf" for the open last bin), count,
    // probability, probability_density.
    const auto rows = ReadCsvCells(file);
    Series series{fmt::format("strain {} %", s), {}, {}, Style::kLinesPoints};
    for (std::size_t r = 1; r < rows.size(); ++r) {
      if (rows[r].size() < 5 || rows[r][1] == "inf") continue;
      series.x.push_back(0.5 * (std::stod(rows[r][0]) + std::stod(rows[r][1])));
      series.y.push_back(std::stod(rows[r][4]));
    }
    if (!series.x.empty()) pdf.series.push_back(std::move(series));
  }
  if (!pdf.series.empty()) {
    AddFigure(page,
              pdf,
              out,
              "Probability density of normalised contact forces at the "
              "checkpoints (Figures 12, 13, 20).");
  }

  for (const char* plane : {"XOY", "XOZ", "YOZ"}) {
    Figure rose;
    rose.name = fmt::format("rose_{}", plane);
    rose.title = fmt::format("Contact directions, {} plane", plane);
    rose.polar = true;
    for (const char* s : {"3.39", "4.52", "5.65"}) {
      const fs::path file = dir / fmt::format("directions_{}.csv", s);
      if (!fs::is_regular_file(file)) continue;
      const auto rows = ReadCsvCells(file);
      Series petal{fmt::format("strain {} % (share of contacts)", s), {}, {}, Style::kLines};
      double total = 0.0;
      std::vector<std::array<double, 3>> bins;
      for (std::size_t r = 1; r < rows.size(); ++r) {
        if (rows[r].size() < 4 || rows[r][0] != plane) continue;
        const double count = std::stod(rows[r][3]);
        bins.push_back({std::stod(rows[r][1]), std::stod(rows[r][2]), count});
        total += count;
      }
      if (bins.empty() || total <= 0.0) continue;
      double largest = 0.0;
      for (const auto& b : bins) largest = std::max(largest, b[2] / total);
      rose.notes = {fmt::format("largest share {:.3f}", largest)};
      for (const auto& [a0, a1, count] : bins) {  // each bin an arc of its share
        petal.x.insert(petal.x.end(), {a0, a0, a1, a1});
        petal.y.insert(petal.y.end(), {0.0, count / total, count / total, 0.0});
      }
      rose.series.push_back(std::move(petal));
    }
    if (!rose.series.empty()) {
      AddFigure(page,
                rose,
                out,
                fmt::format("Rose diagram of contact directions in the {} plane (Figures 14-18, "
                            "21, 22).",
                            plane));
    }
  }
  page.sections.push_back(HtmlTable(dir / "contact_forces.csv",
                                    "Contact forces at the checkpoints (the paper's Table 2)"));
}

// --- a library ----------------------------------------------------------------------------------

void LibraryFigures(const fs::path& dir, const fs::path& out, Page& page) {
  const fs::path table = dir / "count_table.csv";
  if (fs::is_regular_file(table)) {
    const auto rows = ReadCsvCells(table);
    std::map<std::string, Series> by_clump;
    for (std::size_t r = 1; r < rows.size(); ++r) {
      if (rows[r].size() < 6) continue;
      Series& s = by_clump[rows[r][0]];
      s.title = rows[r][0];
      s.style = Style::kLinesPoints;
      s.x.push_back(std::stod(rows[r][2]));
      s.y.push_back(100.0 * std::stod(rows[r][5]));
    }
    Figure f;
    f.name = "count_error";
    f.title = "Sphere count against volume error";
    f.x_label = "spheres per clump";
    f.y_label = "volume error against the scaled-section solid (%)";
    for (auto& [id, s] : by_clump) f.series.push_back(std::move(s));
    if (!f.series.empty()) {
      AddFigure(
          page, f, out, "Each clump's volume error against its sphere count (count_table.csv).");
    }
  }
  page.sections.push_back(HtmlTable(dir / "clumps.csv", "Clumps"));
  page.sections.push_back(HtmlTable(dir / "validation.csv", "Validation"));
  page.sections.push_back(HtmlTable(dir / "validation_thresholds.csv", "Validation thresholds"));
  // Each clump's picture: its spheres' projections over the detected silhouettes.
  const fs::path pictures = dir / "figures";
  if (fs::is_directory(pictures)) {
    std::vector<fs::path> svgs;
    for (const auto& e : fs::directory_iterator(pictures)) {
      if (e.path().extension() == ".svg") svgs.push_back(e.path());
    }
    std::sort(svgs.begin(), svgs.end());
    for (const fs::path& svg : svgs) {
      page.sections.push_back(fmt::format(
          "<figure class=\"clump\">{}<figcaption>{}: the three views' detected silhouettes and "
          "the clump's projections</figcaption></figure>\n",
          InlineSvg(svg),
          Escape(svg.stem().string())));
    }
  }
}

// --- a study ------------------------------------------------------------------------------------

void StudyFigures(const fs::path& dir, const fs::path& out, Page& page) {
  const fs::path calibration = dir / "calibration.csv";
  if (fs::is_regular_file(calibration)) {
    const auto rows = ReadCsvCells(calibration);
    Figure f;
    f.name = "calibration_rmse";
    f.title = "Calibration: RMSE against friction";
    f.x_label = "friction coefficient (-)";
    f.y_label = "RMSE against the reference curve (kPa)";
    Series runs{"each run", {}, {}, Style::kPoints};
    const auto friction = NumberColumn(rows, "friction", calibration),
               rmse = NumberColumn(rows, "rmse_kPa", calibration);
    std::map<double, std::pair<double, int>> mean;
    for (std::size_t i = 0; i < friction.size(); ++i) {
      if (!std::isfinite(rmse[i])) continue;
      runs.x.push_back(friction[i]);
      runs.y.push_back(rmse[i]);
      mean[friction[i]].first += rmse[i];
      mean[friction[i]].second += 1;
    }
    Series line{"mean over seeds", {}, {}, Style::kLines};
    for (const auto& [x, sum] : mean) {
      line.x.push_back(x);
      line.y.push_back(sum.first / sum.second);
    }
    if (!runs.x.empty()) {
      f.series = {std::move(runs), std::move(line)};
      AddFigure(page, f, out, "RMSE of each run's curve against the reference, by friction.");
    }
    page.sections.push_back(HtmlTable(dir / "calibration_summary.csv", "Calibration summary"));
    page.sections.push_back(
        HtmlTable(dir / "coefficients.csv", "Eq. (5) coefficients (the paper's Table 1)"));
  }
  const fs::path study_csv = dir / "study.csv";
  if (fs::is_regular_file(study_csv)) {
    const auto rows = ReadCsvCells(study_csv);
    const std::string key = rows.empty() ? "" : rows.front().front();
    Figure f;
    f.name = "study_peaks";
    f.title = fmt::format("Peak pressure against {}", key);
    f.x_label = key == "specimen.size_ratio" || key == "size" ? "size ratio (-)" : key;
    f.y_label = "peak pressure (kPa)";
    Series runs{"each run",
                NumberColumn(rows, key, study_csv),
                NumberColumn(rows, "peak_kPa", study_csv),
                Style::kLinesPoints};
    std::vector<double> x, y;
    for (std::size_t i = 0; i < runs.x.size(); ++i) {
      if (std::isfinite(runs.y[i])) {
        x.push_back(runs.x[i]);
        y.push_back(runs.y[i]);
      }
    }
    if (!x.empty()) {
      f.series.push_back({"each run", x, y, Style::kLinesPoints});
      AddFigure(page, f, out, "Each run's peak pressure against the varied key.");
    }
    page.sections.push_back(HtmlTable(dir / "study_summary.csv", "Study summary"));
    page.sections.push_back(
        HtmlTable(dir / "study_contact_forces.csv", "Contact forces of every run (Table 2)"));
  }
  const fs::path comparison = dir / "comparison.csv";
  page.sections.push_back(HtmlTable(comparison, "Beside the paper"));
}

std::string Html(const Page& page) {
  std::string html = fmt::format(R"(<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{}</title>
<style>
body {{ font-family: Helvetica, Arial, sans-serif; margin: 2em auto; max-width: 1100px; color: #222; }}
figure {{ display: inline-block; margin: 1em; vertical-align: top; }}
figure svg {{ max-width: 100%; height: auto; }}
figure.clump svg {{ max-width: 520px; }}
table {{ border-collapse: collapse; margin: 1.5em 0; font-size: 0.85em; }}
caption {{ text-align: left; font-weight: bold; margin-bottom: 0.4em; }}
td, th {{ border: 1px solid #bbb; padding: 0.2em 0.5em; text-align: right; }}
</style></head><body>
<h1>{}</h1>
)",
                                 Escape(page.title),
                                 Escape(page.title));
  for (const std::string& s : page.sections) html += s;
  return html + "</body></html>\n";
}

}  // namespace

std::string_view ToString(FolderKind kind) {
  switch (kind) {
    case FolderKind::kLibrary:
      return "library";
    case FolderKind::kRun:
      return "run";
    case FolderKind::kStudy:
      return "study";
  }
  return "?";
}

FolderKind DetectFolder(const fs::path& dir) {
  if (fs::is_regular_file(dir / "library.json")) return FolderKind::kLibrary;
  if (fs::is_regular_file(dir / "pressure_strain.csv")) return FolderKind::kRun;
  if (fs::is_regular_file(dir / "study.csv") || fs::is_regular_file(dir / "calibration.csv")) {
    return FolderKind::kStudy;
  }
  throw Error::BadFile(dir.string(),
                       "is not a clump library (library.json), a run (pressure_strain.csv) or a "
                       "study (study.csv, calibration.csv)");
}

ReportSummary WriteReport(const fs::path& dir) {
  ReportSummary summary;
  summary.kind = DetectFolder(dir);
  const fs::path out = dir / "figures" / "report";
  Page page;
  page.title = fmt::format("pebbledem {}: {}", ToString(summary.kind), dir.filename().string());
  switch (summary.kind) {
    case FolderKind::kLibrary:
      LibraryFigures(dir, out, page);
      break;
    case FolderKind::kRun:
      RunFigures(dir, out, page);
      break;
    case FolderKind::kStudy:
      StudyFigures(dir, out, page);
      break;
  }
  summary.figures = page.figures;
  summary.html = dir / "report.html";
  WriteTextAtomically(summary.html, Html(page));
  return summary;
}

}  // namespace pebbledem::report
