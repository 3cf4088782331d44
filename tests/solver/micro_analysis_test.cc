// The compression test's measurements against closed forms: Table 2's means and shares, the
// force distribution, the direction histograms, the porosity and surface of known beds, and the
// draw table of the configuration.

#include "pebbledem/solver/micro_analysis.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "../test_support.h"
#include "pebbledem/core/config.h"

namespace pebbledem::solver {
namespace {

using Eigen::Vector3d;

ContactRecord Contact(int a, int b, const Vector3d& normal, double fn, const Vector3d& ft) {
  ContactRecord r;
  r.clump_a = a;
  r.clump_b = b;
  r.normal = normal.normalized();
  r.force_on_a = -fn * r.normal + ft;
  r.normal_force = fn;
  r.tangential_force = ft.norm();
  return r;
}

TEST(ContactForces, MeansAndSharesOfTwoKnownContacts) {
  // (fn, ft) = (3, 4) and (1, 0); a wall contact that must not count.
  const std::vector<ContactRecord> c = {Contact(0, 1, Vector3d::UnitZ(), 3.0, Vector3d(4, 0, 0)),
                                        Contact(1, 2, Vector3d::UnitX(), 1.0, Vector3d::Zero()),
                                        Contact(2, -1, Vector3d::UnitZ(), 100.0, Vector3d::Zero())};
  const ContactForceSummary s = SummariseContactForces(1.13, c);
  EXPECT_EQ(s.contacts, 2);
  EXPECT_DOUBLE_EQ(s.mean_normal_N, 2.0);
  EXPECT_DOUBLE_EQ(s.mean_tangential_N, 2.0);
  EXPECT_DOUBLE_EQ(s.mean_resultant_N, 3.0);             // (5 + 1) / 2
  EXPECT_DOUBLE_EQ(s.share_tangential_sq, 16.0 / 26.0);  // 16 / (16 + 10)
  EXPECT_DOUBLE_EQ(s.share_normal_sq, 10.0 / 26.0);
}

TEST(ContactForces, NormalisedPdfPutsEachForceInItsBin) {
  // Forces 1, 1, 2 (mean 4/3): f/<f> = 0.75, 0.75, 1.5 -> bins 7 and 15.
  const std::vector<ContactRecord> c = {Contact(0, 1, Vector3d::UnitZ(), 1, Vector3d::Zero()),
                                        Contact(0, 2, Vector3d::UnitZ(), 1, Vector3d::Zero()),
                                        Contact(1, 2, Vector3d::UnitZ(), 2, Vector3d::Zero())};
  const ForcePdf pdf = NormalisedForcePdf(c);
  EXPECT_EQ(pdf.total, 3);
  EXPECT_EQ(pdf.counts[7], 2);
  EXPECT_EQ(pdf.counts[15], 1);
}

TEST(ContactForces, DirectionsOfAVerticalAndADiagonalForce) {
  // A vertical force: XOZ and YOZ at 90 and 270 degrees, nothing in XOY. A force along (1, 1, 0)
  // : XOY at 45 and 225 degrees, XOZ and YOZ along their first axis (0 and 180).
  const std::vector<ContactRecord> c = {Contact(0, 1, Vector3d::UnitZ(), 2.0, Vector3d::Zero()),
                                        Contact(0, 2, Vector3d(1, 1, 0), 1.0, Vector3d::Zero())};
  const DirectionHistogram xoy = ForceDirections(c, 0);
  const DirectionHistogram xoz = ForceDirections(c, 1);
  EXPECT_EQ(xoy.counts[4], 1);   // 45 degrees
  EXPECT_EQ(xoy.counts[22], 1);  // 225 degrees
  int total = 0;
  for (int n : xoy.counts) total += n;
  EXPECT_EQ(total, 2);
  EXPECT_EQ(xoz.counts[9], 1);   // 90
  EXPECT_EQ(xoz.counts[27], 1);  // 270
  EXPECT_EQ(xoz.counts[0], 1);   // 0
  EXPECT_EQ(xoz.counts[18], 1);  // 180
  EXPECT_NEAR(xoz.force_sum_N[9], 2.0, 1e-12);
  EXPECT_NEAR(xoz.force_sum_N[0], std::sqrt(0.5), 1e-12);  // the projection on XOZ
}

TEST(Specimen, PorosityOfOneSphereInABoxIsTheVolumeRatio) {
  Scene scene{SceneOptions{}};
  const double r = 0.01;
  const int t = scene.AddTemplate(clump::MakeSingleSphere("s", r));
  scene.AddClump({.template_index = t, .position = Vector3d(0.02, 0.02, 0.02)});
  const double box = 0.04 * 0.04 * 0.04;
  const double expected = 1.0 - 4.0 / 3.0 * std::numbers::pi * r * r * r / box;
  // Voxels of r / 2 count a sphere's volume to a few per cent of itself: 0.3 % of the box.
  EXPECT_NEAR(MeasurePorosity(scene, 0.04, 0.04, 0.04), expected, 0.003);
  const SurfaceHeight s = MeasureSurface(scene.SpherePositions(), 0.04, 0.04, 0.04);
  EXPECT_DOUBLE_EQ(s.max_m, 0.03);
  EXPECT_DOUBLE_EQ(s.mean_m, 0.03);
}

// Spheres of radius r at the given centres on a floor (wall 0), a plate box (wall 1) above
// them, settled under gravity with the plate held; then the plate lowered by `press_m` and held
// until the scene is at rest again. Returns the column share against the floor forces at rest.
double ColumnShareOfPressedSpheres(const std::vector<Vector3d>& centres,
                                   double r,
                                   double press_m,
                                   double* plate_force_N) {
  SceneOptions o;
  o.local_damping = 0.7;
  Scene scene(o);
  const int t = scene.AddTemplate(clump::MakeSingleSphere("s", r));
  const int floor = scene.AddPlane(Vector3d::Zero(), Vector3d::UnitZ());
  double top = 0.0;
  for (const auto& c : centres) {
    scene.AddClump({.template_index = t, .position = c});
    top = std::max(top, c.z() + r);
  }
  const Vector3d half(0.05, 0.05, 0.005);
  const int plate = scene.AddBox(Vector3d(0.0, 0.0, top + 0.001 + half.z()), half);
  scene.Step(20000);  // at rest on the floor, the plate not touching
  const std::vector<double> at_rest =
      WallForcePerClump(scene.Contacts(), floor, scene.num_clumps());
  // Down by 1 mm + press_m in 2000 steps, then held until at rest.
  const double travel = 0.001 + press_m;
  scene.SetWallVelocity(plate, Vector3d(0, 0, -travel / (2000 * scene.time_step())));
  scene.Step(2000);
  scene.SetWallVelocity(plate, Vector3d::Zero());
  scene.Step(40000);
  *plate_force_N = scene.wall_load(plate).force.z();
  return FloorColumnShare(scene.Contacts(), floor, at_rest, *plate_force_N);
}

TEST(ColumnCheck, ASingleColumnCarriesAllOfThePlateAndSixteenEqualOnesASixteenthEach) {
  const double r = 0.005;
  double force = 0.0;
  // Three spheres stacked under the plate, eight more resting apart on the floor: by statics
  // the bottom sphere's floor force rises by the whole plate force.
  std::vector<Vector3d> column = {{0, 0, r}, {0, 0, 3 * r}, {0, 0, 5 * r}};
  for (int k = 0; k < 8; ++k) {
    const double a = k * std::numbers::pi / 4;
    column.emplace_back(0.03 * std::cos(a), 0.03 * std::sin(a), r);
  }
  const double share_column = ColumnShareOfPressedSpheres(column, r, 1e-4, &force);
  EXPECT_GT(force, 10.0);  // the plate is pressing (kn x 0.1 mm = 480 N, shared by the springs)
  EXPECT_NEAR(share_column, 1.0, 0.02);
  // A 4 x 4 grid of single spheres, all pressed alike: 1 / 16 each.
  std::vector<Vector3d> grid;
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) grid.emplace_back(-0.018 + 0.012 * i, -0.018 + 0.012 * j, r);
  }
  const double share_grid = ColumnShareOfPressedSpheres(grid, r, 1e-4, &force);
  EXPECT_GT(force, 10.0);
  EXPECT_NEAR(share_grid, 1.0 / 16.0, 0.005);
  // The run's verdict threshold (validity.max_floor_pebble_share = 0.25) lies between them.
  const double threshold = CompressionTestOptions{}.validity_max_floor_pebble_share;
  EXPECT_GT(share_column, threshold);
  EXPECT_LT(share_grid, threshold);
  // Nothing on the plate: no share.
  EXPECT_EQ(FloorColumnShare({}, 0, {0.0, 0.0}, 0.0), 0.0);
}

TEST(ColumnCheck, ClumpsOnAWallAreCountedOnceEach) {
  // Clump 3 touches wall 1 with two spheres; clump 4 touches wall 0; clump 5 touches wall 1.
  const std::vector<ContactRecord> c = {Contact(3, -2, Vector3d::UnitZ(), 1.0, Vector3d::Zero()),
                                        Contact(3, -2, Vector3d::UnitZ(), 1.0, Vector3d::Zero()),
                                        Contact(4, -1, Vector3d::UnitZ(), 2.0, Vector3d::Zero()),
                                        Contact(5, -2, Vector3d::UnitZ(), 1.0, Vector3d::Zero()),
                                        Contact(3, 4, Vector3d::UnitZ(), 5.0, Vector3d::Zero())};
  EXPECT_EQ(ClumpsOnWall(c, 1), 2);
  EXPECT_EQ(ClumpsOnWall(c, 0), 1);
  const std::vector<double> f = WallForcePerClump(c, 1, 6);
  EXPECT_DOUBLE_EQ(f[3], 2.0);
  EXPECT_DOUBLE_EQ(f[5], 1.0);
  EXPECT_DOUBLE_EQ(f[4], 0.0);
}

TEST(Specimen, PorosityOfASubBoxAndOfSlicesCountsOnlyTheirVoxels) {
  // One sphere in the lower half of a box two sphere-diameters tall: the upper half is void.
  Scene scene{SceneOptions{}};
  const double r = 0.01;
  const int t = scene.AddTemplate(clump::MakeSingleSphere("s", r));
  scene.AddClump({.template_index = t, .position = Vector3d(0.02, 0.02, 0.02)});
  const BedVoxels v(scene.SpherePositions(), 0.04, 0.04, 0.08);
  const double lower = 1.0 - 4.0 / 3.0 * std::numbers::pi * r * r * r / (0.04 * 0.04 * 0.04);
  EXPECT_NEAR(v.Porosity({0, 0, 0}, {0.04, 0.04, 0.04}), lower, 0.003);
  EXPECT_DOUBLE_EQ(v.Porosity({0, 0, 0.04}, {0.04, 0.04, 0.08}), 1.0);
  // The cube inscribed in the sphere is solid.
  const double h = r / std::sqrt(3.0) * 0.95;
  EXPECT_DOUBLE_EQ(v.Porosity({0.02 - h, 0.02 - h, 0.02 - h}, {0.02 + h, 0.02 + h, 0.02 + h}), 0.0);
  const auto profile = PorosityProfile(scene, 0.04, 0.04, 0.08, 0.02, 0.0);
  ASSERT_EQ(profile.size(), 4u);
  // Slices [0, 20] and [20, 40] mm each hold half of the sphere.
  const double half = 1.0 - 2.0 / 3.0 * std::numbers::pi * r * r * r / (0.04 * 0.04 * 0.02);
  EXPECT_NEAR(profile[0].porosity, half, 0.006);
  EXPECT_NEAR(profile[1].porosity, half, 0.006);
  EXPECT_DOUBLE_EQ(profile[3].porosity, 1.0);
}

TEST(CompressionConfig, DrawTableNeedsDiametersAndFractionsThatSumToOne) {
  auto ok = ConfigReader::FromString(
      "library = \"lib\"\n[specimen]\ndraw = \"table\"\nsize_diameters_mm = [20, 30]\n"
      "size_mass_fractions = [0.4, 0.6]\n",
      "run.toml");
  const CompressionTestOptions o = LoadCompressionTestOptions(ok);
  EXPECT_EQ(o.draw, DrawMode::kTable);
  EXPECT_EQ(o.size_diameters_mm.size(), 2u);
  auto sum = ConfigReader::FromString(
      "library = \"lib\"\n[specimen]\ndraw = \"table\"\nsize_diameters_mm = [20, 30]\n"
      "size_mass_fractions = [0.4, 0.4]\n",
      "run.toml");
  EXPECT_EQ(pebbledem::testing::ErrorOf([&] { LoadCompressionTestOptions(sum); }),
            "run.toml: specimen.size_mass_fractions = 0.8: expected fractions that sum to 1");
  auto count = ConfigReader::FromString(
      "library = \"lib\"\n[specimen]\ndraw = \"table\"\nsize_diameters_mm = [20, 30]\n"
      "size_mass_fractions = [1.0]\n",
      "run.toml");
  EXPECT_EQ(
      pebbledem::testing::ErrorOf([&] { LoadCompressionTestOptions(count); }),
      "run.toml: specimen.size_mass_fractions: expected 2 numbers, one per diameter; found 1");
  auto late = ConfigReader::FromString(
      "library = \"lib\"\n[compression]\ncheckpoints_percent = [0, 7]\n", "run.toml");
  EXPECT_EQ(pebbledem::testing::ErrorOf([&] { LoadCompressionTestOptions(late); }),
            "run.toml: compression.checkpoints_percent = 7: expected strains <= "
            "plate.final_strain_percent = 5.65");
}

}  // namespace
}  // namespace pebbledem::solver
