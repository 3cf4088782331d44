// Reading back a pebble's contours (contour_read.h).
#include "pebbledem/vision/contour_read.h"

#include <algorithm>
#include <cmath>
#include <fstream>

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

// <view>_curves.csv: x_units, z_upper_units, z_lower_units (the mm columns are the same curves
// scaled, not read). x must rise.
void ReadCurves(const fs::path& file, ViewContour& v) {
  const std::vector<std::vector<std::string>> cells = ReadCsvCells(file);
  const std::string name = file.string();
  if (cells.empty()) throw Error::BadFile(name, "is empty: expected a header and curve rows");
  const std::vector<std::string>& header = cells.front();
  auto column = [&](const std::string& key) {
    const auto it = std::find(header.begin(), header.end(), key);
    if (it == header.end()) {
      throw Error::BadField(name,
                            key,
                            "column missing: expected x_units, z_upper_units, "
                            "z_lower_units");
    }
    return static_cast<std::size_t>(it - header.begin());
  };
  const std::size_t cx = column("x_units"), cu = column("z_upper_units"),
                    cl = column("z_lower_units");
  for (std::size_t r = 1; r < cells.size(); ++r) {
    const std::vector<std::string>& row = cells[r];
    auto value = [&](std::size_t c, const char* key) {
      const std::string field = fmt::format("{} (line {})", key, r + 1);
      if (c >= row.size()) throw Error::BadField(name, field, "missing: expected a number");
      try {
        std::size_t used = 0;
        const double d = std::stod(row[c], &used);
        if (used == row[c].size() && std::isfinite(d)) return d;
      } catch (const std::exception&) {
      }
      throw Error::BadValue(name, field, fmt::format("\"{}\"", row[c].substr(0, 40)), "a number");
    };
    const double x = value(cx, "x_units");
    if (!v.x.empty() && !(x > v.x.back())) {
      throw Error::BadValue(name,
                            fmt::format("x_units (line {})", r + 1),
                            fmt::format("{}", x),
                            fmt::format("more than the line before's {}", v.x.back()));
    }
    v.x.push_back(x);
    v.z_upper.push_back(value(cu, "z_upper_units"));
    v.z_lower.push_back(value(cl, "z_lower_units"));
  }
  if (v.x.size() < 8) {
    throw Error::BadFile(name, fmt::format("holds {} curve rows: expected at least 8", v.x.size()));
  }
}

// <view>_outline.csv: the detected outline, x_px and y_px. Written since the outline file came
// in; an older folder is refused with the way out.
void ReadOutline(const fs::path& file, ViewContour& v) {
  const std::string name = file.string();
  if (!fs::is_regular_file(file)) {
    throw Error::BadFile(name,
                         "is missing: the contours were written before the outline file was "
                         "(expected x_px,y_px); process the photo sets again");
  }
  const std::vector<std::vector<std::string>> cells = ReadCsvCells(file);
  if (cells.empty() || cells.front().size() < 2 || cells.front()[0] != "x_px" ||
      cells.front()[1] != "y_px") {
    throw Error::BadFile(name, "expected the header x_px,y_px");
  }
  for (std::size_t r = 1; r < cells.size(); ++r) {
    const std::vector<std::string>& row = cells[r];
    Eigen::Vector2d p;
    for (int k = 0; k < 2; ++k) {
      const std::string field = fmt::format("{} (line {})", k == 0 ? "x_px" : "y_px", r + 1);
      const std::string cell = static_cast<std::size_t>(k) < row.size() ? row[k] : "";
      double d = 0.0;
      bool ok = false;
      try {
        std::size_t used = 0;
        d = std::stod(cell, &used);
        ok = used == cell.size() && std::isfinite(d);
      } catch (const std::exception&) {
      }
      if (!ok)
        throw Error::BadValue(name, field, fmt::format("\"{}\"", cell.substr(0, 40)), "a number");
      p[k] = d;
    }
    v.outline_px.push_back(p);
  }
  if (v.outline_px.size() < 3) {
    throw Error::BadFile(
        name,
        fmt::format("holds {} points: expected an outline of at least 3", v.outline_px.size()));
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
    if (!j["views"].contains(name)) throw Error::BadField(file, at, "missing");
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
    // The curves' file is the name WriteContours gives it, never a path read from the file.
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
  std::vector<fs::path> pebbles;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    if (!entry.is_directory(ec) || entry.path().filename() == "failed") continue;
    if (fs::is_regular_file(entry.path() / "contours.json", ec)) pebbles.push_back(entry.path());
  }
  if (ec) throw Error::BadFile(folder.string(), fmt::format("cannot be listed ({})", ec.message()));
  if (pebbles.empty()) {
    throw Error::BadFile(folder.string(),
                         "holds no pebble's contours: expected sub-folders with contours.json, "
                         "as `pebbledem process` writes in <library>/contours");
  }
  std::sort(pebbles.begin(), pebbles.end());
  ContoursFolder out;
  for (const fs::path& p : pebbles) {
    try {
      out.pebbles.push_back({p, ReadContours(p)});
    } catch (const Error& e) {
      out.failures.push_back({p, e.what()});
    }
  }
  return out;
}

}  // namespace pebbledem::vision
