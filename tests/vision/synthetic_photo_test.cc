// The renderer behind the samples: its ground truth against closed forms (the tests of the vision
// stage lean on it), and the same description giving the same files.
#include "pebbledem/vision/synthetic_photo.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "../test_support.h"
#include "photo_fixtures.h"

namespace pebbledem::vision {
namespace {
using testing::ReadFile;
using testing::TempDir;
constexpr double kPi = std::numbers::pi;

TEST(SyntheticPhoto, EllipsoidTruthMatchesClosedForms) {
  TempDir dir;
  SyntheticSolid s;
  s.length_mm = 40;
  s.width_mm = 26;
  s.height_mm = 16;
  const SyntheticTruth t = WriteSyntheticPhotoSet("e", s, SmallPhoto(), dir / "e");
  EXPECT_NEAR(t.length_mm, 40.0, 1e-9);
  EXPECT_NEAR(t.width_mm, 26.0, 1e-9);
  EXPECT_NEAR(t.height_mm, 16.0, 1e-9);
  // The tessellation's chords cut a little off the true solid: 0.05 % at this resolution.
  const double volume = 4.0 / 3.0 * kPi * 20 * 13 * 8;
  EXPECT_NEAR(t.volume_mm3, volume, 5e-4 * volume);
  const double front = kPi * 20 * 8, left = kPi * 13 * 8, top = kPi * 20 * 13;
  EXPECT_NEAR(t.views[0].silhouette_area_mm2, front, 3e-3 * front);
  EXPECT_NEAR(t.views[1].silhouette_area_mm2, left, 3e-3 * left);
  EXPECT_NEAR(t.views[2].silhouette_area_mm2, top, 3e-3 * top);
  EXPECT_EQ(t.views[1].length_mm, t.width_mm);
  EXPECT_EQ(t.views[2].height_mm, t.width_mm);
  // The shipped mask (pixel centres) has the supersampled area to within its outline's pixels.
  const cv::Mat mask =
      cv::imread((dir / "e" / "truth" / "top_mask.png").string(), cv::IMREAD_GRAYSCALE);
  EXPECT_NEAR(cv::countNonZero(mask) * 0.16 * 0.16, top, 5e-3 * top);
  const auto json = nlohmann::json::parse(ReadFile(dir / "e" / "truth.json"));
  EXPECT_NEAR(json["volume_mm3"].get<double>(), t.volume_mm3, 1e-9 * t.volume_mm3);
}

TEST(SyntheticPhoto, TheSameDescriptionGivesTheSameFiles) {
  TempDir dir;
  SyntheticSolid s;
  s.length_mm = 36;
  s.width_mm = 25;
  s.height_mm = 16;
  s.roughness = 0.06;
  s.exponent = 2.4;
  PhotoConditions p = SmallPhoto();
  p.mm_per_pixel = 0.2;
  p.seed = 9;
  WriteSyntheticPhotoSet("a", s, p, dir / "a");
  WriteSyntheticPhotoSet("a", s, p, dir / "b");
  for (const char* f :
       {"front.jpg", "left.jpg", "top.jpg", "pebble.toml", "truth.json", "truth/front_mask.png"}) {
    EXPECT_EQ(ReadFile(dir / "a" / f), ReadFile(dir / "b" / f)) << f;
  }
  p.seed = 10;  // another photograph of the same pebble
  WriteSyntheticPhotoSet("a", s, p, dir / "c");
  EXPECT_NE(ReadFile(dir / "a" / "front.jpg"), ReadFile(dir / "c" / "front.jpg"));
}

TEST(SyntheticPhoto, RefusesAPebbleThatCannotFitTheFrame) {
  TempDir dir;
  PhotoConditions p = SmallPhoto();
  p.mm_per_pixel = 0.05;  // 40 mm = 800 px in a 480 px frame
  const std::string message =
      testing::ErrorOf([&] { WriteSyntheticPhotoSet("big", SyntheticSolid{}, p, dir / "big"); });
  EXPECT_NE(message.find("mm_per_pixel = 0.05"), std::string::npos) << message;
}

// The share of a ring 2-3 px outside the true silhouette that is darker than `fraction` of the
// backdrop far from the pebble (more than 40 px from it).
double DarkRingShare(const std::filesystem::path& set, double fraction) {
  const cv::Mat photo = cv::imread((set / "front.png").string(), cv::IMREAD_GRAYSCALE);
  const cv::Mat mask =
      cv::imread((set / "truth" / "front_mask.png").string(), cv::IMREAD_GRAYSCALE);
  cv::Mat inner, outer, far;
  cv::dilate(mask, inner, cv::Mat(), cv::Point(-1, -1), 1);
  cv::dilate(mask, outer, cv::Mat(), cv::Point(-1, -1), 3);
  cv::dilate(mask, far, cv::Mat(), cv::Point(-1, -1), 40);
  std::vector<int> backdrop;
  for (int y = 0; y < photo.rows; ++y) {
    for (int x = 0; x < photo.cols; ++x) {
      if (!far.at<std::uint8_t>(y, x)) backdrop.push_back(photo.at<std::uint8_t>(y, x));
    }
  }
  std::nth_element(backdrop.begin(), backdrop.begin() + backdrop.size() / 2, backdrop.end());
  const double median = backdrop[backdrop.size() / 2];
  int ring = 0, dark = 0;
  for (int y = 0; y < photo.rows; ++y) {
    for (int x = 0; x < photo.cols; ++x) {
      if (!outer.at<std::uint8_t>(y, x) || inner.at<std::uint8_t>(y, x)) continue;
      ++ring;
      dark += photo.at<std::uint8_t>(y, x) < fraction * median;
    }
  }
  return static_cast<double>(dark) / ring;
}

// A desk lamp's shadow starts at the outline (the side away from the light, about half the
// ring round the pebble, is in its umbra: 0.4 of the light, with the contact shadow 0.3); a far
// light's shadow (displaced 12 px, umbra 0.65) leaves the ring lit.
TEST(SyntheticPhoto, ADeskLampsShadowStartsAtTheOutline) {
  TempDir dir;
  PhotoConditions lamp = SmallPhoto();
  lamp.jpeg = false;
  lamp.color = false;
  lamp.mm_per_pixel = 0.2;
  lamp.lamp_elevation_deg = 45.0;
  lamp.shadow_strength = 0.6;
  lamp.shadow_blur_px = 3.0;
  WriteSyntheticPhotoSet("lamp", SyntheticSolid{}, lamp, dir / "lamp");
  const double lamp_share = DarkRingShare(dir / "lamp", 0.45);
  EXPECT_GT(lamp_share, 0.25) << lamp_share;
  EXPECT_LT(lamp_share, 0.75) << lamp_share;  // the side towards the light stays lit
  PhotoConditions far = lamp;
  far.lamp_elevation_deg.reset();
  far.shadow_strength = 0.35;
  far.shadow_blur_px = 9.0;
  WriteSyntheticPhotoSet("far", SyntheticSolid{}, far, dir / "far");
  const double far_share = DarkRingShare(dir / "far", 0.45);
  EXPECT_LT(far_share, 0.05) << far_share;
}

}  // namespace
}  // namespace pebbledem::vision
