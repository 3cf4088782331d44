// A run folder's page: its verdict first, the pressure-strain curve beside the laboratory's, the
// force PDFs, roses, force chains and velocities at each checkpoint, the tables.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <optional>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "page.h"
#include "pebbledem/core/csv.h"
#include "pebbledem/core/error.h"
#include "pebbledem/study/study.h"

namespace pebbledem::report {

namespace {

// A bed picture's frame: equal axes around the points drawn, 5 mm of margin, wide and low.
void FrameBed(Figure& f) {
  double x0 = HUGE_VAL, x1 = -HUGE_VAL, y0 = HUGE_VAL, y1 = -HUGE_VAL;
  for (const Series& s : f.series) {
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      const double dx = s.dx.empty() ? 0.0 : s.dx[i], dy = s.dy.empty() ? 0.0 : s.dy[i];
      x0 = std::min({x0, s.x[i], s.x[i] + dx});
      x1 = std::max({x1, s.x[i], s.x[i] + dx});
      y0 = std::min({y0, s.y[i], s.y[i] + dy});
      y1 = std::max({y1, s.y[i], s.y[i] + dy});
    }
  }
  if (x0 > x1) return;
  f.x_range = std::pair{std::floor(x0 / 5.0) * 5.0 - 5.0, std::ceil(x1 / 5.0) * 5.0 + 5.0};
  f.y_range = std::pair{std::floor(y0 / 5.0) * 5.0 - 5.0, std::ceil(y1 / 5.0) * 5.0 + 5.0};
  f.equal_axes = true;
  const double aspect =
      (f.y_range->second - f.y_range->first) / (f.x_range->second - f.x_range->first);
  f.width_px = 900;
  f.height_px = static_cast<int>(std::clamp(900.0 * aspect + 190.0, 320.0, 900.0));
}

// The force chains at one checkpoint projected onto XOZ (the paper's Figure 10): each chain a
// segment between clump centroids (or to a wall contact point), its width by its force against
// the mean.
std::optional<Figure> ForceChainFigure(const fs::path& vtp, const std::string& strain) {
  if (!fs::is_regular_file(vtp)) return std::nullopt;
  const auto arrays = ReadVtkArrays(vtp);
  const auto& force = ArrayOrEmpty(arrays, "force_N");
  if (force.empty()) return std::nullopt;
  const auto& points = ArrayOrEmpty(arrays, "Points");
  const auto& cells = Array(arrays, "connectivity", 2 * force.size(), vtp);
  double mean = 0.0, largest = 0.0;
  for (double f : force) {
    mean += f / static_cast<double>(force.size());
    largest = std::max(largest, f);
  }
  struct Class {
    double below;  // upper bound, in mean forces
    const char* title;
    double width;
    const char* color;
  };
  constexpr std::array<Class, 4> kClasses = {{{0.5, "F < 0.5 mean", 0.6, "#b8b8b8"},
                                              {1.0, "0.5-1 mean", 1.3, "#787878"},
                                              {2.0, "1-2 mean", 2.6, "#202020"},
                                              {HUGE_VAL, "F > 2 mean", 4.5, "#c41e1e"}}};
  std::array<Series, 4> series;
  for (std::size_t k = 0; k < kClasses.size(); ++k) {
    series[k] = Series{kClasses[k].title, {}, {}, Style::kSegments};
    series[k].line_width = kClasses[k].width;
    series[k].color = kClasses[k].color;
  }
  for (std::size_t i = 0; i < force.size(); ++i) {
    const auto a = static_cast<std::size_t>(cells[2 * i]),
               b = static_cast<std::size_t>(cells[2 * i + 1]);
    if (3 * std::max(a, b) + 2 >= points.size()) {
      throw Error::BadField(vtp.string(), "connectivity", "indices of the points written");
    }
    const double ratio = mean > 0.0 ? force[i] / mean : 0.0;
    std::size_t k = 0;
    while (ratio >= kClasses[k].below) ++k;
    Series& s = series[k];
    s.x.push_back(1e3 * points[3 * a]);
    s.y.push_back(1e3 * points[3 * a + 2]);
    s.dx.push_back(1e3 * (points[3 * b] - points[3 * a]));
    s.dy.push_back(1e3 * (points[3 * b + 2] - points[3 * a + 2]));
  }
  Figure f;
  f.name = "force_chains_" + strain;
  f.title = fmt::format("Force chains at strain {} % (XOZ projection)", strain);
  f.x_label = "x (mm)";
  f.y_label = "z (mm)";
  f.equal_axes = true;
  for (Series& s : series) {
    if (!s.x.empty()) f.series.push_back(std::move(s));
  }
  // A chain joins two pebbles (their sphere contacts summed) or a pebble and a wall, so the
  // count is not Table 2's, which counts sphere contacts between pebbles; the files that mark
  // which is which (to_wall) say both.
  const auto& to_wall = ArrayOrEmpty(arrays, "to_wall");
  const auto walls = static_cast<std::size_t>(std::count(to_wall.begin(), to_wall.end(), 1.0));
  const std::string kinds =
      to_wall.size() == force.size()
          ? fmt::format(
                " ({} between pebbles, {} to walls, floor and plate)", force.size() - walls, walls)
          : std::string();
  f.notes = {fmt::format(
      "{} chains{}, mean {:.3g} N, largest {:.3g} N", force.size(), kinds, mean, largest)};
  FrameBed(f);
  return f;
}

// The clumps' velocities at one checkpoint projected onto XOZ (the paper's Figure 11): an arrow
// from each centroid, its length in proportion to the speed in that plane.
std::optional<Figure> VelocityFigure(const fs::path& vtp, const std::string& strain) {
  if (!fs::is_regular_file(vtp)) return std::nullopt;
  const auto arrays = ReadVtkArrays(vtp);
  const auto& points = ArrayOrEmpty(arrays, "Points");
  if (points.empty()) return std::nullopt;
  const std::size_t n = points.size() / 3;
  const auto& velocity = Array(arrays, "velocity_m_s", 3 * n, vtp);
  double fastest = 0.0, x_min = HUGE_VAL, x_max = -HUGE_VAL;
  for (std::size_t i = 0; i < n; ++i) {
    fastest = std::max(fastest, std::hypot(velocity[3 * i], velocity[3 * i + 2]));
    x_min = std::min(x_min, 1e3 * points[3 * i]);
    x_max = std::max(x_max, 1e3 * points[3 * i]);
  }
  // The fastest clump's arrow is a tenth of the bed's extent along x.
  const double longest_mm = 0.1 * std::max(x_max - x_min, 1.0);
  const double mm_per_m_s = fastest > 0.0 ? longest_mm / fastest : 0.0;
  Series centroids{"clump centroids", {}, {}, Style::kPoints};
  centroids.color = "#777777";
  Series arrows{"velocity in XOZ", {}, {}, Style::kArrows};
  arrows.color = "#204a87";
  arrows.line_width = 1.5;
  for (std::size_t i = 0; i < n; ++i) {
    centroids.x.push_back(1e3 * points[3 * i]);
    centroids.y.push_back(1e3 * points[3 * i + 2]);
    arrows.x.push_back(centroids.x.back());
    arrows.y.push_back(centroids.y.back());
    arrows.dx.push_back(mm_per_m_s * velocity[3 * i]);
    arrows.dy.push_back(mm_per_m_s * velocity[3 * i + 2]);
  }
  Figure f;
  f.name = "velocity_" + strain;
  f.title = fmt::format("Particle velocities at strain {} % (XOZ projection)", strain);
  f.x_label = "x (mm)";
  f.y_label = "z (mm)";
  f.equal_axes = true;
  f.series = {std::move(centroids), std::move(arrows)};
  f.notes = {fmt::format(
      "{} clumps; the longest arrow ({:.3g} mm) is {:.3g} mm/s", n, longest_mm, 1e3 * fastest)};
  FrameBed(f);
  return f;
}

// A note's value as the page shows it: counts whole, other numbers to four figures, text
// escaped.
std::string NoteText(const nlohmann::json& v) {
  if (v.is_boolean()) return v.get<bool>() ? "yes" : "no";
  if (v.is_number_integer()) return fmt::format("{}", v.get<std::int64_t>());
  if (v.is_number()) return fmt::format("{:.4g}", v.get<double>());
  if (v.is_string()) return Escape(v.get<std::string>());
  return Escape(v.dump());
}

// The run's verdict and its specimen, from metadata.json, first on the page (the protocol: a
// run is valid or says why not): the reasons, the warnings, and the figures that decide them.
// A run with no metadata.json has not finished, and says so; one that is not JSON, or whose
// verdict is not the form simulate writes, is an error naming the file.
// The run's metadata.json, or nothing where the run has not written it; a file that is not a
// JSON object is an error naming it.
std::optional<nlohmann::json> ReadRunMetadata(const fs::path& file) {
  if (!fs::is_regular_file(file)) return std::nullopt;
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(ReadTextFile(file));
  } catch (const nlohmann::json::exception& e) {
    throw Error::BadFile(file.string(), fmt::format("is not JSON: {}", e.what()));
  }
  if (!j.is_object()) throw Error::BadFile(file.string(), "is not a JSON object");
  return j;
}

// `read` is the run's metadata.json as ReadRunMetadata gave it (`file`, for the messages).
std::string VerdictSection(const fs::path& file, const std::optional<nlohmann::json>& read) {
  if (!read) {
    return "<section id=\"verdict\"><h2>Verdict: none yet</h2><p>No metadata.json: the run "
           "has not finished (<code>pebbledem simulate --resume</code> goes on with it); the "
           "figures below are of what it has written.</p></section>\n";
  }
  const nlohmann::json& j = *read;
  // No verdict: a run of the LIGGGHTS engine, which does not judge its runs.
  const nlohmann::json none = nlohmann::json::object();
  const nlohmann::json& validity = j.contains("validity") ? j["validity"] : none;
  if (j.contains("validity") &&
      (!validity.is_object() || !validity.contains("valid") || !validity["valid"].is_boolean())) {
    throw Error::BadField(file.string(), "validity", "an object with \"valid\": true or false");
  }
  std::string html =
      fmt::format("<section id=\"verdict\"><h2>Verdict: {}</h2>\n",
                  !j.contains("validity") ? "not judged (this run's engine gives no verdict)"
                  : validity["valid"].get<bool>() ? "valid"
                                                  : "NOT VALID");
  const auto list = [&html](const nlohmann::json& items, std::string_view heading) {
    if (!items.is_array() || items.empty()) return;
    html += fmt::format("<p>{}</p><ul>\n", heading);
    for (const auto& item : items) html += fmt::format("<li>{}</li>\n", NoteText(item));
    html += "</ul>\n";
  };
  if (validity.contains("reasons")) list(validity["reasons"], "Why not:");
  if (j.contains("warnings")) list(j["warnings"], "Warnings:");
  // The figures the verdict and the specimen's making turn on, those the run wrote.
  static const std::array<std::pair<const char*, const char*>, 18> kShown{{
      {"plate_pebbles", "pebbles on the plate at the validity strain"},
      {"floor_pebble_share_max", "largest rise of one pebble's floor force / plate force"},
      {"max_overlap_fraction", "largest overlap / smaller radius, in the test"},
      {"inertial_number", "inertial number, second half"},
      {"peak_pressure_kPa", "peak pressure (kPa)"},
      {"bearing_capacity_30deg_kPa", "Vesic's bearing capacity at 30 degrees (kPa)"},
      {"bearing_capacity_40deg_kPa", "Vesic's bearing capacity at 40 degrees (kPa)"},
      {"peak_friction_angle_deg", "friction angle whose capacity is the peak (degrees)"},
      {"unit_weight_kN_m3", "the bed's unit weight (kN/m3)"},
      {"clumps", "clumps"},
      {"spheres", "spheres"},
      {"porosity", "porosity (interior)"},
      {"porosity_layer", "porosity (whole layer, to the surface)"},
      {"porosity_bulk", "bulk porosity (pebbles' volume / container area x layer)"},
      {"target_porosity", "target bulk porosity (0: none)"},
      {"making_friction", "friction the bed was made at"},
      {"surface_mean_under_plate_mm", "surface under the plate (mm)"},
      {"first_contact_penetration_mm", "plate's first contact below its zero (mm)"},
  }};
  const nlohmann::json& notes = j.contains("notes") ? j["notes"] : nlohmann::json::object();
  std::string rows;
  for (const auto& [key, label] : kShown) {
    if (!notes.is_object() || !notes.contains(key)) continue;
    rows += fmt::format("<tr><th>{}</th><td>{}</td></tr>\n", label, NoteText(notes[key]));
  }
  if (!rows.empty()) {
    html +=
        "<div class=\"table\"><table><caption>The specimen and the test (metadata.json)"
        "</caption>\n" +
        rows + "</table></div>\n";
  }
  return html + "</section>\n";
}

}  // namespace

void RunFigures(const fs::path& dir, const fs::path& out, Page& page) {
  const fs::path metadata_file = dir / "metadata.json";
  const std::optional<nlohmann::json> meta = ReadRunMetadata(metadata_file);
  page.sections.push_back(VerdictSection(metadata_file, meta));
  const study::Curve curve = study::ReadPressureStrain(dir);
  const study::ReferenceCurve lab = study::PaperLaboratoryReference();
  Figure ps = CurvesFigure("pressure_strain", "Pressure-strain curve");
  ps.series.push_back(
      {"simulated (this run)", curve.strain_percent, curve.pressure_kPa, Style::kLines});
  ps.series.push_back(ReferenceSeries(lab, "laboratory (paper, Table 1)"));
  const double rmse = study::Rmse(curve, lab);
  ps.notes.push_back(fmt::format("RMSE against the laboratory curve: {:.2f} kPa", rmse));
  ps.notes.push_back(fmt::format("peak {:.2f} kPa", curve.Peak()));
  // The yardstick beside the curve: Vesic's bearing capacity of the plate on this bed at 30 and
  // 40 degrees, where the run measured it (metadata.json).
  if (meta && meta->contains("notes") && (*meta)["notes"].is_object() &&
      !curve.strain_percent.empty()) {
    const nlohmann::json& notes = (*meta)["notes"];
    for (const int angle : {30, 40}) {
      const std::string key = fmt::format("bearing_capacity_{}deg_kPa", angle);
      if (!notes.contains(key) || !notes[key].is_number()) continue;
      const double q = notes[key].get<double>();
      ps.series.push_back({fmt::format("bearing capacity at {} degrees (Vesic)", angle),
                           {curve.strain_percent.front(), curve.strain_percent.back()},
                           {q, q},
                           Style::kDashed});
    }
  }
  AddFigure(page,
            ps,
            out,
            "Pressure on the plate against strain, with the paper's laboratory curve "
            "(Figures 6-9 and 19).");

  Figure pdf;
  pdf.name = "force_pdf";
  pdf.title = "Normalised contact forces";
  pdf.x_label = "contact force / mean contact force (-)";
  pdf.y_label = "probability density (-)";
  const std::vector<Checkpoint> checkpoints = RunCheckpoints(dir);
  for (const Checkpoint& c : checkpoints) {
    const std::string& s = c.label;
    const fs::path file = dir / fmt::format("force_pdf_{}.csv", s);
    if (!fs::is_regular_file(file)) continue;
    Series series = PdfSeries(ReadCsvCells(file), 0, All, fmt::format("strain {} %", s));
    if (!series.x.empty()) pdf.series.push_back(std::move(series));
  }
  if (!pdf.series.empty()) {
    AddFigure(page,
              pdf,
              out,
              "Probability density of normalised contact forces at the "
              "checkpoints (Figures 12, 13, 20).");
  }

  // The roses of the test's second half, as the paper's (3.39, 4.52 and 5.65 % of a test to
  // 5.65 %): the checkpoints at or past half the last one's strain.
  std::vector<std::pair<std::string, Rows>> directions;  // strain, its directions file
  for (const Checkpoint& c : checkpoints) {
    if (c.strain_percent < 0.5 * checkpoints.back().strain_percent) continue;
    const fs::path file = dir / fmt::format("directions_{}.csv", c.label);
    if (fs::is_regular_file(file)) directions.emplace_back(c.label, ReadCsvCells(file));
  }
  AddRoses(
      page,
      out,
      "rose_",
      "",
      [&](const std::string& plane, double& largest) {
        std::vector<Series> petals;
        for (const auto& [strain, rows] : directions) {
          petals.push_back(RosePetal(rows,
                                     0,
                                     plane,
                                     All,
                                     fmt::format("strain {} % (share of contacts)", strain),
                                     largest));
        }
        return petals;
      },
      [](const std::string& plane) {
        return fmt::format(
            "Rose diagram of contact directions in the {} plane (Figures 14-18, 21, 22).", plane);
      });
  page.sections.push_back(HtmlTable(dir / "contact_forces.csv",
                                    "Contact forces at the checkpoints (the paper's Table 2)"));
  for (const Checkpoint& c : checkpoints) {
    const std::string& s = c.label;
    const fs::path chains = CheckpointVtkFile(dir, "force_chains", c);
    if (auto f = ForceChainFigure(chains, s)) {
      AddFigure(page,
                *f,
                out,
                fmt::format("Force chains at strain {} %, every chain projected onto XOZ, width "
                            "by force: one chain per pair of touching pebbles (their sphere "
                            "contacts summed) and one per pebble-wall contact, not Table 2's "
                            "count of sphere contacts between pebbles (Figure 10; "
                            "vtk/{} in ParaView for 3D, or vtk/force_chains.pvd for the series).",
                            s,
                            chains.filename().string()));
    }
    if (auto f = VelocityFigure(CheckpointVtkFile(dir, "velocity", c), s)) {
      AddFigure(page,
                *f,
                out,
                fmt::format("Particle velocity field at strain {} % projected onto XOZ "
                            "(Figure 11).",
                            s));
    }
  }
}

}  // namespace pebbledem::report
