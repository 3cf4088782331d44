#pragma once
// The vision tests' yardstick: a silhouette against the renderer's true mask
// (truth/<view>_mask.png).

#include <cstdint>
#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "pebbledem/vision/contour_types.h"

namespace pebbledem::vision {

// Intersection over union of `mask` and the true mask in `truth_png` (the same size).
inline double TruthIou(const Mask& mask, const std::filesystem::path& truth_png) {
  const cv::Mat truth = cv::imread(truth_png.string(), cv::IMREAD_GRAYSCALE);
  EXPECT_EQ(truth.cols, mask.width);
  EXPECT_EQ(truth.rows, mask.height);
  if (truth.cols != mask.width || truth.rows != mask.height) return 0.0;
  long inter = 0, uni = 0;
  for (int y = 0; y < mask.height; ++y) {
    for (int x = 0; x < mask.width; ++x) {
      const bool a = mask.at(x, y) != 0, b = truth.at<std::uint8_t>(y, x) != 0;
      inter += a && b;
      uni += a || b;
    }
  }
  return uni ? static_cast<double>(inter) / static_cast<double>(uni) : 0.0;
}

}  // namespace pebbledem::vision
