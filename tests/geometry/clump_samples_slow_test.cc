// Photographs to clumps on every shipped sample (issue 4's acceptance): the vision stage, then
// both builders at their default counts, against the renderer's ground truth.
#include <cstdio>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../test_support.h"
#include "pebbledem/geometry/clump_builder.h"
#include "pebbledem/vision/contour.h"
#include "pebbledem/vision/synthetic_photo.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

namespace pebbledem::geometry {
namespace {
namespace fs = std::filesystem;

const fs::path kSamples = fs::path(PEBBLEDEM_SAMPLES_DIR) / "photosets";

// The ellipsoid photo set: dimensions within 2 % and the union's volume within 3 % of the
// ellipsoid's, with both builders.
TEST(ClumpSamples, EllipsoidPhotoSetGivesTheEllipsoid) {
  const fs::path folder = kSamples / "ellipsoid-01";
  const auto truth = nlohmann::json::parse(testing::ReadFile(folder / "truth.json"));
  const auto contours =
      vision::ExtractContours(vision::LoadPhotoSet(folder), vision::ContourOptions{});
  for (Builder b : {Builder::kThreeView, Builder::kVisualHull}) {
    SCOPED_TRACE(std::string(ToString(b)));
    ClumpBuilderOptions o;
    o.builder = b;
    const ClumpBuild r = BuildClump(contours, o);
    const auto& d = truth["dimensions_mm"];
    EXPECT_NEAR(
        r.clump.dimensions_mm.length, d["length"].get<double>(), 0.02 * d["length"].get<double>());
    EXPECT_NEAR(
        r.clump.dimensions_mm.width, d["width"].get<double>(), 0.02 * d["width"].get<double>());
    EXPECT_NEAR(
        r.clump.dimensions_mm.height, d["height"].get<double>(), 0.02 * d["height"].get<double>());
    const double volume = truth["volume_mm3"].get<double>();
    EXPECT_NEAR(r.clump.volume_m3 * 1e9, volume, 0.03 * volume);
  }
}

// Every sample: each projection of the clump against its view's detected silhouette, IoU at least
// 0.90 at the default count, and the count-versus-error table improving with the count (within
// 0.01 of IoU, 1 % of volume).
TEST(ClumpSamples, EverySampleMatchesItsSilhouettes) {
  const auto sets = vision::FindPhotoSets(kSamples);
  ASSERT_GE(sets.size(), 12u);
  for (const fs::path& folder : sets) {
    SCOPED_TRACE(folder.filename().string());
    const auto contours =
        vision::ExtractContours(vision::LoadPhotoSet(folder), vision::ContourOptions{});
    for (Builder b : {Builder::kThreeView, Builder::kVisualHull}) {
      SCOPED_TRACE(std::string(ToString(b)));
      ClumpBuilderOptions o;
      o.builder = b;
      const ClumpBuild r = BuildClump(contours, o);
      std::printf("%-20s %s\n", folder.filename().c_str(), r.summary.BriefReport().c_str());
      for (double iou : r.summary.iou) EXPECT_GE(iou, 0.90);
      for (std::size_t k = 1; k < r.summary.table.size(); ++k) {
        const CountRow& lo = r.summary.table[k - 1];
        const CountRow& hi = r.summary.table[k];
        for (int v = 0; v < 3; ++v) EXPECT_GE(hi.iou[v], lo.iou[v] - 0.01) << hi.spheres;
        EXPECT_GE(hi.volume_mm3, 0.99 * lo.volume_mm3) << hi.spheres;
      }
    }
  }
}

// An egg-shaped pebble photographed, and the same photographs with the top view mirrored (taken
// from below the glass, say): the clump is the same pebble.
TEST(ClumpSamples, AMirroredPhotographGivesTheSameClump) {
  testing::TempDir dir;
  vision::SyntheticSolid egg;
  egg.length_mm = 40;
  egg.width_mm = 26;
  egg.height_mm = 18;
  egg.taper = 0.25;
  vision::PhotoConditions photo;
  photo.width_px = 640;
  photo.height_px = 480;
  photo.mm_per_pixel = 0.12;
  photo.jpeg = false;
  photo.seed = 4;
  vision::WriteSyntheticPhotoSet("egg", egg, photo, dir / "egg");
  fs::copy(dir / "egg", dir / "mirrored", fs::copy_options::recursive);
  const cv::Mat top = cv::imread((dir / "egg" / "top.png").string(), cv::IMREAD_UNCHANGED);
  cv::Mat flipped;
  cv::flip(top, flipped, 1);
  cv::imwrite((dir / "mirrored" / "top.png").string(), flipped);
  for (Builder b : {Builder::kThreeView, Builder::kVisualHull}) {
    SCOPED_TRACE(std::string(ToString(b)));
    ClumpBuilderOptions o;
    o.builder = b;
    const ClumpBuild a = BuildClump(
        vision::ExtractContours(vision::LoadPhotoSet(dir / "egg"), vision::ContourOptions{}), o);
    const ClumpBuild m = BuildClump(
        vision::ExtractContours(vision::LoadPhotoSet(dir / "mirrored"), vision::ContourOptions{}),
        o);
    EXPECT_NEAR(m.clump.volume_m3, a.clump.volume_m3, 0.01 * a.clump.volume_m3);
    EXPECT_NEAR(
        m.summary.hull_volume_mm3, a.summary.hull_volume_mm3, 0.005 * a.summary.hull_volume_mm3);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(m.clump.inertia_over_density_m5[k],
                  a.clump.inertia_over_density_m5[k],
                  0.02 * a.clump.inertia_over_density_m5[k]);
    }
    EXPECT_NEAR(m.clump.dimensions_mm.length, a.clump.dimensions_mm.length, 0.2);
    for (int v = 0; v < 3; ++v) EXPECT_NEAR(m.summary.iou[v], a.summary.iou[v], 0.01);
  }
}

}  // namespace
}  // namespace pebbledem::geometry
