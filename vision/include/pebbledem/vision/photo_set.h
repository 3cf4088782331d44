#pragma once
// A photo set (design.md, "Photo set"): a folder per pebble with front.*, left.*, top.* (PNG or
// JPEG) and pebble.toml giving the metric scale, either
//   mm_per_pixel = 0.05                       (all views)
//   [mm_per_pixel] front = .. left = .. top = ..
// or the measured dimensions
//   [dimensions] length_mm = .. width_mm = .. height_mm = ..
// an optional id (default: the folder name), and an optional [edge] table for a pebble that needs
// its own edge-stage settings (sigma_px, high_threshold, low_threshold, close_px,
// max_edge_blur_px; see contour.h), which override the batch's for that pebble.

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "pebbledem/core/enum_names.h"

namespace pebbledem::vision {

enum class View { kFront, kLeft, kTop };
inline constexpr std::array<View, 3> kAllViews = {View::kFront, View::kLeft, View::kTop};
inline constexpr EnumNames<View, 3> kViewNames{
    "view", {{{View::kFront, "front"}, {View::kLeft, "left"}, {View::kTop, "top"}}}};

std::string_view ToString(View view);  // "front", "left", "top"
// Throws pebbledem::Error for any other name.
View ViewFromString(std::string_view name);

struct MeasuredDimensionsMm {
  double length = 0.0;  // X
  double width = 0.0;   // Y
  double height = 0.0;  // Z
};

struct EdgeOverrides {
  std::optional<double> sigma_px;
  std::optional<double> high_threshold;
  std::optional<double> low_threshold;
  std::optional<double> close_px;
  std::optional<double> max_edge_blur_px;
};

struct PhotoSet {
  std::string id;
  std::filesystem::path folder;
  std::array<std::filesystem::path, 3> images;  // indexed by View
  // Exactly one of the two scale descriptions is set.
  std::optional<std::array<double, 3>> mm_per_pixel;  // indexed by View
  std::optional<MeasuredDimensionsMm> dimensions_mm;
  EdgeOverrides edge;

  const std::filesystem::path& image(View view) const {
    return images[static_cast<std::size_t>(view)];
  }
};

// Reads `folder/pebble.toml` and finds the three images. Throws pebbledem::Error naming the file
// and the key (or the missing image) on any mistake, and rejects unknown keys.
PhotoSet LoadPhotoSet(const std::filesystem::path& folder);

// Every sub-folder of `root` that holds a pebble.toml, sorted by name.
std::vector<std::filesystem::path> FindPhotoSets(const std::filesystem::path& root);

}  // namespace pebbledem::vision
