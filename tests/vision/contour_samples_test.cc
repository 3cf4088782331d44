// The vision stage on every shipped sample photo set (samples/photosets/), against the ground
// truth its renderer measured on the solid (truth.json, truth/<view>_mask.png): dimensions within
// 1.5 % or 2 pixels, silhouette area within 2 %, silhouette IoU at least 0.97 (issue 3).
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "../test_support.h"
#include "pebbledem/vision/contour.h"
#include "truth_mask.h"

namespace pebbledem::vision {
namespace {
namespace fs = std::filesystem;

const fs::path kSamples = fs::path(PEBBLEDEM_SAMPLES_DIR) / "photosets";

// Within 1.5 % of the truth, or within 2 pixels where that is the larger.
void ExpectDimension(double measured_mm, double truth_mm, double mm_per_px, const char* what) {
  const double tolerance = std::max(0.015 * truth_mm, 2.0 * mm_per_px);
  EXPECT_NEAR(measured_mm, truth_mm, tolerance) << what;
}

TEST(ContourSamples, EverySampleMatchesItsGroundTruth) {
  const auto sets = FindPhotoSets(kSamples);
  ASSERT_GE(sets.size(), 12u);
  for (const fs::path& folder : sets) {
    SCOPED_TRACE(folder.filename().string());
    const auto truth = nlohmann::json::parse(testing::ReadFile(folder / "truth.json"));
    const PebbleContours c = ExtractContours(LoadPhotoSet(folder), ContourOptions{});
    for (View view : kAllViews) {
      const std::string name(ToString(view));
      SCOPED_TRACE(name);
      const auto& t = truth["views"][name];
      const ViewContour& v = c.view(view);
      const double px = t["mm_per_pixel"].get<double>();
      ExpectDimension(v.length_mm(), t["length_mm"].get<double>(), px, "length");
      ExpectDimension(v.height_mm(), t["height_mm"].get<double>(), px, "height");
      const double area = t["silhouette_area_mm2"].get<double>();
      EXPECT_NEAR(v.area_mm2(), area, 0.02 * area);
      const double iou = TruthIou(v.mask, folder / t["mask"].get<std::string>());
      EXPECT_GE(iou, 0.97);
      std::printf("%-20s %-5s length %+6.2f %%  height %+6.2f %%  area %+6.2f %%  IoU %.4f\n",
                  folder.filename().c_str(),
                  name.c_str(),
                  100 * (v.length_mm() / t["length_mm"].get<double>() - 1),
                  100 * (v.height_mm() / t["height_mm"].get<double>() - 1),
                  100 * (v.area_mm2() / area - 1),
                  iou);
    }
    const auto& d = truth["dimensions_mm"];
    const double px = truth["views"]["front"]["mm_per_pixel"].get<double>();
    ExpectDimension(c.length_mm, d["length"].get<double>(), px, "pebble length");
    ExpectDimension(c.width_mm, d["width"].get<double>(), px, "pebble width");
    ExpectDimension(c.height_mm, d["height"].get<double>(), px, "pebble height");
    EXPECT_TRUE(c.warnings.empty()) << c.warnings.front();
  }
}

}  // namespace
}  // namespace pebbledem::vision
