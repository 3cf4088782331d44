#include "pebbledem/vision/contour_types.h"

#include <cmath>
#include <numbers>

namespace pebbledem::vision {
using Eigen::Vector2d;
constexpr double kPi = std::numbers::pi;

const char* ToString(Segmentation s) {
  return kSegmentationNames.Name(s).data();
}

double ViewContour::chord_px() const {
  const double angle = rotation_deg * kPi / 180.0;
  return (chord_end_px - chord_start_px).dot(Vector2d(std::cos(angle), std::sin(angle)));
}

Vector2d ViewContour::ImagePoint(double x_units, double z_units) const {
  const double angle = rotation_deg * kPi / 180.0;
  const Vector2d up(std::sin(angle), -std::cos(angle));
  const double f = x_units / 100.0;
  return chord_start_px + (chord_end_px - chord_start_px) * f + up * (z_units * chord_px() / 100.0);
}

}  // namespace pebbledem::vision
