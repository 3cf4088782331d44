// Reading back a pebble's contours (contour_read.h).
#include "pebbledem/vision/contour_read.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <utility>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "pebbledem/core/csv.h"
#include "pebbledem/core/error.h"
#include "pebbledem/core/names.h"

namespace pebbledem::vision {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// The value at `key` of `object`, which must be there and a number (finite); `field` names it.
double Number(const json& object,
              const std::string& key,
              const std::string& file,
              const std::string& field) {
  if (!object.is_object() || !object.contains(key) || !object[key].is_number()) {
    throw Error::BadField(file, field, "missing or not a number: expected a number");
  }
  const double v = object[key].get<double>();
  if (!std::isfinite(v)) throw Error::BadValue(file, field, "not finite", "a finite number");
  return v;
}

double Positive(const json& object,
                const std::string& key,
                const std::string& file,
                const std::string& field) {
  const double v = Number(object, key, file, field);
  if (!(v > 0.0)) throw Error::BadValue(file, field, fmt::format("{}", v), "a number > 0");
  return v;
}

Eigen::Vector2d Point(const json& pair, const std::string& file, const std::string& field) {
  if (!pair.is_array() || pair.size() != 2 || !pair[0].is_number() || !pair[1].is_number()) {
    throw Error::BadField(file, field, "expected a point [x, y] in pixels");
  }
  const Eigen::Vector2d p(pair[0].get<double>(), pair[1].get<double>());
  if (!p.allFinite()) throw Error::BadValue(file, field, "not finite", "a finite point");
  return p;
}

// The bounds a pebble's contours must keep (beyond them the clump builder's grids would not
// fit in memory, and no pebble is so made): a pebble 1 to 1000 mm long, as `import` bounds a
// mesh; curves within the chord's frame (x in [0, 100], |z| up to 100 units, a view twice as
// high as long); an outline within a million pixels of the image's corner.
constexpr double kMinPebbleMm = 1.0;
constexpr double kMaxPebbleMm = 1000.0;
constexpr double kMaxCurveUnits = 100.0;
constexpr double kMaxPixel = 1e6;
// The views must agree as the vision stage requires of them (ContourOptions::fail_tolerance,
// 10 %): a pebble the stage would have refused is refused here too.
constexpr double kViewsFailTolerance = 0.10;

// A cell as a finite number; `field` names it.
double CellNumber(const std::vector<std::string>& row,
                  std::size_t c,
                  const std::string& file,
                  const std::string& field) {
  if (c >= row.size()) throw Error::BadField(file, field, "missing: expected a number");
  if (const std::optional<double> d = ParseFiniteNumber(row[c])) return *d;
  throw Error::BadValue(file, field, fmt::format("\"{}\"", row[c].substr(0, 40)), "a number");
}

// A file the pebble's folder must hold, by the name WriteContours gives it.
void RequireFile(const fs::path& file, const std::string& what) {
  if (!fs::is_regular_file(file))
    throw Error::BadFile(file.string(), "is missing: expected " + what);
}

// <view>_curves.csv: x_units, z_upper_units, z_lower_units, and the same curves in mm (checked
// against the view's scale: a file edited in one half and not the other is refused). x must rise
// from 0 to 100.
void ReadCurves(const fs::path& file, ViewContour& v) {
  RequireFile(file, "the view's curves (x_units, z_upper_units, z_lower_units, x_mm, ...)");
  const std::vector<std::vector<std::string>> cells = ReadCsvCells(file);
  const std::string name = file.string();
  if (cells.empty()) throw Error::BadFile(name, "is empty: expected a header and curve rows");
  const std::vector<std::string>& header = cells.front();
  auto column = [&](const std::string& key) {
    const auto it = std::find(header.begin(), header.end(), key);
    if (it == header.end()) {
      throw Error::BadField(name,
                            key,
                            "column missing: expected x_units, z_upper_units, z_lower_units, "
                            "x_mm, z_upper_mm, z_lower_mm");
    }
    return static_cast<std::size_t>(it - header.begin());
  };
  const std::array<std::size_t, 3> units = {
      column("x_units"), column("z_upper_units"), column("z_lower_units")};
  const std::array<std::size_t, 3> mm = {
      column("x_mm"), column("z_upper_mm"), column("z_lower_mm")};
  const std::array<const char*, 3> keys = {"x_units", "z_upper_units", "z_lower_units"};
  const std::array<const char*, 3> mm_keys = {"x_mm", "z_upper_mm", "z_lower_mm"};
  const double mm_per_unit = v.mm_per_unit();
  for (std::size_t r = 1; r < cells.size(); ++r) {
    const std::vector<std::string>& row = cells[r];
    std::array<double, 3> value{};
    for (std::size_t k = 0; k < 3; ++k) {
      const std::string field = fmt::format("{} (line {})", keys[k], r + 1);
      value[k] = CellNumber(row, units[k], name, field);
      const bool in_range = k == 0 ? value[k] >= -1e-6 && value[k] <= 100.0 + 1e-6
                                   : std::abs(value[k]) <= kMaxCurveUnits;
      if (!in_range) {
        throw Error::BadValue(name,
                              field,
                              fmt::format("{}", value[k]),
                              k == 0 ? "0 to 100 (along the chord)"
                                     : fmt::format("-{0} to {0} (across the chord, in hundredths "
                                                   "of it)",
                                                   kMaxCurveUnits));
      }
      const std::string mm_field = fmt::format("{} (line {})", mm_keys[k], r + 1);
      const double in_mm = CellNumber(row, mm[k], name, mm_field);
      const double expected = value[k] * mm_per_unit;
      if (std::abs(in_mm - expected) > 1e-5 + 1e-6 * std::abs(expected)) {
        throw Error::BadValue(
            name,
            mm_field,
            fmt::format("{}", in_mm),
            fmt::format("{} x the view's {} mm per unit = {:.6f}", keys[k], mm_per_unit, expected));
      }
    }
    if (!v.x.empty() && !(value[0] > v.x.back())) {
      throw Error::BadValue(name,
                            fmt::format("x_units (line {})", r + 1),
                            fmt::format("{}", value[0]),
                            fmt::format("more than the line before's {}", v.x.back()));
    }
    v.x.push_back(value[0]);
    v.z_upper.push_back(value[1]);
    v.z_lower.push_back(value[2]);
  }
  if (v.x.size() < 8) {
    throw Error::BadFile(name, fmt::format("holds {} curve rows: expected at least 8", v.x.size()));
  }
}

// <view>_outline.csv: the detected outline, x_px and y_px.
void ReadOutline(const fs::path& file, ViewContour& v) {
  const std::string name = file.string();
  RequireFile(file,
              "the view's outline (x_px,y_px; contours written before the outline file existed "
              "lack it: process their photo sets again)");
  const std::vector<std::vector<std::string>> cells = ReadCsvCells(file);
  if (cells.empty() || cells.front().size() < 2 || cells.front()[0] != "x_px" ||
      cells.front()[1] != "y_px") {
    throw Error::BadFile(name, "expected the header x_px,y_px");
  }
  for (std::size_t r = 1; r < cells.size(); ++r) {
    Eigen::Vector2d p;
    for (std::size_t k = 0; k < 2; ++k) {
      const std::string field = fmt::format("{} (line {})", k == 0 ? "x_px" : "y_px", r + 1);
      p[static_cast<Eigen::Index>(k)] = CellNumber(cells[r], k, name, field);
      if (std::abs(p[static_cast<Eigen::Index>(k)]) > kMaxPixel) {
        throw Error::BadValue(
            name,
            field,
            fmt::format("{}", p[static_cast<Eigen::Index>(k)]),
            fmt::format("a pixel within {:.0e} of the image's corner", kMaxPixel));
      }
    }
    v.outline_px.push_back(p);
  }
  if (v.outline_px.size() < 3) {
    throw Error::BadFile(
        name,
        fmt::format("holds {} points: expected an outline of at least 3", v.outline_px.size()));
  }
}

// The pebble's dimensions as the file states them against the views' (the vision stage's
// figures: length from the front and top views, width from the left's length and the top's
// height, height from the front's and left's), and each pair of views within the stage's
// tolerance of each other.
void CheckViewsAgree(const PebbleContours& c, const std::string& file) {
  const ViewContour& front = c.view(View::kFront);
  const ViewContour& left = c.view(View::kLeft);
  const ViewContour& top = c.view(View::kTop);
  struct Pair {
    const char* dimension;
    double stated;
    const char* view_a;
    double a;
    const char* view_b;
    double b;
  };
  const std::array<Pair, 3> pairs = {
      Pair{"length", c.length_mm, "front", front.length_mm(), "top", top.length_mm()},
      Pair{"width", c.width_mm, "left", left.length_mm(), "top", top.height_mm()},
      Pair{"height", c.height_mm, "front", front.height_mm(), "left", left.height_mm()}};
  for (const Pair& p : pairs) {
    for (const auto& [view, mm] : {std::pair{p.view_a, p.a}, std::pair{p.view_b, p.b}}) {
      if (!(mm >= kMinPebbleMm && mm <= kMaxPebbleMm)) {
        throw Error::BadValue(file,
                              fmt::format("views.{}.mm_per_pixel", view),
                              fmt::format("a {} of {:.4g} mm", p.dimension, mm),
                              fmt::format("a pebble {} to {} mm across (its scale times its "
                                          "pixels)",
                                          kMinPebbleMm,
                                          kMaxPebbleMm));
      }
    }
    const double apart = std::abs(p.a - p.b) / (0.5 * (p.a + p.b));
    if (apart > kViewsFailTolerance) {
      throw Error::BadValue(
          file,
          fmt::format("views.{}, views.{}", p.view_a, p.view_b),
          fmt::format(
              "{} {:.2f} and {:.2f} mm ({:.1f} % apart)", p.dimension, p.a, p.b, 100.0 * apart),
          fmt::format("views within {:.0f} % of each other, as the vision stage "
                      "requires",
                      100.0 * kViewsFailTolerance));
    }
    const double mean = 0.5 * (p.a + p.b);
    if (std::abs(p.stated - mean) > 1e-6 * mean) {
      throw Error::BadValue(file,
                            fmt::format("dimensions_mm.{}", p.dimension),
                            fmt::format("{}", p.stated),
                            fmt::format("the views' mean, {:.6f} mm", mean));
    }
  }
}

}  // namespace

PebbleContours ReadContours(const fs::path& folder) {
  const fs::path file_path = folder / "contours.json";
  const std::string file = file_path.string();
  json j;
  {
    std::ifstream in(file_path);
    if (!in) throw Error::BadFile(file, "cannot be read");
    try {
      in >> j;
    } catch (const json::exception& e) {
      throw Error::BadFile(file, fmt::format("not valid JSON ({})", e.what()));
    }
  }
  if (!j.is_object()) throw Error::BadFile(file, "expected a JSON object");
  if (!j.contains("format_version") || j["format_version"] != 1) {
    throw Error::BadField(file, "format_version", "expected 1 (the version this program writes)");
  }
  PebbleContours c;
  if (!j.contains("id") || !j["id"].is_string()) {
    throw Error::BadField(file, "id", "missing or not a string: expected the pebble's id");
  }
  c.id = j["id"].get<std::string>();
  CheckSafeId(file, "id", c.id);
  // The vision stage writes a pebble's contours into the folder its id names.
  const std::string folder_name = fs::absolute(folder).lexically_normal().filename().string();
  if (!folder_name.empty() && c.id != folder_name) {
    throw Error::BadValue(file,
                          "id",
                          fmt::format("\"{}\"", c.id),
                          fmt::format("the folder's name, \"{}\"", folder_name.substr(0, 100)));
  }
  const json dims = j.value("dimensions_mm", json());
  c.length_mm = Positive(dims, "length", file, "dimensions_mm.length");
  c.width_mm = Positive(dims, "width", file, "dimensions_mm.width");
  c.height_mm = Positive(dims, "height", file, "dimensions_mm.height");
  if (j.contains("warnings")) {
    if (!j["warnings"].is_array()) throw Error::BadField(file, "warnings", "expected a list");
    for (const json& w : j["warnings"]) {
      if (!w.is_string()) throw Error::BadField(file, "warnings", "expected strings");
      c.warnings.push_back(w.get<std::string>());
    }
  }
  if (!j.contains("views") || !j["views"].is_object()) {
    throw Error::BadField(file, "views", "missing: expected front, left and top");
  }
  for (const View view : kViewNames.Values()) {
    const std::string name(ToString(view));
    const std::string at = "views." + name;
    if (!j["views"].contains(name)) {
      throw Error::BadField(file, at, "missing: expected the view's scale, chord and figures");
    }
    const json& o = j["views"][name];
    ViewContour& v = c.views[static_cast<std::size_t>(view)];
    v.view = view;
    if (!o.is_object() || !o.contains("image") || !o["image"].is_string()) {
      throw Error::BadField(file, at + ".image", "missing or not a string: expected a path");
    }
    v.image = o["image"].get<std::string>();
    v.mm_per_pixel = Positive(o, "mm_per_pixel", file, at + ".mm_per_pixel");
    v.length_px = Positive(o, "length_px", file, at + ".length_px");
    v.height_px = Positive(o, "height_px", file, at + ".height_px");
    v.area_px = Positive(o, "silhouette_area_px", file, at + ".silhouette_area_px");
    v.rotation_deg = Number(o, "rotation_deg", file, at + ".rotation_deg");
    v.sigma_px = Number(o, "sigma_px", file, at + ".sigma_px");
    v.noise_spread = Number(o, "log_noise_spread", file, at + ".log_noise_spread");
    v.bridged_gap_px = o.contains("bridged_gap_px")
                           ? Number(o, "bridged_gap_px", file, at + ".bridged_gap_px")
                           : 0.0;
    if (o.contains("colour_agreement") && !o["colour_agreement"].is_null()) {
      v.colour_agreement = Number(o, "colour_agreement", file, at + ".colour_agreement");
    }
    if (!o.contains("segmentation") || !o["segmentation"].is_string()) {
      throw Error::BadField(file, at + ".segmentation", "missing or not a string");
    }
    try {
      v.segmentation = kSegmentationNames.Parse(o["segmentation"].get<std::string>());
    } catch (const Error& e) {
      throw Error::BadField(file, at + ".segmentation", e.what());
    }
    if (!o.contains("chord_px") || !o["chord_px"].is_array() || o["chord_px"].size() != 2) {
      throw Error::BadField(
          file, at + ".chord_px", "expected the chord's two ends [[x, y], [x, y]]");
    }
    v.chord_start_px = Point(o["chord_px"][0], file, at + ".chord_px");
    v.chord_end_px = Point(o["chord_px"][1], file, at + ".chord_px");
    if (!(v.chord_px() > 0.0)) {
      throw Error::BadValue(file,
                            at + ".chord_px",
                            fmt::format("{:.4g} px along the axis", v.chord_px()),
                            "a chord of positive length along rotation_deg");
    }
    if (o.contains("mm_per_unit")) {
      const double stated = Number(o, "mm_per_unit", file, at + ".mm_per_unit");
      if (std::abs(stated - v.mm_per_unit()) > 1e-9 * v.mm_per_unit()) {
        throw Error::BadValue(
            file,
            at + ".mm_per_unit",
            fmt::format("{}", stated),
            fmt::format("the chord's length x mm_per_pixel / 100 = {}", v.mm_per_unit()));
      }
    }
  }
  CheckViewsAgree(c, file);
  // The curves' and outlines' files by the names WriteContours gives them, never a path read
  // from the file.
  for (ViewContour& v : c.views) {
    const std::string name(ToString(v.view));
    ReadCurves(folder / (name + "_curves.csv"), v);
    ReadOutline(folder / (name + "_outline.csv"), v);
  }
  return c;
}

bool IsContoursFolder(const fs::path& folder) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) return false;
  if (fs::is_regular_file(folder / "summary.csv", ec)) return true;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    if (entry.is_directory(ec) && fs::is_regular_file(entry.path() / "contours.json", ec)) {
      return true;
    }
  }
  return false;
}

ContoursFolder ReadContoursFolder(const fs::path& folder) {
  std::vector<fs::path> pebbles, others;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    if (!entry.is_directory(ec) || entry.path().filename() == "failed") continue;
    if (fs::is_regular_file(entry.path() / "contours.json", ec)) {
      pebbles.push_back(entry.path());
    } else {
      others.push_back(entry.path());
    }
  }
  if (ec) throw Error::BadFile(folder.string(), fmt::format("cannot be listed ({})", ec.message()));
  if (pebbles.empty()) {
    throw Error::BadFile(folder.string(),
                         "holds no pebble's contours: expected sub-folders with contours.json, "
                         "as `pebbledem process` writes in <library>/contours");
  }
  std::sort(pebbles.begin(), pebbles.end());
  std::sort(others.begin(), others.end());
  ContoursFolder out;
  for (const fs::path& p : pebbles) {
    try {
      out.pebbles.push_back({p, ReadContours(p)});
    } catch (const Error& e) {
      out.failures.push_back({p, e.what()});
    }
  }
  // A folder that is not a pebble's (a photo set put among them, say) is said, not skipped.
  for (const fs::path& p : others) {
    out.failures.push_back(
        {p,
         Error::BadFile(p.string(),
                        fs::exists(p / "pebble.toml")
                            ? "is a photo set, not a pebble's contours: process photo sets and "
                              "contours folders separately"
                            : "holds no contours.json: expected a pebble's contours folder")
             .what()});
  }
  // A pebble summary.csv lists whose folder is gone.
  const fs::path summary = folder / "summary.csv";
  if (fs::is_regular_file(summary, ec)) {
    const std::vector<std::vector<std::string>> rows = ReadCsvCells(summary);
    for (std::size_t r = 1; r < rows.size(); ++r) {
      if (rows[r].empty() || rows[r][0].empty()) continue;
      const std::string& id = rows[r][0];
      const bool found = std::any_of(
          pebbles.begin(), pebbles.end(), [&](const fs::path& p) { return p.filename() == id; });
      if (!found) {
        out.failures.push_back({folder / id,
                                Error::BadValue(summary.string(),
                                                fmt::format("id (line {})", r + 1),
                                                fmt::format("\"{}\"", id.substr(0, 100)),
                                                "a pebble whose folder is here (it is missing)")
                                    .what()});
      }
    }
  }
  return out;
}

}  // namespace pebbledem::vision
