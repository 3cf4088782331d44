#include "pebbledem/vision/photo_set.h"

#include <algorithm>

#include <fmt/format.h>

#include "pebbledem/core/config.h"
#include "pebbledem/core/error.h"
#include "pebbledem/core/names.h"

namespace pebbledem::vision {
namespace fs = std::filesystem;

std::string_view ToString(View view) {
  return kViewNames.Name(view);
}

View ViewFromString(std::string_view name) {
  return kViewNames.Parse(name);
}

namespace {

fs::path FindImage(const fs::path& folder, View view) {
  std::vector<fs::path> found;
  for (const char* ext : {".png", ".jpg", ".jpeg", ".PNG", ".JPG", ".JPEG"}) {
    fs::path candidate = folder / (std::string(ToString(view)) + ext);
    if (fs::is_regular_file(candidate)) found.push_back(candidate);
  }
  if (found.empty()) {
    throw Error::BadFile((folder / ToString(view)).string(),
                         "missing image: expected front, left and top as .png, .jpg or .jpeg");
  }
  if (found.size() > 1) {
    throw Error::BadFile(found[1].string(),
                         fmt::format("two images for the {} view: keep one", ToString(view)));
  }
  return found.front();
}

}  // namespace

PhotoSet LoadPhotoSet(const fs::path& folder) {
  const fs::path toml_path = folder / "pebble.toml";
  ConfigReader config = ConfigReader::FromFile(toml_path);
  PhotoSet set;
  set.folder = folder;
  set.id = config.String("id", folder.filename().string());
  CheckSafeId(toml_path.string(), "id", set.id);

  const bool has_scale = config.Has("mm_per_pixel");
  const bool has_dims = config.Has("dimensions");
  if (has_scale == has_dims) {
    throw Error::BadFile(toml_path.string(),
                         "give exactly one of mm_per_pixel (a number or a table front/left/top) "
                         "or a [dimensions] table with length_mm, width_mm, height_mm");
  }
  if (has_scale) {
    std::array<double, 3> scale{};
    // A single number for all views, or one per view.
    const ConfigReader& probe = config;
    if (probe.Has("mm_per_pixel.front") || probe.Has("mm_per_pixel.left") ||
        probe.Has("mm_per_pixel.top")) {
      for (View v : kAllViews) {
        scale[static_cast<std::size_t>(v)] =
            config.RequiredNumber(fmt::format("mm_per_pixel.{}", ToString(v)), Range::Positive());
      }
    } else {
      const double all = config.RequiredNumber("mm_per_pixel", Range::Positive());
      scale.fill(all);
    }
    set.mm_per_pixel = scale;
  } else {
    MeasuredDimensionsMm d;
    d.length = config.RequiredNumber("dimensions.length_mm", Range::Positive());
    d.width = config.RequiredNumber("dimensions.width_mm", Range::Positive());
    d.height = config.RequiredNumber("dimensions.height_mm", Range::Positive());
    set.dimensions_mm = d;
  }
  auto optional = [&](const char* key, Range range) -> std::optional<double> {
    if (!config.Has(key)) return std::nullopt;
    return config.RequiredNumber(key, range);
  };
  set.edge.sigma_px = optional("edge.sigma_px", Range::Closed(0.5, 20.0));
  set.edge.high_threshold = optional("edge.high_threshold", Range::Positive());
  set.edge.low_threshold = optional("edge.low_threshold", Range::Positive());
  set.edge.close_px = optional("edge.close_px", Range::Closed(1.0, 50.0));
  set.edge.max_edge_blur_px = optional("edge.max_edge_blur_px", Range::Positive());
  config.RejectUnknownKeys();
  for (View v : kAllViews) set.images[static_cast<std::size_t>(v)] = FindImage(folder, v);
  return set;
}

std::vector<fs::path> FindPhotoSets(const fs::path& root) {
  std::vector<fs::path> sets;
  std::error_code ec;
  if (!fs::is_directory(root, ec)) {
    throw Error::BadFile(root.string(), "no such folder (expected a folder of photo sets)");
  }
  for (const auto& entry : fs::directory_iterator(root)) {
    if (entry.is_directory() && fs::is_regular_file(entry.path() / "pebble.toml")) {
      sets.push_back(entry.path());
    }
  }
  std::sort(sets.begin(), sets.end());
  return sets;
}

}  // namespace pebbledem::vision
