// The compression test's measurements against closed forms: Table 2's means and shares, the
// force distribution, the direction histograms, the porosity and surface of known beds, and the
// draw table of the configuration.

#include "pebbledem/solver/micro_analysis.h"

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
