// Longer runs of the DEM engine: settling to rest, the energy balance over a settling run, and a
// pour that must reach the solid fraction of a random packing.

#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "pebbledem/solver/scene.h"
#include "scene_fixtures.h"

namespace pebbledem::solver {
namespace {

using Eigen::Vector3d;

TEST(Settling, LocalDampingBringsADroppedBedToRest) {
  // Softer springs than the paper's so that the 2 s the dumbbells take to stop toppling cost
  // few steps; the claim is about local damping, not stiffness.
  SceneOptions o;
  o.contact.kn_N_per_m = 1e5;
  o.contact.ks_N_per_m = 5e4;
  Scene scene = DroppedBed(o, Dumbbell(0.006), 4, 3);
  const double potential0 = scene.clump(0).mass_kg * 9.81 * 0.1 * scene.num_clumps();
  while (scene.time_s() < 3.0) scene.Step(200);
  const EnergyReport e = scene.Energy();
  // At rest: kinetic energy below 1e-8 of the potential energy it had to lose.
  EXPECT_LT(e.kinetic_translational + e.kinetic_rotational, 1e-8 * potential0);
}

TEST(Settling, EnergyBalanceClosesWithFrictionAndDamping) {
  SceneOptions o;
  o.contact.normal_damping_ratio = 0.2;
  Scene scene = DroppedBed(o, Dumbbell(0.006), 4, 3);
  scene.Step();
  const EnergyReport first = scene.Energy();
  while (scene.time_s() < 0.25) scene.Step(200);
  const EnergyReport last = scene.Energy();
  const double put_in = first.gravitational - last.gravitational + first.kinetic_translational;
  ASSERT_GT(put_in, 0.0);
  EXPECT_GT(last.dissipated_friction, 0.0);
  EXPECT_GT(last.dissipated_local_damping, 0.0);
  EXPECT_GT(last.dissipated_viscous, 0.0);
  // Tolerance 1 % of the energy put in (the issue's).
  EXPECT_LT(std::abs(last.Balance() - first.Balance()), 0.01 * put_in)
      << "friction " << last.dissipated_friction << " local " << last.dissipated_local_damping
      << " viscous " << last.dissipated_viscous << " put in " << put_in;
}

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
