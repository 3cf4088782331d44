// Longer runs of the DEM engine: a pour that must reach the solid fraction of a random packing.

#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "pebbledem/solver/scene.h"

namespace pebbledem::solver {
namespace {

using Eigen::Vector3d;

TEST(Pour, EqualSpheresSettleToARandomPackingSolidFraction) {
  // 1024 spheres of 10 mm rained into a 100 x 100 mm box. Softer springs than the paper's keep
  // the run short; the bottom overlap (about 1 um under ten layers) stays negligible. Friction
  // 0.1: the packing fraction falls with friction, towards random loose packing (0.55) at high
  // friction; with the paper's 0.37 and local damping 0.7 this small box gives 0.53.
  SceneOptions o;
  o.contact.kn_N_per_m = 1e5;
  o.contact.ks_N_per_m = 5e4;
  o.contact.friction = 0.1;
  o.local_damping = 0.7;
  Scene scene(o);
  const double half = 0.05, r = 0.005;
  scene.AddPlane(Vector3d::Zero(), Vector3d::UnitZ());
  scene.AddPlane(Vector3d(-half, 0, 0), Vector3d::UnitX());
  scene.AddPlane(Vector3d(half, 0, 0), -Vector3d::UnitX());
  scene.AddPlane(Vector3d(0, -half, 0), Vector3d::UnitY());
  scene.AddPlane(Vector3d(0, half, 0), -Vector3d::UnitY());
  const int t = scene.AddTemplate(clump::MakeSingleSphere("s", r));
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> jitter(-0.001, 0.001);
  const int per_side = 8, layers = 16;
  const double pitch = 2 * half / per_side;
  for (int k = 0; k < layers; ++k) {
    for (int j = 0; j < per_side; ++j) {
      for (int i = 0; i < per_side; ++i) {
        scene.AddClump({.template_index = t,
                        .position = Vector3d(-half + pitch * (i + 0.5) + jitter(rng),
                                             -half + pitch * (j + 0.5) + jitter(rng),
                                             r + 0.002 + k * 0.0125)});
      }
    }
  }
  scene.Step();
  const double potential0 = scene.Energy().gravitational;
  while (scene.time_s() < 1.5) scene.Step(500);
  const EnergyReport e = scene.Energy();
  // Settled: what still moves (rattlers and spheres spinning about a contact normal, which
  // local damping cannot stop: a free spin has no moment to damp) holds under 1e-3 of the
  // energy the pour released.
  ASSERT_LT(e.kinetic_translational + e.kinetic_rotational, 1e-3 * (potential0 - e.gravitational));

  // Solid fraction by point sampling of the interior, two diameters from the walls, the floor
  // and the free surface (the densest 0.64 and loosest 0.55 random packings bound it; poured
  // frictional spheres fall between 0.57 and 0.64).
  const auto spheres = scene.SpherePositions();
  double top = 0.0;
  for (const auto& s : spheres) top = std::max(top, s.z());
  const double lo_xy = -half + 4 * r, hi_xy = half - 4 * r, lo_z = 4 * r, hi_z = top - 5 * r;
  ASSERT_GT(hi_z - lo_z, 0.03);
  const int n = 40;
  int inside = 0, total = 0;
  for (int a = 0; a < n; ++a) {
    for (int b = 0; b < n; ++b) {
      for (int c = 0; c < n; ++c, ++total) {
        const Vector3d p(lo_xy + (hi_xy - lo_xy) * (a + 0.5) / n,
                         lo_xy + (hi_xy - lo_xy) * (b + 0.5) / n,
                         lo_z + (hi_z - lo_z) * (c + 0.5) / n);
        for (const auto& s : spheres) {
          if ((p - s.head<3>()).squaredNorm() < s.w() * s.w()) {
            ++inside;
            break;
          }
        }
      }
    }
  }
  const double fraction = static_cast<double>(inside) / total;
  EXPECT_GT(fraction, 0.57);
  EXPECT_LT(fraction, 0.64);
  RecordProperty("solid_fraction", std::to_string(fraction));
}

}  // namespace
}  // namespace pebbledem::solver
