#pragma once
// The vision stage's results as plain data (no OpenCV): what the clump builder reads. See
// contour.h for how they are made.

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "pebbledem/core/enum_names.h"
#include "pebbledem/vision/photo_set.h"

namespace pebbledem::vision {

// A binary image, row-major, 0 or 1.
struct Mask {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> pixels;
  std::uint8_t at(int x, int y) const { return pixels[static_cast<std::size_t>(y) * width + x]; }
};

// How a view's silhouette was found: the LoG outline (the paper's method); the LoG outline where
// the region step's agrees (the colour check, contour.cc, TrimByColour); or, where the LoG
// outline did not close, the region step (chromaticity seed and GrabCut; RegionSilhouette).
enum class Segmentation { kLog, kLogAndColour, kRegion, kLogAndDarkLine };
inline constexpr EnumNames<Segmentation, 4> kSegmentationNames{
    "segmentation",
    {{{Segmentation::kLog, "log"},
      {Segmentation::kLogAndColour, "log+colour"},
      {Segmentation::kRegion, "region"},
      {Segmentation::kLogAndDarkLine, "log+dark-line"}}}};
// The table's name, NUL-terminated (its entries are literals).
const char* ToString(Segmentation s);

struct ViewContour {
  View view = View::kFront;
  Segmentation segmentation = Segmentation::kLog;
  // The IoU of the LoG's outline and the region step's where the colour check ran (else -1).
  double colour_agreement = -1.0;
  // The length of the one gap in the LoG outline bridged by a chord of its hull (else 0).
  double bridged_gap_px = 0.0;
  std::filesystem::path image;
  double sigma_px = 0.0;      // the LoG sigma used
  double noise_spread = 0.0;  // robust spread of the gradient, grey levels/px (thresholds' unit)
  double rotation_deg = 0.0;  // angle of the long axis in the image (x right, y down), degrees
  Eigen::Vector2d chord_start_px = Eigen::Vector2d::Zero();  // the two extreme points, image px
  Eigen::Vector2d chord_end_px = Eigen::Vector2d::Zero();
  std::vector<Eigen::Vector2d> outline_px;  // outer contour, image pixels
  Mask mask;                                // the filled silhouette, image size
  double length_px = 0.0;                   // extent of the outline along the long axis
  double height_px = 0.0;                   // extent across it
  double area_px = 0.0;                     // silhouette pixels
  double mm_per_pixel = 0.0;
  // Sampled curves in normalised units: x from 0 to 100 along the axis from the chord's start,
  // z up from the chord, across the axis. 100 units are the chord's extent along the axis.
  std::vector<double> x;
  std::vector<double> z_upper;
  std::vector<double> z_lower;

  double chord_px() const;  // the chord's extent along the axis: 100 units
  // The image position of the point (x, z) of the curves' frame, normalised units.
  Eigen::Vector2d ImagePoint(double x_units, double z_units) const;
  double mm_per_unit() const { return chord_px() * mm_per_pixel / 100.0; }
  double length_mm() const { return length_px * mm_per_pixel; }
  double height_mm() const { return height_px * mm_per_pixel; }
  double area_mm2() const { return area_px * mm_per_pixel * mm_per_pixel; }
};

struct PebbleContours {
  std::string id;
  std::array<ViewContour, 3> views;  // indexed by View
  double length_mm = 0.0;            // X: front and top
  double width_mm = 0.0;             // Y: left and top
  double height_mm = 0.0;            // Z: front and left
  // Views that disagree beyond the warning tolerance, and outlines closed across a gap.
  std::vector<std::string> warnings;

  const ViewContour& view(View v) const { return views[static_cast<std::size_t>(v)]; }
};

}  // namespace pebbledem::vision
