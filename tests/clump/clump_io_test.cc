#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "../test_support.h"
#include "pebbledem/clump/clump.h"
#include "pebbledem/core/error.h"
#include "pebbledem/core/metadata.h"

namespace pebbledem::clump {
namespace {

using pebbledem::testing::ErrorOf;

using testing::TempDir;
using testing::WriteFile;

ClumpTemplate Dumbbell() {
  ClumpTemplate c = MakeSingleSphere("d", 0.004);
  c.id = "dumbbell";
  c.builder = "test";
  c.spheres = {{Eigen::Vector3d(-0.004, 0, 0), 0.004}, {Eigen::Vector3d(0.004, 0, 0), 0.004}};
  c.volume_m3 *= 2.0;
  c.validation = Validation{};
  c.validation->silhouette_iou_front = 0.91;
  c.validation->silhouette_iou_left = 0.92;
  c.validation->silhouette_iou_top = 0.93;
  c.validation->volume_error_vs_visual_hull = -0.04;
  c.validation->volume_error_vs_truth = 0.012;
  c.validation->hausdorff_to_visual_hull_mm = 1.5;
  c.validation->mesh = MeshCheck{120, 236, true, false, 5.1e-7, 3.2e-4};
  c.validation->shape = ShapeDescriptors{0.5, 1.0, 0.79, 0.88};
  c.validation->status = "warn";
  c.validation->warnings = {"silhouette IoU 0.91 (front) < 0.95"};
  return c;
}

TEST(SingleSphere, HasTheClosedFormMassProperties) {
  const double r = 0.01;
  const ClumpTemplate s = MakeSingleSphere("s", r);
  const double v = 4.0 / 3.0 * std::numbers::pi * std::pow(r, 3);
  EXPECT_NEAR(s.volume_m3, v, 1e-18);
  // Solid sphere: I = 2/5 m r^2, divided by density: 2/5 V r^2 = 8/15 pi r^5.
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(
        s.inertia_over_density_m5[k], 8.0 / 15.0 * std::numbers::pi * std::pow(r, 5), 1e-22);
  }
  EXPECT_DOUBLE_EQ(s.BoundingRadius(), r);
}

TEST(ClumpJson, RoundTripsEveryField) {
  TempDir dir;
  const ClumpTemplate c = Dumbbell();
  WriteClump(dir / "dumbbell.json", c);
  const ClumpTemplate back = ReadClump(dir / "dumbbell.json");
  EXPECT_EQ(back.id, "dumbbell");
  EXPECT_EQ(back.builder, "test");
  ASSERT_EQ(back.spheres.size(), 2u);
  EXPECT_EQ(back.spheres[1].center, c.spheres[1].center);
  EXPECT_EQ(back.spheres[1].radius, c.spheres[1].radius);
  EXPECT_EQ(back.volume_m3, c.volume_m3);
  EXPECT_EQ(back.inertia_over_density_m5, c.inertia_over_density_m5);
  EXPECT_DOUBLE_EQ(back.dimensions_mm.length, 8.0);
  ASSERT_TRUE(back.validation.has_value());
  EXPECT_DOUBLE_EQ(back.validation->silhouette_iou_left, 0.92);
  EXPECT_DOUBLE_EQ(back.validation->volume_error_vs_visual_hull, -0.04);
  EXPECT_EQ(back.validation->volume_error_vs_truth, 0.012);
  EXPECT_EQ(back.validation->hausdorff_to_visual_hull_mm, 1.5);
  EXPECT_FALSE(back.validation->hausdorff_to_truth_mm.has_value());
  ASSERT_TRUE(back.validation->mesh.has_value());
  EXPECT_EQ(back.validation->mesh->triangles, 236);
  EXPECT_TRUE(back.validation->mesh->closed);
  EXPECT_DOUBLE_EQ(back.validation->mesh->area_m2, 3.2e-4);
  ASSERT_TRUE(back.validation->shape.has_value());
  EXPECT_DOUBLE_EQ(back.validation->shape->sphericity, 0.79);
  EXPECT_EQ(back.validation->status, "warn");
  EXPECT_EQ(back.validation->warnings, c.validation->warnings);
  EXPECT_DOUBLE_EQ(back.BoundingRadius(), 0.008);
}

TEST(ClumpJson, ShippedDumbbellMatchesTheParallelAxisTheorem) {
  const ClumpTemplate c =
      ReadClump(std::filesystem::path(PEBBLEDEM_SAMPLES_DIR) / "library" / "dumbbell-20mm.json");
  // Two touching spheres of r = 5 mm at x = -r, +r: the union is the sum exactly.
  const double r = 0.005;
  const double v1 = 4.0 / 3.0 * std::numbers::pi * r * r * r;
  EXPECT_NEAR(c.volume_m3 / (2 * v1), 1.0, 1e-12);
  EXPECT_NEAR(c.inertia_over_density_m5[0] / (2 * 0.4 * v1 * r * r), 1.0, 1e-12);
  EXPECT_NEAR(c.inertia_over_density_m5[1] / (2 * (0.4 * v1 * r * r + v1 * r * r)), 1.0, 1e-12);
  EXPECT_NEAR(c.inertia_over_density_m5[2] / (2 * (0.4 * v1 * r * r + v1 * r * r)), 1.0, 1e-12);
}

TEST(ClumpJson, BadFieldsAreNamed) {
  TempDir dir;
  const auto f = dir / "c.json";
  const std::string good_tail =
      R"("dimensions_mm":{"length":1,"width":1,"height":1},"spheres":[[0,0,0,0.01]],)"
      R"("volume_m3":4e-6,"inertia_over_density_m5":[1e-10,1e-10,1e-10]})";
  WriteFile(f, R"({"format_version":1,"builder":"x",)" + good_tail);
  EXPECT_EQ(ErrorOf([&] { ReadClump(f); }), f.string() + ": id: missing: expected a string");

  WriteFile(f,
            R"({"format_version":1,"id":"a","builder":"x",)"
            R"("dimensions_mm":{"length":1,"width":1,"height":1},"spheres":[[0,0,0,-0.01]],)"
            R"("volume_m3":4e-6,"inertia_over_density_m5":[1e-10,1e-10,1e-10]})");
  EXPECT_EQ(ErrorOf([&] { ReadClump(f); }),
            f.string() + ": spheres[0] = [0,0,0,-0.01]: expected a radius r > 0");

  WriteFile(f,
            R"({"format_version":1,"id":"a","builder":"x",)"
            R"("dimensions_mm":{"length":1,"width":1,"height":1},"spheres":[[0,0,0,0.01]],)"
            R"("volume_m3":4e-6,"inertia_over_density_m5":[1e-10,1e-10,3e-10]})");
  EXPECT_NE(ErrorOf([&] { ReadClump(f); }).find("inertia_over_density_m5"), std::string::npos);

  WriteFile(f, R"({"format_version":9,"id":"a"})");
  EXPECT_EQ(ErrorOf([&] { ReadClump(f); }),
            f.string() +
                ": format_version = 9: expected at most 1: the file was written by a newer "
                "pebbledem than this one (" +
                std::string(Version()) + ")");

  WriteFile(f, R"({"format_version":1,)");
  EXPECT_NE(ErrorOf([&] { ReadClump(f); }).find(f.string() + ": not valid JSON"),
            std::string::npos);
}

// A clump of more spheres than kMaxClumpSpheres, and a file above kMaxClumpFileBytes, are
// refused naming the file (a 1e6-sphere clump cost 4.7 GB downstream); the limit itself reads.
TEST(ClumpJson, AClumpAboveTheSizeLimitsIsRefused) {
  TempDir dir;
  const auto f = dir / "c.json";
  const auto clump_of = [](std::size_t n) {
    std::string spheres;
    for (std::size_t i = 0; i < n; ++i) spheres += (i ? "," : "") + std::string("[0,0,0,0.01]");
    return R"({"format_version":1,"id":"a","builder":"x",)"
           R"("dimensions_mm":{"length":1,"width":1,"height":1},"spheres":[)" +
           spheres + R"(],"volume_m3":4e-6,"inertia_over_density_m5":[1e-10,1e-10,1e-10]})";
  };
  WriteFile(f, clump_of(kMaxClumpSpheres + 1));
  EXPECT_EQ(ErrorOf([&] { ReadClump(f); }),
            f.string() +
                ": spheres = an array of 10001: expected at most 10000 spheres (a "
                "library's clumps hold 20-50)");
  WriteFile(f, clump_of(kMaxClumpSpheres));
  EXPECT_EQ(ReadClump(f).spheres.size(), kMaxClumpSpheres);
  WriteFile(f, clump_of(1) + std::string(kMaxClumpFileBytes, ' '));
  EXPECT_NE(ErrorOf([&] { ReadClump(f); }).find(f.string() + ": 16777" /* bytes */),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { ReadClump(f); }).find("above the limit of 16 MiB"), std::string::npos);
}

TEST(ClumpLibrary, AnIdOrAPathThatWouldLeaveTheFolderIsRefusedAndTheOthersLoad) {
  TempDir dir;
  WriteLibrary(dir.path(), "test", {Dumbbell(), MakeSingleSphere("ball", 0.003)});
  // A clump whose id would become a path outside the library's meshes and figures.
  std::string text = testing::ReadFile(dir / "dumbbell.json");
  const std::size_t at = text.find("\"dumbbell\"");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 10, "\"../evil\"");
  WriteFile(dir / "dumbbell.json", text);
  // And an index entry that points outside the folder.
  std::string index = testing::ReadFile(dir / "library.json");
  const std::size_t ball = index.find("\"ball.json\"");
  ASSERT_NE(ball, std::string::npos);
  index.insert(ball, "\"../outside.json\", ");
  WriteFile(dir / "library.json", index);
  const Library lib = ReadLibrary(dir.path());
  ASSERT_EQ(lib.clumps.size(), 1u);
  EXPECT_EQ(lib.clumps[0].id, "ball");
  ASSERT_EQ(lib.failures.size(), 2u);
  EXPECT_NE(lib.failures[0].message.find("id = \"../evil\""), std::string::npos)
      << lib.failures[0].message;
  EXPECT_NE(lib.failures[1].message.find("clumps[1] = \"../outside.json\""), std::string::npos)
      << lib.failures[1].message;
}

TEST(ClumpLibrary, WritesAndReadsBack) {
  TempDir dir;
  WriteLibrary(dir.path(), "test", {Dumbbell(), MakeSingleSphere("ball", 0.003)});
  const Library lib = ReadLibrary(dir.path());
  ASSERT_EQ(lib.clumps.size(), 2u);
  EXPECT_EQ(lib.clumps[1].id, "ball");
  EXPECT_EQ(lib.files[0], "dumbbell.json");
  EXPECT_EQ(lib.source, "test");
  EXPECT_TRUE(lib.failures.empty());
}

TEST(ClumpLibrary, BatchGoesOnPastOneBadClump) {
  TempDir dir;
  WriteLibrary(dir.path(), "test", {Dumbbell(), MakeSingleSphere("ball", 0.003)});
  WriteFile(dir / "dumbbell.json", "{ broken");
  const Library lib = ReadLibrary(dir.path());
  ASSERT_EQ(lib.clumps.size(), 1u);
  EXPECT_EQ(lib.clumps[0].id, "ball");
  ASSERT_EQ(lib.failures.size(), 1u);
  EXPECT_EQ(lib.failures[0].file, dir / "dumbbell.json");
  EXPECT_NE(lib.failures[0].message.find("not valid JSON"), std::string::npos);
}

TEST(ClumpLibrary, MissingIndexIsAClearError) {
  TempDir dir;
  EXPECT_EQ(ErrorOf([&] { ReadLibrary(dir.path()); }),
            (dir / "library.json").string() +
                ": no such file (expected a clump library folder with library.json)");
}

}  // namespace
}  // namespace pebbledem::clump
