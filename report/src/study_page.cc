// A study's or a calibration's page: its curves beside the reference, its RMSE, peaks and tables,
// and its force PDFs and roses at the last strain.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <optional>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "page.h"
#include "pebbledem/core/csv.h"
#include "pebbledem/study/study.h"

namespace pebbledem::report {

namespace {

// The reference curve a calibration was run against, from its calibration.json: the paper's
// laboratory curve, or the file it names if that is still there.
std::optional<study::ReferenceCurve> CalibrationReference(const fs::path& dir) {
  const fs::path file = dir / "calibration.json";
  if (!fs::is_regular_file(file)) return std::nullopt;
  const nlohmann::json j = nlohmann::json::parse(ReadTextFile(file), nullptr, false);
  if (j.is_discarded() || !j.contains("reference") || !j["reference"].contains("name")) {
    return std::nullopt;
  }
  const std::string spec = j["reference"]["name"].get<std::string>();
  if (spec == "paper-laboratory") return study::PaperLaboratoryReference();
  if (!fs::is_regular_file(spec)) return std::nullopt;
  return study::LoadReference(spec);
}

// A study's PDFs and roses at its last strain: one series per key value and seed, from
// study_force_pdf.csv and study_directions.csv (columns key, seed, strain_percent, then as a
// run's files). The paper's Figures 20-22 for the size study.
void StudyPdfAndRoses(const fs::path& dir, const fs::path& out, Page& page) {
  const fs::path pdf_file = dir / "study_force_pdf.csv", rose_file = dir / "study_directions.csv";
  if (!fs::is_regular_file(pdf_file) || !fs::is_regular_file(rose_file)) return;
  const Rows pdf_rows = ReadCsvCells(pdf_file), rose_rows = ReadCsvCells(rose_file);
  if (pdf_rows.size() < 2) return;
  const std::string key = pdf_rows.front().front();
  std::string last;                                       // the largest strain collected
  std::vector<std::pair<std::string, std::string>> runs;  // key value, seed, in file order
  for (std::size_t r = 1; r < pdf_rows.size(); ++r) {
    if (pdf_rows[r].size() < 3) continue;
    if (last.empty() || std::stod(pdf_rows[r][2]) > std::stod(last)) last = pdf_rows[r][2];
    const std::pair<std::string, std::string> run{pdf_rows[r][0], pdf_rows[r][1]};
    if (std::find(runs.begin(), runs.end(), run) == runs.end()) runs.push_back(run);
  }
  const std::string short_key = study::ShortKey(key);
  Figure pdf;
  pdf.name = "study_force_pdf";
  pdf.title = fmt::format("Normalised contact forces at strain {} %, by {}", last, short_key);
  pdf.x_label = "contact force / mean contact force (-)";
  pdf.y_label = "probability density (-)";
  for (const auto& run : runs) {
    const std::string &value = run.first, &seed = run.second;  // named: a lambda captures them
    const auto keep = [&](const Row& row) {
      return row[0] == value && row[1] == seed && row[2] == last;
    };
    Series s = PdfSeries(pdf_rows, 3, keep, fmt::format("{} {} (seed {})", short_key, value, seed));
    if (!s.x.empty()) pdf.series.push_back(std::move(s));
  }
  if (!pdf.series.empty()) {
    AddFigure(page,
              pdf,
              out,
              fmt::format("Probability density of normalised contact forces at {} % for each "
                          "run (Figure 20 for the size study).",
                          last));
  }
  AddRoses(
      page,
      out,
      "study_rose_",
      fmt::format(" at strain {} %, by {}", last, short_key),
      [&](const std::string& plane, double& largest) {
        std::vector<Series> petals;
        for (const auto& run : runs) {
          const std::string &value = run.first, &seed = run.second;
          const auto keep = [&](const Row& row) {
            return row[0] == value && row[1] == seed && row[2] == last;
          };
          petals.push_back(RosePetal(rose_rows,
                                     3,
                                     plane,
                                     keep,
                                     fmt::format("{} {} (seed {})", short_key, value, seed),
                                     largest));
        }
        return petals;
      },
      [&](const std::string& plane) {
        return fmt::format(
            "Contact directions in the {} plane at {} % for each run (Figures 21 and 22 for the "
            "size study).",
            plane,
            last);
      });
}

}  // namespace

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
      // RMSEs spanning a decade or more (20 kPa near the fit, over 1 MPa where the bed locks)
      // on a log axis, so the minimum is not flattened against the axis.
      const auto [low, high] = std::minmax_element(runs.y.begin(), runs.y.end());
      f.log_y = *low > 0.0 && *high > 10.0 * *low;
      f.series = {std::move(runs), std::move(line)};
      AddFigure(page, f, out, "RMSE of each run's curve against the reference, by friction.");
    }
    // Every finished run's curve with the reference (the paper's Figures 6-9).
    Figure curves = CurvesFigure("calibration_curves", "Pressure-strain curve of every run");
    const std::size_t c_run = ColumnIndex(rows, "run", calibration),
                      c_status = ColumnIndex(rows, "status", calibration),
                      c_seed = ColumnIndex(rows, "seed", calibration),
                      c_friction = ColumnIndex(rows, "friction", calibration);
    for (std::size_t r = 1; r < rows.size(); ++r) {
      const Row& row = rows[r];
      if (row.size() <= std::max({c_run, c_status, c_seed, c_friction})) continue;
      if (row[c_status] != "finished" ||
          !fs::is_regular_file(dir / row[c_run] / "pressure_strain.csv")) {
        continue;
      }
      const study::Curve curve = study::ReadPressureStrain(dir / row[c_run]);
      curves.series.push_back({fmt::format("friction {} (seed {})", row[c_friction], row[c_seed]),
                               curve.strain_percent,
                               curve.pressure_kPa,
                               Style::kLines});
    }
    if (!curves.series.empty()) {
      if (const auto reference = CalibrationReference(dir)) {
        Series ref = ReferenceSeries(*reference,
                                     reference->name == "paper-laboratory"
                                         ? "laboratory (paper, Table 1)"
                                         : "reference: " + reference->name);
        ref.color = "#000000";
        curves.series.push_back(std::move(ref));
      }
      AddFigure(page,
                curves,
                out,
                "Each run's pressure-strain curve with the reference it was calibrated against "
                "(Figures 6-9).");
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
    f.title = fmt::format("Peak pressure against {}", study::ShortKey(key));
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
      if (key == "specimen.size_ratio") {
        Series paper{"paper (section 3.2, Figure 19)", {}, {}, Style::kPoints};
        paper.color = "#000000";
        paper.point_size = 2.0;
        for (const auto& [ratio, peak] : study::PaperSizeStudyPeaks()) {
          paper.x.push_back(ratio);
          paper.y.push_back(peak);
        }
        f.series.push_back(std::move(paper));
      }
      AddFigure(page, f, out, "Each run's peak pressure against the varied key.");
    }
    // Every run's curve (Figure 19 for the size study), from study_curves.csv.
    const fs::path curves_csv = dir / "study_curves.csv";
    if (fs::is_regular_file(curves_csv)) {
      const Rows crows = ReadCsvCells(curves_csv);
      Figure curves = CurvesFigure(
          "study_curves", fmt::format("Pressure-strain curves by {}", study::ShortKey(key)));
      const std::size_t c_strain = ColumnIndex(crows, "strain_percent", curves_csv),
                        c_pressure = ColumnIndex(crows, "pressure_kPa", curves_csv);
      for (std::size_t r = 1; r < crows.size(); ++r) {
        const Row& row = crows[r];
        if (row.size() <= std::max(c_strain, c_pressure)) continue;
        const std::string title =
            fmt::format("{} {} (seed {})", study::ShortKey(key), row[0], row[1]);
        if (curves.series.empty() || curves.series.back().title != title) {
          curves.series.push_back({title, {}, {}, Style::kLines});
        }
        curves.series.back().x.push_back(std::stod(row[c_strain]));
        curves.series.back().y.push_back(std::stod(row[c_pressure]));
      }
      if (!curves.series.empty()) {
        AddFigure(
            page, curves, out, "Each run's pressure-strain curve (Figure 19 for the size study).");
      }
    }
    StudyPdfAndRoses(dir, out, page);
    page.sections.push_back(HtmlTable(dir / "study_summary.csv", "Study summary"));
    page.sections.push_back(
        HtmlTable(dir / "study_contact_forces.csv", "Contact forces of every run (Table 2)"));
  }
  const fs::path comparison = dir / "comparison.csv";
  page.sections.push_back(HtmlTable(comparison, "Beside the paper"));
}

}  // namespace pebbledem::report
