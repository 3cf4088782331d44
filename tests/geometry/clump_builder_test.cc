// The clump builders on analytic views (no photographs): an ellipsoid's three ellipses, as the
// vision stage would hand them over, against the ellipsoid's dimensions and volume.
#include "pebbledem/geometry/clump_builder.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../test_support.h"
#include "pebbledem/clump/clump.h"
#include "pebbledem/core/csv.h"
#include "pebbledem/geometry/library_build.h"

namespace pebbledem::geometry {
namespace {
using vision::View;
constexpr double kPi = std::numbers::pi;

// The view of an ellipse with semi-axes a (along the chord) and b (across), mm, as contours:
// sampled curves in units, an outline in "pixels" of 0.05 mm with the chord along the image x.
vision::ViewContour EllipseView(View view, double a, double b, double taper = 0.0) {
  constexpr double kMmPerPx = 0.05;
  vision::ViewContour v;
  v.view = view;
  v.mm_per_pixel = kMmPerPx;
  v.rotation_deg = 0.0;
  const double a_px = a / kMmPerPx, b_px = b / kMmPerPx;
  const Eigen::Vector2d centre(600, 400);
  v.chord_start_px = centre - Eigen::Vector2d(a_px, 0);
  v.chord_end_px = centre + Eigen::Vector2d(a_px, 0);
  v.length_px = 2 * a_px;
  v.height_px = 2 * b_px;
  auto half = [&](double u) {  // u in [-1, 1] along the chord; mm across
    return b * std::sqrt(std::max(0.0, 1.0 - u * u)) * (1.0 + taper * u);
  };
  for (int k = 0; k <= 200; ++k) {
    const double x = k / 2.0, u = x / 50.0 - 1.0;
    v.x.push_back(x);
    v.z_upper.push_back(half(u) / (2 * a) * 100.0);
    v.z_lower.push_back(-half(u) / (2 * a) * 100.0);
  }
  for (int k = 0; k < 720; ++k) {
    const double t = 2 * kPi * k / 720;
    const double u = std::cos(t);
    // Image y points down: the upper half (z > 0) is at smaller y.
    const double side = std::sin(t) >= 0.0 ? 1.0 : -1.0;
    v.outline_px.push_back(centre + Eigen::Vector2d(a_px * u, -side * half(u) / kMmPerPx));
  }
  v.area_px = kPi * a_px * b_px;
  return v;
}

vision::PebbleContours Ellipsoid(double l, double w, double h) {
  vision::PebbleContours c;
  c.id = "ellipsoid";
  c.views[0] = EllipseView(View::kFront, l / 2, h / 2);
  c.views[1] = EllipseView(View::kLeft, w / 2, h / 2);
  c.views[2] = EllipseView(View::kTop, l / 2, w / 2);
  c.length_mm = l;
  c.width_mm = w;
  c.height_mm = h;
  return c;
}

TEST(ClumpBuilder, EllipsoidDimensionsAndVolumeWithBothBuilders) {
  const double l = 42, w = 30, h = 21;
  const double volume = 4.0 / 3.0 * kPi * (l / 2) * (w / 2) * (h / 2);
  for (Builder b : {Builder::kThreeView, Builder::kVisualHull}) {
    SCOPED_TRACE(std::string(ToString(b)));
    ClumpBuilderOptions o;
    o.builder = b;
    const ClumpBuild r = BuildClump(Ellipsoid(l, w, h), o);
    EXPECT_NEAR(r.clump.dimensions_mm.length, l, 0.02 * l);
    EXPECT_NEAR(r.clump.dimensions_mm.width, w, 0.02 * w);
    EXPECT_NEAR(r.clump.dimensions_mm.height, h, 0.02 * h);
    EXPECT_NEAR(r.clump.volume_m3 * 1e9, volume, 0.03 * volume);
    EXPECT_LE(r.summary.spheres_after, o.target_spheres);
    EXPECT_EQ(r.clump.builder, ToString(b));
    // The scaled-section solid of an ellipsoid is the ellipsoid itself (less what eq. (1) cuts off
    // at the tips, where the contour's tangent is vertical and a polynomial's cannot be).
    EXPECT_NEAR(r.summary.section_volume_mm3, volume, 0.01 * volume);
    // The visual hull of three ellipses is the tricylinder's share more: 8 (2 - sqrt 2) / (4/3 pi).
    const double hull = volume * 8 * (2 - std::sqrt(2.0)) / (4.0 / 3.0 * kPi);
    EXPECT_NEAR(r.summary.hull_volume_mm3, hull, 0.01 * hull);
    for (double iou : r.summary.iou) EXPECT_GT(iou, 0.93);
    // Mass properties of the union against the ellipsoid's, I_x = V (b^2 + c^2) / 5.
    const double ix = volume * ((w / 2) * (w / 2) + (h / 2) * (h / 2)) / 5.0 * 1e-15;
    EXPECT_NEAR(r.clump.inertia_over_density_m5.x(), ix, 0.06 * ix);
    EXPECT_FALSE(r.summary.top_x_flipped);
  }
}

TEST(ClumpBuilder, CountTableImprovesWithTheSphereCount) {
  for (Builder b : {Builder::kThreeView, Builder::kVisualHull}) {
    SCOPED_TRACE(std::string(ToString(b)));
    ClumpBuilderOptions o;
    o.builder = b;
    const ClumpBuild r = BuildClump(Ellipsoid(40, 26, 17), o);
    ASSERT_EQ(r.summary.table.size(), 5u);
    for (std::size_t k = 1; k < r.summary.table.size(); ++k) {
      const CountRow& lo = r.summary.table[k - 1];
      const CountRow& hi = r.summary.table[k];
      EXPECT_LT(lo.spheres, hi.spheres);
      for (int v = 0; v < 3; ++v) EXPECT_GE(hi.iou[v], lo.iou[v] - 0.01) << hi.spheres;
      EXPECT_GE(hi.volume_mm3, lo.volume_mm3 * 0.99) << hi.spheres;
    }
  }
}

// An egg: one end blunter. The top view handed over the other way round (mirrored along its
// chord, as after a half turn of the photograph) must give the same clump.
TEST(ClumpBuilder, AMirroredViewGivesTheSameClump) {
  vision::PebbleContours egg;
  egg.id = "egg";
  egg.views[0] = EllipseView(View::kFront, 20, 9, 0.25);
  egg.views[1] = EllipseView(View::kLeft, 13, 9);
  egg.views[2] = EllipseView(View::kTop, 20, 13, 0.25);
  vision::PebbleContours mirrored = egg;
  mirrored.views[2] = EllipseView(View::kTop, 20, 13, -0.25);
  for (Builder b : {Builder::kThreeView, Builder::kVisualHull}) {
    SCOPED_TRACE(std::string(ToString(b)));
    ClumpBuilderOptions o;
    o.builder = b;
    o.voxels_along_length = 80;  // coarser than the default: three builds per builder here
    o.table_counts.clear();
    const ClumpBuild a = BuildClump(egg, o);
    const ClumpBuild m = BuildClump(mirrored, o);
    EXPECT_FALSE(a.summary.top_x_flipped);
    EXPECT_TRUE(m.summary.top_x_flipped);
    EXPECT_NEAR(m.clump.volume_m3, a.clump.volume_m3, 0.005 * a.clump.volume_m3);
    EXPECT_NEAR(
        m.summary.hull_volume_mm3, a.summary.hull_volume_mm3, 0.005 * a.summary.hull_volume_mm3);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(m.clump.inertia_over_density_m5[k],
                  a.clump.inertia_over_density_m5[k],
                  0.01 * a.clump.inertia_over_density_m5[k]);
    }
    EXPECT_NEAR(m.clump.dimensions_mm.length, a.clump.dimensions_mm.length, 0.1);
    // Had the views been joined the wrong way round, the hull would lose the egg's blunt end.
    vision::PebbleContours wrong = egg;
    wrong.views[0] = EllipseView(View::kFront, 20, 9, -0.25);
    wrong.views[2] = EllipseView(View::kTop, 20, 13, 0.25);
    ClumpBuilderOptions no_match = o;
    const ClumpBuild w = BuildClump(wrong, no_match);
    EXPECT_TRUE(w.summary.top_x_flipped);
  }
}

TEST(ClumpBuilder, TemplateRoundTripsWithItsDetails) {
  const ClumpBuild r = BuildClump(Ellipsoid(40, 26, 17), ClumpBuilderOptions{});
  testing::TempDir dir;
  clump::WriteClump(dir / "c.json", r.clump);
  const clump::ClumpTemplate back = clump::ReadClump(dir / "c.json");
  EXPECT_EQ(back.spheres.size(), r.clump.spheres.size());
  EXPECT_EQ(back.details_json, r.clump.details_json);
  const auto details = nlohmann::json::parse(back.details_json);
  EXPECT_EQ(details["fits"]["front"]["upper"]["a"].size(), 7u);
  EXPECT_EQ(details["count_table"].size(), 5u);
  EXPECT_NEAR(details["source"]["dimensions_mm_from_views"]["length"].get<double>(), 40.0, 1e-12);
  EXPECT_EQ(details["spheres"].get<int>(), r.summary.spheres_after);
  ASSERT_TRUE(back.validation.has_value());
  EXPECT_NEAR(back.validation->silhouette_iou_front, r.summary.iou[0], 1e-12);
}

TEST(ClumpBuilder, FigureDrawsEachViewsSilhouetteAndEverySphere) {
  const ClumpBuild r = BuildClump(Ellipsoid(40, 26, 17), ClumpBuilderOptions{});
  const std::string svg = ClumpFigureSvg(r);
  auto count = [&](const std::string& what) {
    std::size_t n = 0;
    for (std::size_t at = svg.find(what); at != std::string::npos; at = svg.find(what, at + 1)) ++n;
    return n;
  };
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_EQ(count("<circle"), 3 * r.clump.spheres.size());
  EXPECT_EQ(count("<path"), 3u);
  EXPECT_NE(svg.find(fmt::format("IoU {:.3f}", r.summary.iou[0])), std::string::npos);
  EXPECT_EQ(r.summary.spheres_mm.size(), r.clump.spheres.size());
}

// The library build (issue 23: in geometry, the command only wiring): two ellipsoids and a pebble
// whose view has no height. The bad one is listed and the others go on; the folder reads back
// as a library of the two, with their true volumes, and validation.csv's flags are the
// JudgeValidation verdicts, which say "warn" exactly where a clump's status does.
TEST(LibraryBuild, BuildsValidatesAndWritesTheLibraryAndListsAFailure) {
  testing::TempDir dir;
  const double l = 42, w = 30, h = 21;
  const double volume = 4.0 / 3.0 * kPi * (l / 2) * (w / 2) * (h / 2);
  std::vector<PebbleToBuild> pebbles(3);
  pebbles[0] = {Ellipsoid(l, w, h), "set-a", volume};
  pebbles[0].contours.id = "a";
  pebbles[1] = {Ellipsoid(l, w, h), "set-flat", std::nullopt};
  pebbles[1].contours.id = "flat";
  for (double& z : pebbles[1].contours.views[0].z_upper) z = 0.0;
  for (double& z : pebbles[1].contours.views[0].z_lower) z = 0.0;
  // The true volume 10 % off: its truth check must warn.
  pebbles[2] = {Ellipsoid(36, 24, 18), "set-b", 1.1 * (4.0 / 3.0 * kPi * 18 * 12 * 9)};
  pebbles[2].contours.id = "b";
  LibraryBuildOptions o;
  o.threads = 2;
  o.progress.quiet = true;
  o.validation.mesh_subdivisions = 1;
  o.source = "analytic";
  const LibraryBuildSummary s = BuildLibrary(pebbles, dir.path(), o);
  ASSERT_EQ(s.failures.size(), 1u);
  EXPECT_EQ(s.failures[0].source, "set-flat");
  EXPECT_NE(s.failures[0].message.find("set-flat: front view: the fitted outline has no height"),
            std::string::npos)
      << s.failures[0].message;
  ASSERT_EQ(s.built.size(), 2u);
  EXPECT_EQ(s.clumps_in_library, 2u);
  const clump::Library lib = clump::ReadLibrary(dir.path());
  ASSERT_EQ(lib.clumps.size(), 2u);
  EXPECT_EQ(lib.source, "analytic");
  EXPECT_EQ(lib.clumps[0].id, "a");
  ASSERT_TRUE(lib.clumps[0].validation && lib.clumps[0].validation->volume_error_vs_truth);
  // The union against the ellipsoid's exact volume: the builder's 3 % (the test above).
  EXPECT_NEAR(*lib.clumps[0].validation->volume_error_vs_truth, 0.0, 0.03);
  EXPECT_NEAR(*lib.clumps[1].validation->volume_error_vs_truth, 1.0 / 1.1 - 1.0, 0.03);
  for (const char* f : {"clumps.csv",
                        "count_table.csv",
                        "validation_thresholds.csv",
                        "meshes/a.glb",
                        "meshes/b.glb",
                        "meshes/library.glb",
                        "meshes/preview/a.glb",
                        "figures/a.svg",
                        "figures/b.svg"}) {
    EXPECT_TRUE(std::filesystem::is_regular_file(dir / f)) << f;
  }
  const auto rows = ReadCsvCells(dir / "validation.csv");
  ASSERT_EQ(rows.size(), 3u);
  const auto& header = rows[0];
  auto col = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  for (std::size_t r = 1; r < rows.size(); ++r) {
    const clump::ClumpTemplate& c = lib.clumps[r - 1];
    const ValidationVerdict v = JudgeValidation(c, o.validation);
    EXPECT_EQ(rows[r][col("truth_flag")], v.truth ? "pass" : "warn") << c.id;
    EXPECT_EQ(rows[r][col("iou_flag")], v.silhouette_iou ? "pass" : "warn") << c.id;
    EXPECT_EQ(rows[r][col("mesh_flag")], v.mesh ? "pass" : "warn") << c.id;
    const bool all = v.silhouette_iou && v.visual_hull && v.truth && v.hausdorff && v.mesh;
    EXPECT_EQ(c.validation->status, all ? "pass" : "warn") << c.id;
  }
  EXPECT_EQ(rows[2][col("truth_flag")], "warn");
  EXPECT_EQ(rows[1][col("truth_flag")], "pass");
}

TEST(ClumpBuilder, BadOptionsAreNamed) {
  ClumpBuilderOptions o;
  o.target_spheres = 0;
  EXPECT_NE(testing::ErrorOf([&] { o.Validate(); }).find("target_spheres = 0"), std::string::npos);
  EXPECT_NE(testing::ErrorOf([] { BuilderFromString("voxel"); }).find("\"voxel\""),
            std::string::npos);
  EXPECT_EQ(BuilderFromString("visual-hull"), Builder::kVisualHull);
}

}  // namespace
}  // namespace pebbledem::geometry
