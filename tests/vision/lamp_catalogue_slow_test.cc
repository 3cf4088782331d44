// The vision stage on photographs it was not tuned on: the desk-lamp catalogue (LampCatalogue:
// soft shadows touching the outline, stones from basalt to limestone on paper, grey card and
// felt), rendered here with its ground truth (truth.json, truth/<view>_mask.png) and measured as
// `pebbledem process` does. Issue 20's yardstick; the figures per set are printed.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "../test_support.h"
#include "pebbledem/vision/contour.h"
#include "pebbledem/vision/synthetic_photo.h"
#include "truth_mask.h"

namespace pebbledem::vision {
namespace {
namespace fs = std::filesystem;

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

struct Measured {
  int processed = 0;
  std::vector<double> dimension_errors;  // |relative|, three per processed set
  std::vector<double> ious;              // three per processed set
  int region_views = 0;                  // views found by the region step
  double min_region_iou = 1.0;           // the worst of those views
  int colour_views = 0;                  // LoG outlines trimmed by the colour check
  int dark_line_views = 0;               // LoG outlines closed along the rim's dark line
  double min_log_iou = 1.0;              // the worst view not found by the region step
};

// " (region)", " (log+colour)": which step found a view, where it was not the LoG alone.
std::string Tag(Segmentation s) {
  return s == Segmentation::kLog ? "" : fmt::format(" ({})", ToString(s));
}

Measured MeasureCatalogue(const fs::path& root,
                          const ContourOptions& options,
                          bool print,
                          const std::vector<SyntheticSample>& catalogue = LampCatalogue()) {
  Measured m;
  for (const SyntheticSample& s : catalogue) {
    const fs::path folder = root / s.id;
    const auto truth = nlohmann::json::parse(testing::ReadFile(folder / "truth.json"));
    try {
      const PebbleContours c = ExtractContours(LoadPhotoSet(folder), options);
      ++m.processed;
      const auto& d = truth["dimensions_mm"];
      const double errors[3] = {c.length_mm / d["length"].get<double>() - 1.0,
                                c.width_mm / d["width"].get<double>() - 1.0,
                                c.height_mm / d["height"].get<double>() - 1.0};
      std::string ious;
      for (View view : kAllViews) {
        const ViewContour& v = c.view(view);
        const double iou =
            TruthIou(v.mask, folder / truth["views"][ToString(view)]["mask"].get<std::string>());
        m.ious.push_back(iou);
        if (v.segmentation == Segmentation::kRegion) {
          ++m.region_views;
          m.min_region_iou = std::min(m.min_region_iou, iou);
        } else {
          m.colour_views += v.segmentation == Segmentation::kLogAndColour ? 1 : 0;
          m.dark_line_views += v.segmentation == Segmentation::kLogAndDarkLine ? 1 : 0;
          m.min_log_iou = std::min(m.min_log_iou, iou);
        }
        ious += fmt::format(" {} {:.4f}{}", ToString(view), iou, Tag(v.segmentation));
      }
      for (double e : errors) m.dimension_errors.push_back(std::abs(e));
      if (print) {
        std::printf("%s\n",
                    fmt::format("{:<14} L {:+6.2f} %  W {:+6.2f} %  H {:+6.2f} %  IoU{}",
                                s.id,
                                100 * errors[0],
                                100 * errors[1],
                                100 * errors[2],
                                ious)
                        .c_str());
      }
    } catch (const Error& e) {
      if (print) std::printf("%-14s failed: %s\n", s.id.c_str(), e.what());
    }
  }
  return m;
}

TEST(LampCatalogue, TheRegionStepAndColourCheckFindThePebblesTheLogOutlineLosesOrWidens) {
  testing::TempDir dir;
  for (const SyntheticSample& s : LampCatalogue()) {
    WriteSyntheticPhotoSet(s.id, s.solid, s.photo, dir / s.id);
  }
  ContourOptions log_only;
  log_only.edge.region_fallback = false;
  log_only.edge.dark_line = false;
  log_only.edge.colour_check = false;
  std::printf("[ the LoG outline alone ]\n");
  const Measured before = MeasureCatalogue(dir.path(), log_only, true);
  std::printf("[ with the region step and the colour check ]\n");
  const Measured after = MeasureCatalogue(dir.path(), ContourOptions{}, true);
  std::printf(
      "processed %d -> %d of 24; views by the region step %d, LoG outlines trimmed by colour %d; "
      "dimensions median %.2f %% worst %.2f %%; IoU min %.4f median %.4f; LoG views' IoU min "
      "%.4f -> %.4f\n",
      before.processed,
      after.processed,
      after.region_views,
      after.colour_views,
      100 * Median(after.dimension_errors),
      100 * *std::max_element(after.dimension_errors.begin(), after.dimension_errors.end()),
      *std::min_element(after.ious.begin(), after.ious.end()),
      Median(after.ious),
      before.min_log_iou,
      after.min_log_iou);
  // Measured (2026-12-18, the colour check 2026-12-20, the long chains, the bridged gap and the
  // snap to the colour edge 2026-12-22): the LoG outline alone processes 19 of the 24 sets (15
  // before the long chains and the bridge: lamp-03-felt's left view now closes across the 76 px
  // where the stone's rim has the felt's grey); the other 5 are pale stones whose whole shaded
  // side meets the shadow (lamp-04, -13) and dark stones on felt found nowhere (lamp-06, -09,
  // -18). Its worst view is at IoU 0.958 (lamp-08-card: on grey card the outline takes in the
  // contact shadow's halo, dimensions 2.4-2.6 % large). With the region step and the colour check
  // all 24 (13 views by the region step), 55 LoG outlines trimmed by colour, the dimensions 0.40 %
  // median and 3.35 % worst (lamp-09-felt's height, a dark stone on felt; 5.05 % before the snap),
  // every view at IoU 0.973 or more (lamp-11-card's front; the region step's worst, lamp-09-felt's
  // left, 0.9738, was 0.961). Bounds, the issue's: every set; the median dimension error 1.5 %,
  // the worst 4 %; every view at 0.97 or more, where without the check one is under 0.965.
  EXPECT_LE(before.processed, 20);
  EXPECT_EQ(after.processed, 24);
  EXPECT_GE(after.region_views, 10);
  EXPECT_LE(Median(after.dimension_errors), 0.015);
  EXPECT_LE(*std::max_element(after.dimension_errors.begin(), after.dimension_errors.end()), 0.04);
  EXPECT_GE(after.min_region_iou, 0.97);
  EXPECT_LT(before.min_log_iou, 0.965);
  EXPECT_GE(after.min_log_iou, 0.97);
  EXPECT_GE(after.colour_views, 40);
}

// The hard catalogue (HardCatalogue): neutral stones, with no colour of their own, whose shaded
// side meets their shadow. Colour cannot tell stone from shadow there (the region step took in
// the shadow: views 8-11 % long, or refused), and the grey is the same on both sides of the rim,
// so the LoG finds no step; but the sheet right at the rim is darker still, and the dark line
// closes the LoG's outline there (DarkLineSilhouette). Against the renderer's truth.
TEST(HardCatalogue, TheRimsDarkLineClosesTheOutlineOfANeutralStoneMeetingItsShadow) {
  testing::TempDir dir;
  const std::vector<SyntheticSample> catalogue = HardCatalogue();
  for (const SyntheticSample& s : catalogue) {
    WriteSyntheticPhotoSet(s.id, s.solid, s.photo, dir / s.id);
  }
  ContourOptions no_dark_line;
  no_dark_line.edge.dark_line = false;
  std::printf("[ without the dark line ]\n");
  const Measured before = MeasureCatalogue(dir.path(), no_dark_line, true, catalogue);
  std::printf("[ with it ]\n");
  const Measured after = MeasureCatalogue(dir.path(), ContourOptions{}, true, catalogue);
  std::printf(
      "processed %d -> %d of 6; views closed along the dark line %d; dimensions median %.2f %% "
      "worst %.2f %%; IoU min %.4f\n",
      before.processed,
      after.processed,
      after.dark_line_views,
      100 * Median(after.dimension_errors),
      100 * *std::max_element(after.dimension_errors.begin(), after.dimension_errors.end()),
      *std::min_element(after.ious.begin(), after.ious.end()));
  // Measured (2026-12-25): without the dark line 3 of 6 (hard-01-card and hard-03-card: the
  // views contradict each other, the region step's outlines 8-32 % long; hard-04-paper: the
  // region step found part of the stone), and hard-02-card 6.4-7.5 % large in every dimension
  // (IoU 0.910-0.936: the region step took in the shadow in every view). With it all 6,
  // 11 views closed along the dark line, the dimensions 0.46 % median and 2.21 % worst
  // (hard-05-felt's height, by the region step), every view at IoU 0.9666 or more (hard-01-card's
  // top: the dark line's outline lies 1-2 px inside the rim). Bounds: the for the
  // dimensions; the views 0.96, under its 0.97 (the lamp catalogue's bound), as measured.
  EXPECT_LE(before.processed, 4);
  EXPECT_EQ(after.processed, 6);
  EXPECT_GE(after.dark_line_views, 8);
  EXPECT_LE(Median(after.dimension_errors), 0.015);
  EXPECT_LE(*std::max_element(after.dimension_errors.begin(), after.dimension_errors.end()), 0.04);
  EXPECT_GE(*std::min_element(after.ious.begin(), after.ious.end()), 0.96);
}

// The colour check on the desk-lamp catalogue's lamp-08-card: a grey stone (albedo 0.52) on grey
// card, whose rim is about as bright as the card, so the faint halo where it meets the sheet
// carries its LoG outline 2 to 4 px outwards on the lit side. Its outlines close, so the region
// step is not asked; the colour check cuts the halo's band away, against the renderer's truth.
// Off, the LoG's outline is kept as it is; on a grey photograph there is no colour to check.
// Slow (7 s in release, over a minute under ASan): GrabCut on nine 960 x 720 views.
TEST(ColourCheck, CutsTheHaloBandFromAGreyStonesOutlineOnGreyCard) {
  testing::TempDir dir;
  SyntheticSample s = LampCatalogue()[7];
  ASSERT_EQ(s.id, "lamp-08-card");
  const SyntheticTruth truth = WriteSyntheticPhotoSet(s.id, s.solid, s.photo, dir / s.id);
  const PhotoSet set = LoadPhotoSet(dir / s.id);
  ContourOptions log_only;
  log_only.edge.colour_check = false;
  const PebbleContours before = ExtractContours(set, log_only);
  const PebbleContours after = ExtractContours(set, ContourOptions{});
  for (View view : kAllViews) {
    SCOPED_TRACE(ToString(view));
    const fs::path truth_mask = dir / s.id / "truth" / (std::string(ToString(view)) + "_mask.png");
    EXPECT_EQ(before.view(view).segmentation, Segmentation::kLog);
    EXPECT_EQ(after.view(view).segmentation, Segmentation::kLogAndColour);
    EXPECT_GT(after.view(view).colour_agreement, 0.9);
    // Measured 0.958-0.974 without the check (under the 0.97 in two views), 0.985-0.994
    // with it.
    EXPECT_LT(TruthIou(before.view(view).mask, truth_mask), 0.976);
    EXPECT_GE(TruthIou(after.view(view).mask, truth_mask), 0.98);
  }
  // The halo made every dimension 1.4-2.5 % large; with the check within 1 % (measured
  // 0.1-0.5 %).
  EXPECT_GT(before.height_mm, 1.015 * truth.height_mm);
  EXPECT_NEAR(after.length_mm, truth.length_mm, 0.01 * truth.length_mm);
  EXPECT_NEAR(after.width_mm, truth.width_mm, 0.01 * truth.width_mm);
  EXPECT_NEAR(after.height_mm, truth.height_mm, 0.01 * truth.height_mm);

  s.photo.color = false;
  WriteSyntheticPhotoSet(s.id, s.solid, s.photo, dir / "grey");
  const PebbleContours grey = ExtractContours(LoadPhotoSet(dir / "grey"), ContourOptions{});
  for (View view : kAllViews) {
    EXPECT_EQ(grey.view(view).segmentation, Segmentation::kLog);
    EXPECT_LT(grey.view(view).colour_agreement, 0.0);
  }
}

}  // namespace
}  // namespace pebbledem::vision
