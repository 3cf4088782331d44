// The DEM engine against closed-form answers: impacts, damping, friction, rolling and sliding,
// free rotation, static loads, energy balance. Each tolerance is stated at its assertion.

#include "pebbledem/solver/scene.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "../test_support.h"
#include "pebbledem/solver/contact_law.h"
#include "rigid_rotation.h"
#include "scene_fixtures.h"

namespace pebbledem::solver {
namespace {

using Eigen::Vector3d;
constexpr double kPi = std::numbers::pi;

SceneOptions Frictionless() {
  SceneOptions o;
  o.gravity_m_s2 = Vector3d::Zero();
  o.local_damping = 0.0;
  o.contact.friction = 0.0;
  return o;
}

double SphereMass(double r, double density) {
  return density * 4.0 / 3.0 * kPi * r * r * r;
}

// Four touching spheres at (+-r, +-r, 0): a flat tile that cannot roll.
clump::ClumpTemplate Tile(double r) {
  clump::ClumpTemplate t = clump::MakeSingleSphere("tile", r);
  const double v1 = t.volume_m3;
  t.spheres = {{Vector3d(-r, -r, 0), r},
               {Vector3d(r, -r, 0), r},
               {Vector3d(-r, r, 0), r},
               {Vector3d(r, r, 0), r}};
  t.volume_m3 = 4 * v1;
  t.inertia_over_density_m5 =
      Vector3d(4 * 1.4 * v1 * r * r, 4 * 1.4 * v1 * r * r, 4 * 2.4 * v1 * r * r);
  return t;
}

// Steps until the scene's one contact has come and gone (at most `max_steps`); returns the
// number of steps with the contact active.
int StepThroughOneContact(Scene& scene, int max_steps) {
  int in_contact = 0;
  for (int i = 0; i < max_steps; ++i) {
    scene.Step();
    if (scene.statistics().active_contacts > 0) {
      ++in_contact;
    } else if (in_contact > 0) {
      break;
    }
  }
  return in_contact;
}

struct ImpactResult {
  double duration_s = 0.0;
  double restitution = 0.0;
};

// Two equal spheres approach along x at +-v; contact time from the steps in contact, restitution
// from the relative velocity after and before.
ImpactResult SpherePairImpact(const SceneOptions& options, double r, double v) {
  Scene scene(options);
  const int t = scene.AddTemplate(clump::MakeSingleSphere("s", r));
  scene.AddClump(
      {.template_index = t, .position = Vector3d(-r - 1e-7, 0, 0), .velocity = Vector3d(v, 0, 0)});
  scene.AddClump(
      {.template_index = t, .position = Vector3d(r + 1e-7, 0, 0), .velocity = Vector3d(-v, 0, 0)});
  const double m = SphereMass(r, options.density_kg_m3);
  scene.SetTimeStep(ContactDuration(0.5 * m, options.contact.kn_N_per_m) / 2000.0);
  const int in_contact = StepThroughOneContact(scene, 20000);
  const double v_rel = scene.clump(0).velocity.x() - scene.clump(1).velocity.x();
  return {in_contact * scene.time_step(), -v_rel / (2 * v)};
}

// A sphere or clump moving along -z onto the floor z = 0.
ImpactResult WallImpact(const SceneOptions& options,
                        const clump::ClumpTemplate& tmpl,
                        const Eigen::Quaterniond& orientation,
                        double lowest_point_offset,
                        double v) {
  Scene scene(options);
  scene.AddPlane(Vector3d::Zero(), Vector3d::UnitZ());
  const int t = scene.AddTemplate(tmpl);
  scene.AddClump({.template_index = t,
                  .position = Vector3d(0, 0, lowest_point_offset + 1e-7),
                  .orientation = orientation,
                  .velocity = Vector3d(0, 0, -v)});
  const double m = options.density_kg_m3 * tmpl.volume_m3;
  scene.SetTimeStep(ContactDuration(m, options.contact.kn_N_per_m) / 2000.0);
  const int in_contact = StepThroughOneContact(scene, 40000);
  return {in_contact * scene.time_step(), scene.clump(0).velocity.z() / v};
}

TEST(Impact, EqualSpheresUndampedLastHalfAPeriodAndRestoreSpeed) {
  const SceneOptions o = Frictionless();
  const double r = 0.01;
  const ImpactResult res = SpherePairImpact(o, r, 0.5);
  const double m_eff = 0.5 * SphereMass(r, o.density_kg_m3);
  // Tolerance 0.5 % (the issue's), against pi sqrt(m_eff / kn) and e = 1.
  EXPECT_NEAR(res.duration_s / ContactDuration(m_eff, o.contact.kn_N_per_m), 1.0, 0.005);
  EXPECT_NEAR(res.restitution, 1.0, 0.005);
}

TEST(Impact, ViscousDampingGivesTheClosedFormRestitution) {
  for (double zeta : {0.1, 0.3}) {
    SceneOptions o = Frictionless();
    o.contact.normal_damping_ratio = zeta;
    const ImpactResult res = SpherePairImpact(o, 0.01, 0.5);
    // Tolerance 1 %, against exp(-pi zeta / sqrt(1 - zeta^2)).
    EXPECT_NEAR(res.restitution / RestitutionFromDampingRatio(zeta), 1.0, 0.01) << zeta;
  }
}

TEST(Impact, SphereOnWallUndampedAndDamped) {
  const double r = 0.01;
  SceneOptions o = Frictionless();
  const auto ball = clump::MakeSingleSphere("s", r);
  ImpactResult res = WallImpact(o, ball, Eigen::Quaterniond::Identity(), r, 0.5);
  const double m = SphereMass(r, o.density_kg_m3);
  EXPECT_NEAR(res.duration_s / ContactDuration(m, o.contact.kn_N_per_m), 1.0, 0.005);
  EXPECT_NEAR(res.restitution, 1.0, 0.005);
  o.contact.normal_damping_ratio = 0.2;
  res = WallImpact(o, ball, Eigen::Quaterniond::Identity(), r, 0.5);
  EXPECT_NEAR(res.restitution / RestitutionFromDampingRatio(0.2), 1.0, 0.01);
}

TEST(Impact, LocalDampingAloneGivesSqrtOfOneMinusOverOnePlusAlpha) {
  SceneOptions o = Frictionless();
  o.local_damping = 0.7;
  const double r = 0.01;
  const double expected = RestitutionFromLocalDamping(0.7);  // 0.420
  // Tolerance 1 % (the issue's), for a sphere pair, a sphere on a wall, and a dumbbell falling
  // end-on (centre of mass on the contact normal).
  EXPECT_NEAR(SpherePairImpact(o, r, 0.5).restitution / expected, 1.0, 0.01);
  EXPECT_NEAR(WallImpact(o, clump::MakeSingleSphere("s", r), Eigen::Quaterniond::Identity(), r, 0.5)
                      .restitution /
                  expected,
              1.0,
              0.01);
  const Eigen::Quaterniond upright(Eigen::AngleAxisd(kPi / 2, Vector3d::UnitY()));
  EXPECT_NEAR(WallImpact(o, Dumbbell(r), upright, 2 * r, 0.5).restitution / expected, 1.0, 0.01);
}

// A sphere hits the floor obliquely; returns (vx, vz, omega_y) after the bounce.
Vector3d ObliqueBounce(const SceneOptions& o, double r, double vt, double vn) {
  Scene scene(o);
  scene.AddPlane(Vector3d::Zero(), Vector3d::UnitZ());
  const int t = scene.AddTemplate(clump::MakeSingleSphere("s", r));
  scene.AddClump({.template_index = t,
                  .position = Vector3d(0, 0, r + 1e-7),
                  .velocity = Vector3d(vt, 0, -vn)});
  const double m = SphereMass(r, o.density_kg_m3);
  scene.SetTimeStep(ContactDuration(m, o.contact.kn_N_per_m) / 4000.0);
  StepThroughOneContact(scene, 40000);
  const ClumpState s = scene.clump(0);
  return {s.velocity.x(), s.velocity.z(), s.angular_velocity.y()};
}

TEST(ObliqueImpact, SlidingMatchesTheRigidBodyImpulseSolution) {
  // mu small: the contact slides throughout. Normal impulse m (1 + e) vn with e = 1; friction
  // impulse mu times that: vx' = vt - 2 mu vn, omega' = (5 / 2) 2 mu vn / r.
  SceneOptions o = Frictionless();
  o.contact.friction = 0.1;
  const double r = 0.01, vt = 1.0, vn = 1.0;
  const Vector3d after = ObliqueBounce(o, r, vt, vn);
  EXPECT_NEAR(after.x() / (vt - 2 * 0.1 * vn), 1.0, 0.01);  // tolerance 1 %
  EXPECT_NEAR(after.y() / vn, 1.0, 0.005);
  EXPECT_NEAR(after.z() / (2.5 * 2 * 0.1 * vn / r), 1.0, 0.01);
}

TEST(ObliqueImpact, StickingMatchesTheImpulseSolutionWithTheSpringsTangentialRestitution) {
  // With ks / kn = 2 / 7 the tangential oscillation of the contact point of a solid sphere,
  // omega_t^2 = ks (1/m + r^2/I) = 3.5 ks / m, has the normal one's frequency, and F_t / F_n is
  // constant, so with mu > (2/7) vt / vn the contact sticks throughout and the contact-point
  // velocity is exactly reversed (tangential restitution 1). The impulse solution then gives
  // vx' = (3/7) vt and omega_y' = (10/7) vt / r.
  SceneOptions o = Frictionless();
  o.contact.friction = 10.0;
  o.contact.ks_N_per_m = o.contact.kn_N_per_m * 2.0 / 7.0;
  const double r = 0.01, vt = 1.0, vn = 1.0;
  const Vector3d after = ObliqueBounce(o, r, vt, vn);
  EXPECT_NEAR(after.x() / (3.0 / 7.0 * vt), 1.0, 0.01);  // tolerance 1 %
  EXPECT_NEAR(after.z() / (10.0 / 7.0 * vt / r), 1.0, 0.01);
  EXPECT_NEAR(after.y() / vn, 1.0, 0.005);
}

// A body resting on the plane z = 0 under gravity tilted by theta about y (the slope runs
// along +x). Returns the mean acceleration along x between t1 and t2, and the displacement.
struct SlopeRun {
  double acceleration = 0.0;
  double displacement = 0.0;
  std::int64_t rebuilds = 0;  // neighbour-list rebuilds the shear history had to survive
};

// With mu_after >= 0, the friction (between clumps and of the plane) is set to it after the
// first step.
SlopeRun OnSlope(const clump::ClumpTemplate& tmpl,
                 double theta_deg,
                 double mu,
                 double rest_height,
                 double mu_after = -1.0) {
  SceneOptions o;
  const double g = 9.81, theta = theta_deg * kPi / 180.0;
  o.gravity_m_s2 = Vector3d(g * std::sin(theta), 0.0, -g * std::cos(theta));
  o.local_damping = 0.0;  // local damping would slow the free acceleration
  o.contact.friction = mu;
  o.contact.normal_damping_ratio = 0.5;
  o.contact.shear_damping_ratio = 0.5;
  Scene scene(o);
  scene.AddPlane(Vector3d::Zero(), Vector3d::UnitZ());
  const int t = scene.AddTemplate(tmpl);
  // Start at the static overlap of each sphere so the normal springs start balanced.
  const double m_sphere = SphereMass(tmpl.spheres[0].radius, o.density_kg_m3);
  const double overlap = m_sphere * g * std::cos(theta) / o.contact.kn_N_per_m;
  scene.AddClump({.template_index = t, .position = Vector3d(0, 0, rest_height - overlap)});
  const double t1 = 0.05, t2 = 0.15;
  double v1 = 0.0;
  scene.Step();
  if (mu_after >= 0.0) scene.SetFriction(mu_after, mu_after);
  while (scene.time_s() < t1) scene.Step();
  v1 = scene.clump(0).velocity.x();
  const double time1 = scene.time_s();
  while (scene.time_s() < t2) scene.Step();
  const double v2 = scene.clump(0).velocity.x();
  return {(v2 - v1) / (scene.time_s() - time1),
          scene.clump(0).position.x(),
          scene.statistics().neighbor_rebuilds};
}

TEST(Slope, SphereRollsWithFiveSeventhsOfGSinTheta) {
  // A sphere on a slope does not stay: with tan(theta) < 3.5 mu it rolls without slipping.
  const double r = 0.01, theta = 20.0;
  const SlopeRun run = OnSlope(clump::MakeSingleSphere("s", r), theta, 0.37, r);
  EXPECT_NEAR(run.acceleration / (5.0 / 7.0 * 9.81 * std::sin(theta * kPi / 180)), 1.0, 0.01);
  EXPECT_GT(run.rebuilds, 5);  // the sticking shear spring was carried across rebuilds
}

TEST(Slope, SphereSlidesWithGSinThetaMinusMuCosTheta) {
  // tan(40 deg) = 0.84 > 3.5 mu: rolling cannot be kept; sliding friction mu N.
  const double r = 0.01, theta = 40.0 * kPi / 180, mu = 0.1;
  const SlopeRun run = OnSlope(clump::MakeSingleSphere("s", r), 40.0, mu, r);
  EXPECT_NEAR(run.acceleration / (9.81 * (std::sin(theta) - mu * std::cos(theta))), 1.0, 0.01);
}

TEST(Slope, FlatClumpStaysBelowTheFrictionAngleAndSlidesAbove) {
  const double r = 0.01, mu = 0.37;
  // tan(15 deg) = 0.27 < mu: stays (only the elastic shear creep of the springs, < 1 um).
  const SlopeRun stay = OnSlope(Tile(r), 15.0, mu, r);
  EXPECT_LT(std::abs(stay.displacement), 1e-6);
  EXPECT_LT(std::abs(stay.acceleration), 1e-3);
  // tan(30 deg) = 0.58 > mu: slides at g (sin - mu cos), tolerance 1 %.
  const double theta = 30.0 * kPi / 180;
  const SlopeRun slide = OnSlope(Tile(r), 30.0, mu, r);
  EXPECT_NEAR(slide.acceleration / (9.81 * (std::sin(theta) - mu * std::cos(theta))), 1.0, 0.01);
}

TEST(FreeRotation, AsymmetricClumpConservesEnergyAndAngularMomentum) {
  // A body with I1 < I2 < I3 (the spheres matter only for the critical step: no contacts).
  clump::ClumpTemplate t = Dumbbell(0.01);
  t.inertia_over_density_m5 = Vector3d(1.0, 2.0, 3.0) * 1e-9;
  SceneOptions o = Frictionless();
  Scene scene(o);
  const int ti = scene.AddTemplate(t);
  const Eigen::Quaterniond q0(Eigen::AngleAxisd(0.3, Vector3d(1, 2, 3).normalized()));
  scene.AddClump(
      {.template_index = ti, .orientation = q0, .angular_velocity = Vector3d(20, -10, 15)});
  scene.SetTimeStep(1e-5);
  auto energy = [&] {
    const ClumpState s = scene.clump(0);
    return 0.5 * s.angular_velocity.dot(s.angular_momentum);
  };
  auto momentum = [&] {
    const ClumpState s = scene.clump(0);
    const Vector3d w_body = s.orientation.conjugate() * s.angular_velocity;
    return Vector3d(s.orientation * w_body.cwiseProduct(s.principal_inertia_kg_m2));
  };
  const double e0 = energy();
  const Vector3d l0 = momentum();
  double worst_e = 0.0, worst_l = 0.0;
  for (int i = 0; i < 100; ++i) {
    scene.Step(1000);
    worst_e = std::max(worst_e, std::abs(energy() / e0 - 1.0));
    worst_l = std::max(worst_l, (momentum() - l0).norm() / l0.norm());
  }
  // Tolerance 1e-6 relative over 1e5 steps (the issue's).
  EXPECT_LT(worst_e, 1e-6);
  EXPECT_LT(worst_l, 1e-6);
}

TEST(FreeRotation, OneStepIsTheTextbookSplittingOfAngleAxisTurns) {
  // The second method: the splitting written as the paper states it, each sub-step an
  // Eigen::AngleAxisd turn (libm's sine and cosine) applied to q and, conjugated, to the
  // body-frame momentum. Turns of 1e-9 to 0.3 rad a step, across the series' 1e-3 bound.
  const auto reference =
      [](Eigen::Quaterniond q, const Vector3d& l, const Vector3d& inertia, double h) {
        Vector3d l_body = q.conjugate() * l;
        for (const auto& [axis, tau] :
             {std::pair{0, 0.5 * h}, {1, 0.5 * h}, {2, h}, {1, 0.5 * h}, {0, 0.5 * h}}) {
          const Eigen::Quaterniond dq(
              Eigen::AngleAxisd(tau * l_body[axis] / inertia[axis], Vector3d::Unit(axis)));
          q = q * dq;
          l_body = dq.conjugate() * l_body;
        }
        return q.normalized();
      };
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const Vector3d inertia(1.0, 2.0, 3.0);
  for (double turn : {1e-9, 1e-6, 9e-4, 1.1e-3, 1e-2, 0.3}) {
    for (int i = 0; i < 20; ++i) {
      const Eigen::Quaterniond q0 =
          Eigen::Quaterniond(unit(rng), unit(rng), unit(rng), unit(rng)).normalized();
      const Vector3d l = Vector3d(unit(rng), unit(rng), unit(rng)).normalized() * turn;
      Eigen::Quaterniond q = q0;
      internal::RotateFreeBody(q, l, inertia, 1.0);
      const Eigen::Quaterniond expected = reference(q0, l, inertia, 1.0);
      // The same rotation (q and -q are one) to rounding: 1e-15 of a unit quaternion.
      EXPECT_LT(std::min((q.coeffs() - expected.coeffs()).norm(),
                         (q.coeffs() + expected.coeffs()).norm()),
                1e-15)
          << "turn " << turn;
    }
  }
}

// Spins a clump about body axis `axis` with a small perturbation; returns the smallest ratio of
// the body-frame spin component about that axis to its initial value over 1 s.
double SpinStability(int axis) {
  clump::ClumpTemplate t = Dumbbell(0.01);
  t.inertia_over_density_m5 = Vector3d(1.0, 2.0, 3.0) * 1e-9;
  Scene scene(Frictionless());
  const int ti = scene.AddTemplate(t);
  Vector3d w = Vector3d::Constant(0.3);
  w[axis] = 30.0;
  scene.AddClump({.template_index = ti, .angular_velocity = w});
  scene.SetTimeStep(1e-5);
  double lowest = 1.0;
  for (int i = 0; i < 1000; ++i) {
    scene.Step(100);
    const ClumpState s = scene.clump(0);
    const Vector3d w_body = s.orientation.conjugate() * s.angular_velocity;
    lowest = std::min(lowest, w_body[axis] / 30.0);
  }
  return lowest;
}

TEST(FreeRotation, IntermediateAxisIsUnstableTheOthersStable) {
  EXPECT_GT(SpinStability(0), 0.99);  // smallest moment: stable
  EXPECT_GT(SpinStability(2), 0.99);  // largest moment: stable
  EXPECT_LT(SpinStability(1), -0.9);  // intermediate: flips over (tennis racket theorem)
}

TEST(Statics, ColumnOfSpheresPressesTheFloorWithItsWeight) {
  SceneOptions o;
  o.local_damping = 0.7;
  Scene scene(o);
  const int floor = scene.AddPlane(Vector3d::Zero(), Vector3d::UnitZ());
  const double r = 0.01;
  const int t = scene.AddTemplate(clump::MakeSingleSphere("s", r));
  const int n = 5;
  for (int i = 0; i < n; ++i) {
    scene.AddClump({.template_index = t, .position = Vector3d(0, 0, r + 2 * r * i + 1e-5 * i)});
  }
  while (scene.time_s() < 0.5) scene.Step(100);
  const double weight = n * SphereMass(r, o.density_kg_m3) * 9.81;
  // Tolerance 1e-6 relative (the issue's).
  EXPECT_NEAR(scene.wall_load(floor).force.z() / -weight, 1.0, 1e-6);
  EXPECT_NEAR(scene.wall_load(floor).force.x(), 0.0, 1e-9);
}

TEST(Statics, BoxWallCarriesASphereOnItsTopFace) {
  SceneOptions o;
  Scene scene(o);
  const int box = scene.AddBox(Vector3d(0, 0, -0.005), Vector3d(0.05, 0.05, 0.005));
  const double r = 0.01;
  const int t = scene.AddTemplate(clump::MakeSingleSphere("s", r));
  scene.AddClump({.template_index = t, .position = Vector3d(0.02, -0.01, r + 1e-4)});
  while (scene.time_s() < 0.3) scene.Step(100);
  const double weight = SphereMass(r, o.density_kg_m3) * 9.81;
  EXPECT_NEAR(scene.wall_load(box).force.z() / -weight, 1.0, 1e-6);
  // Moment about the box centre: the weight acts at (0.02, -0.01) on the top face.
  EXPECT_NEAR(scene.wall_load(box).moment.x() / (-0.01 * -weight), 1.0, 1e-3);
  EXPECT_NEAR(scene.wall_load(box).moment.y() / (-0.02 * -weight), 1.0, 1e-3);
}

TEST(Statics, BoxEdgePushesAlongTheLineFromTheEdge) {
  // A sphere resting against the edge of a box (no gravity, pressed by nothing) at 45 degrees
  // from the top and side faces: the wall force points along the diagonal.
  SceneOptions o = Frictionless();
  Scene scene(o);
  const int box = scene.AddBox(Vector3d::Zero(), Vector3d(0.05, 0.05, 0.05));
  const double r = 0.01, overlap = 1e-4;
  const int t = scene.AddTemplate(clump::MakeSingleSphere("s", r));
  const double d = (r - overlap) / std::sqrt(2.0);
  scene.AddClump({.template_index = t, .position = Vector3d(0.05 + d, 0, 0.05 + d)});
  scene.SetTimeStep(1e-7);
  scene.Step();
  const Vector3d f = scene.wall_load(box).force;
  EXPECT_NEAR(f.x() / f.z(), 1.0, 1e-9);
  EXPECT_NEAR(f.norm() / (o.contact.kn_N_per_m * overlap), 1.0, 1e-6);
}

TEST(MovingWall, PlatePressingASphereFeelsTheSeriesSpringForce) {
  // A plate comes down slowly on a sphere resting on the floor: the two contacts are springs in
  // series, so once touching the plate feels (kn / 2) times the plate's travel.
  SceneOptions o;
  o.gravity_m_s2 = Vector3d::Zero();
  o.local_damping = 0.7;
  Scene scene(o);
  scene.AddPlane(Vector3d::Zero(), Vector3d::UnitZ());
  const double r = 0.01;
  const int plate = scene.AddBox(Vector3d(0, 0, 2 * r + 0.005), Vector3d(0.03, 0.03, 0.005));
  const int t = scene.AddTemplate(clump::MakeSingleSphere("s", r));
  scene.AddClump({.template_index = t, .position = Vector3d(0, 0, r)});
  const double speed = 0.001;
  scene.SetWallVelocity(plate, Vector3d(0, 0, -speed));
  double travel = 0.0;
  while (travel < 2e-5) {
    scene.Step();
    travel = 2 * r - (scene.wall_position(plate).z() - 0.005);
  }
  // Tolerance 2 %: the plate moved during the last step and the sphere lags by its inertia.
  EXPECT_NEAR(scene.wall_load(plate).force.z() / (0.5 * o.contact.kn_N_per_m * travel), 1.0, 0.02);
}

// Active contacts as the engine sees them against every pair of spheres checked by brute force.
void ExpectContactsMatchBruteForce(const Scene& scene,
                                   const std::vector<Eigen::Vector4d>& spheres,
                                   const std::vector<int>& clump_of) {
  std::set<std::pair<int, int>> expected;
  for (std::size_t a = 0; a < spheres.size(); ++a) {
    for (std::size_t b = a + 1; b < spheres.size(); ++b) {
      if (clump_of[a] == clump_of[b]) continue;
      const double reach = spheres[a].w() + spheres[b].w();
      if ((spheres[a].head<3>() - spheres[b].head<3>()).squaredNorm() < reach * reach) {
        expected.emplace(std::min(clump_of[a], clump_of[b]), std::max(clump_of[a], clump_of[b]));
      }
    }
  }
  std::set<std::pair<int, int>> found;
  for (const ContactRecord& c : scene.Contacts()) {
    if (c.clump_b >= 0)
      found.emplace(std::min(c.clump_a, c.clump_b), std::max(c.clump_a, c.clump_b));
  }
  EXPECT_EQ(found, expected);
}

// A gas of clumps of `tmpl` (random positions and orientations, velocities up to `speed` and
// spins up to `spin` per axis) in a closed box, its
// contacts checked against brute force every 25 steps over many rebuilds of the Verlet list.
// Clump centres are drawn within `half_range` of the box's centre (the box is 0.1 m wide) and at
// least `spacing` from any sphere centre already there. Soft springs (`stiffness`) give a long
// step: the gas travels far between checks.
void ExpectGasContactsMatchBruteForce(const clump::ClumpTemplate& tmpl,
                                      double half_range,
                                      double spacing,
                                      double stiffness,
                                      double speed,
                                      double spin) {
  SceneOptions o;
  o.gravity_m_s2 = Vector3d::Zero();
  o.local_damping = 0.0;
  o.contact.kn_N_per_m = stiffness;
  o.contact.ks_N_per_m = stiffness;
  Scene scene(o);
  const int t = scene.AddTemplate(tmpl);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-half_range, half_range), w(-spin, spin),
      v(-speed, speed), turn(-30.0, 30.0);
  std::vector<int> clump_of;
  for (int i = 0; i < 400; ++i) {
    // Random placement may overlap; keep only clumps that overlap nothing (a gas to collide).
    const Vector3d p(u(rng), u(rng), u(rng));
    const Eigen::Quaterniond q(
        Eigen::AngleAxisd(turn(rng), Vector3d(u(rng), u(rng), u(rng)).normalized()));
    bool free = true;
    const auto existing = scene.SpherePositions();
    for (const auto& s : existing) free = free && (s.head<3>() - p).norm() > s.w() + spacing;
    if (!free) continue;
    scene.AddClump({.template_index = t,
                    .position = p,
                    .orientation = q,
                    .velocity = Vector3d(v(rng), v(rng), v(rng)),
                    .angular_velocity = Vector3d(w(rng), w(rng), w(rng))});
    clump_of.insert(clump_of.end(), tmpl.spheres.size(), scene.num_clumps() - 1);
  }
  // Walls keep the gas together.
  for (int k = 0; k < 3; ++k) {
    scene.AddPlane(-0.05 * Vector3d::Unit(k), Vector3d::Unit(k));
    scene.AddPlane(0.05 * Vector3d::Unit(k), -Vector3d::Unit(k));
  }
  int checked = 0;
  for (int round = 0; round < 400; ++round) {
    scene.Step(24);
    const auto before = scene.SpherePositions();
    scene.Step(1);  // contacts of this step are those of the positions before it
    ExpectContactsMatchBruteForce(scene, before, clump_of);
    checked += scene.statistics().active_contacts;
  }
  EXPECT_GT(scene.statistics().neighbor_rebuilds, 20);
  EXPECT_GT(checked, 10);
}

TEST(NeighborList, FindsExactlyTheOverlappingPairsAfterManyRebuilds) {
  ExpectGasContactsMatchBruteForce(Dumbbell(0.004), 0.04, 0.0125, 1e4, 2.0, 30.0);
}

// As a pebble's clump: one large sphere in the middle, small ones at its ends and sides (radii
// 0.4 to 3 mm), so the broad phase's clump bounds and the skin (from the smallest sphere) are
// far apart; and spinning fast (the tips at up to 3 m/s) while drifting slowly, so a tip moves
// out of the skin by the clump's turn alone.
TEST(NeighborList, FindsExactlyTheOverlappingPairsOfClumpsWithLargeAndSmallSpheres) {
  clump::ClumpTemplate t = clump::MakeSingleSphere("pebble", 0.003);
  t.spheres = {{Vector3d(0, 0, 0), 0.003},
               {Vector3d(0.004, 0, 0), 0.0015},
               {Vector3d(-0.004, 0, 0), 0.0015},
               {Vector3d(0.00575, 0, 0), 0.0004},
               {Vector3d(-0.00575, 0, 0), 0.0004},
               {Vector3d(0, 0.00275, 0), 0.00075}};
  // Stiffer: a 0.4 mm sphere must not sink half its radius into a wall at 2 m/s.
  ExpectGasContactsMatchBruteForce(t, 0.04, 0.0065, 3e5, 0.2, 300.0);
}

// Each clump takes its own share of the skin, from its own speed: a clump flying fast past a
// bed at rest rebuilds the list for its own share (a quarter of its bounding radius), not for
// the bed's, and the bed keeps the smallest share (a twentieth of the largest skin each). With
// one skin for all, chosen by the fastest clump, the fast one rebuilt the list every time it
// crossed half the largest skin, and the bed at rest listed every neighbour within it.
TEST(NeighborList, AFastClumpRebuildsForItsOwnShareOfTheSkinNotTheBeds) {
  SceneOptions o;
  o.gravity_m_s2 = Vector3d::Zero();
  o.local_damping = 0.0;
  o.skin_fraction = 0.4;       // the largest pair skin: 0.8 mm for the bed's 2 mm spheres
  o.contact.kn_N_per_m = 1e3;  // soft: a long step, so the boulder's speed stays modest
  o.contact.ks_N_per_m = 1e3;
  Scene scene(o);
  const double r = 0.002, gap = 1e-4;  // the bed's spheres 0.1 mm apart, none touching
  const int small = scene.AddTemplate(clump::MakeSingleSphere("grain", r));
  const int large = scene.AddTemplate(clump::MakeSingleSphere("boulder", 0.008));
  for (int i = 0; i < 10; ++i) {
    for (int j = 0; j < 10; ++j) {
      scene.AddClump({.template_index = small, .position = Vector3d(i, j, 0) * (2 * r + gap)});
    }
  }
  scene.Step(0);  // the step, from the bed's spheres
  const double dt = scene.time_step();
  // Fast enough that 50 steps' travel (what a share is sized for) is twice the boulder's cap.
  const double fast_share = 0.25 * 0.008;  // kFastSkinOfReach of the boulder's radius
  const double speed = 2.0 * fast_share / (50.0 * dt);
  scene.AddClump({.template_index = large,
                  .position = Vector3d(0, 0, 0.05),
                  .velocity = Vector3d(speed, 0, 0)});
  const int steps = 1000;
  scene.Step(steps);
  const double travelled = speed * dt * steps;
  const double one_skin_share = 0.5 * 0.4 * r;  // half the largest skin, 0.4 mm
  // One skin for all would rebuild every time the boulder crossed 0.4 mm: 200 times.
  ASSERT_GT(travelled / one_skin_share, 150.0);
  // The first build, the second that measures the boulder's speed, one for each share after.
  EXPECT_LE(scene.statistics().neighbor_rebuilds, travelled / fast_share + 3);
  // The bed's 0.1 mm gaps lie outside its spheres' shares together (0.04 mm each).
  EXPECT_EQ(scene.statistics().candidate_pairs, 0);
  EXPECT_EQ(scene.statistics().active_contacts, 0);
}

TEST(Determinism, SameInputGivesBitIdenticalResultsForOneTwoAndThreeThreads) {
  // 2000 dumbbells, 4000 spheres: above the size where the loops run in parallel. Each thread
  // moves its own run of clumps and computes the pairs whose sphere a is in it, a clump with a
  // pair in another run gathering its pairs' results (PartitionWork): three threads cut the bed
  // where two do not.
  struct Result {
    std::vector<Eigen::Vector4d> positions;  // centre and radius
    EnergyReport energy;
  };
  auto run = [](int threads) {
    omp_set_num_threads(threads);
    SceneOptions o;
    o.contact.kn_N_per_m = 1e5;  // soft: a long step, so few steps see many collisions
    o.contact.ks_N_per_m = 5e4;
    Scene scene = DroppedBed(o, Dumbbell(0.0012), 20, 5, 2.0);
    int most_contacts = 0;
    for (int i = 0; i < 10; ++i) {
      scene.Step(50);
      most_contacts = std::max(most_contacts, scene.statistics().active_contacts);
    }
    EXPECT_GT(most_contacts, 10);  // the run exercised contacts, not free flight alone
    return Result{scene.SpherePositions(), scene.Energy()};
  };
  const Result one = run(1);
  const Result two = run(2);
  const Result three = run(3);
  const Result again = run(2);
  omp_set_num_threads(omp_get_num_procs());
  ASSERT_EQ(one.positions.size(), two.positions.size());
  for (std::size_t i = 0; i < one.positions.size(); ++i) {
    EXPECT_EQ(one.positions[i], two.positions[i]) << i;
    EXPECT_EQ(one.positions[i], three.positions[i]) << i;
    EXPECT_EQ(two.positions[i], again.positions[i]) << i;
  }
  for (const Result* r : {&two, &three}) {
    EXPECT_EQ(r->energy.elastic, one.energy.elastic);
    EXPECT_EQ(r->energy.dissipated_friction, one.energy.dissipated_friction);
    EXPECT_EQ(r->energy.dissipated_viscous, one.energy.dissipated_viscous);
    EXPECT_EQ(r->energy.dissipated_local_damping, one.energy.dissipated_local_damping);
    EXPECT_EQ(r->energy.kinetic_translational, one.energy.kinetic_translational);
  }
}

// How busy the threads were in the step's shared phases is timed only where the step is shared,
// and a share's time inside a phase cannot exceed the phase's wall time: busy <= held.
TEST(StepStatistics, TheThreadsBusyTimeIsKeptOnlyForASharedStepAndWithinItsWallTime) {
  auto run = [](int threads) {
    omp_set_num_threads(threads);
    SceneOptions o;
    o.contact.kn_N_per_m = 1e5;
    o.contact.ks_N_per_m = 5e4;
    Scene scene = DroppedBed(o, Dumbbell(0.0012), 20, 5, 2.0);
    scene.Step(200);
    return scene.statistics();
  };
  const StepStatistics one = run(1);
  const StepStatistics two = run(2);
  omp_set_num_threads(omp_get_num_procs());
  EXPECT_EQ(one.seconds_contacts_held, 0.0);
  EXPECT_EQ(one.seconds_contacts_busy, 0.0);
  EXPECT_EQ(one.seconds_motion_held, 0.0);
  EXPECT_EQ(one.seconds_motion_busy, 0.0);
  EXPECT_GT(two.seconds_contacts_busy, 0.0);
  EXPECT_GT(two.seconds_motion_busy, 0.0);
  EXPECT_LE(two.seconds_contacts_busy, two.seconds_contacts_held);
  EXPECT_LE(two.seconds_motion_busy, two.seconds_motion_held);
  // Both phases' wall time is part of the step's own (the held time is two threads' worth).
  EXPECT_LE(two.seconds_contacts_held, 2.0 * two.seconds_contacts);
  EXPECT_LE(two.seconds_motion_held, 2.0 * two.seconds_integrate);
}

// The skin decides which pairs are listed, never which touch nor the order their forces are
// added in: each build picks its own skins (ChooseSkins), so the results must not depend on it. Two
// skins 40 times apart give other lists and rebuild counts and the same positions to the bit.
TEST(Determinism, TheSkinChangesTheListNotTheResult) {
  auto run = [](double skin_fraction) {
    SceneOptions o;
    o.contact.kn_N_per_m = 1e5;
    o.contact.ks_N_per_m = 5e4;
    o.skin_fraction = skin_fraction;
    Scene scene = DroppedBed(o, Dumbbell(0.0012), 12, 4, 2.0);
    std::int64_t pairs = 0;
    int most_contacts = 0;
    for (int i = 0; i < 20; ++i) {
      scene.Step(50);
      pairs += scene.statistics().candidate_pairs;
      most_contacts = std::max(most_contacts, scene.statistics().active_contacts);
    }
    EXPECT_GT(most_contacts, 10);  // the run exercised contacts
    return std::make_tuple(scene.SpherePositions(), pairs, scene.statistics().neighbor_rebuilds);
  };
  const auto [thin, thin_pairs, thin_builds] = run(0.05);
  const auto [wide, wide_pairs, wide_builds] = run(2.0);
  EXPECT_GT(wide_pairs, thin_pairs);
  EXPECT_LT(wide_builds, thin_builds);
  ASSERT_EQ(thin.size(), wide.size());
  for (std::size_t i = 0; i < thin.size(); ++i) EXPECT_EQ(thin[i], wide[i]) << i;
}

TEST(TimeStep, AStepAboveTheCriticalOneIsRefused) {
  Scene scene(SceneOptions{});
  const int t = scene.AddTemplate(clump::MakeSingleSphere("s", 0.01));
  scene.AddClump({.template_index = t});
  const double m = SphereMass(0.01, 2777.0);
  // Critical: sqrt(m / max(kn, ks)) for translation; rotation of a sphere (I = 0.4 m r^2,
  // R = r) gives sqrt(0.4) times that.
  EXPECT_NEAR(scene.CriticalTimeStep() / (std::sqrt(0.4) * std::sqrt(m / 2.4e7)), 1.0, 1e-12);
  try {
    scene.SetTimeStep(2.0 * scene.CriticalTimeStep());
    FAIL() << "expected pebbledem::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("solver: time_step_s = "), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("the critical step of this scene"), std::string::npos);
  }
}

TEST(Safety, InsertedOverlapStopsTheRunNamingTheClumps) {
  SceneOptions o;
  Scene scene(o);
  const int t = scene.AddTemplate(clump::MakeSingleSphere("s", 0.01));
  scene.AddClump({.template_index = t});
  scene.AddClump({.template_index = t, .position = Vector3d(0.005, 0, 0)});
  try {
    scene.Step();
    FAIL() << "expected InstabilityError";
  } catch (const InstabilityError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("clump 0 and clump 1 overlap by 150%"), std::string::npos) << msg;
    EXPECT_NE(msg.find("inserted overlapping"), std::string::npos) << msg;
    EXPECT_EQ(e.good_step(), 0);
  }
  // The state is the last good one: nothing moved.
  EXPECT_EQ(scene.step_count(), 0);
  EXPECT_EQ(scene.clump(1).position, Vector3d(0.005, 0, 0));
}

TEST(Safety, ASpeedAboveTheBoundStopsTheRunAndWritesTheLastGoodState) {
  const auto state_file = std::filesystem::temp_directory_path() / "pebbledem-last-good-state.csv";
  std::filesystem::remove(state_file);
  SceneOptions o;
  o.max_speed_m_s = 50.0;
  o.failure_state_path = state_file;
  Scene scene(o);
  const int t = scene.AddTemplate(clump::MakeSingleSphere("s", 0.01));
  scene.AddClump({.template_index = t});
  scene.AddClump(
      {.template_index = t, .position = Vector3d(0.1, 0, 0), .velocity = Vector3d(0, 0, -80)});
  try {
    scene.Step(10);
    FAIL() << "expected InstabilityError";
  } catch (const InstabilityError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("clump 1 moves at 80 m/s, above max_speed_m_s = 50"), std::string::npos)
        << msg;
    EXPECT_NE(msg.find("unstable at step 1"), std::string::npos) << msg;
    EXPECT_NE(msg.find("written to " + state_file.string()), std::string::npos) << msg;
  }
  EXPECT_EQ(scene.step_count(), 0);
  EXPECT_EQ(scene.clump(1).position, Vector3d(0.1, 0, 0));
  // The file holds the restored state: a header and both clumps, the second at x = 0.1 m with
  // its inserted -80 m/s.
  std::ifstream in(state_file);
  std::string header, first, second;
  std::getline(in, header);
  std::getline(in, first);
  std::getline(in, second);
  EXPECT_EQ(header.substr(0, 24), "clump,template,scale,x_m");
  EXPECT_EQ(second.substr(0, 12), "1,0,1,0.1,0,");
  EXPECT_NE(second.find(",-80,"), std::string::npos) << second;
  std::filesystem::remove(state_file);
}

TEST(Removal, RemovingClumpsKeepsTheOthersAndTheirContacts) {
  SceneOptions o;
  o.contact.kn_N_per_m = 1e5;  // soft: a long step, the bed settles in few steps
  o.contact.ks_N_per_m = 5e4;
  Scene scene = DroppedBed(o, Dumbbell(0.006), 3, 2);
  while (scene.time_s() < 0.3) scene.Step(200);
  const int before = scene.num_clumps();
  const ClumpState kept = scene.clump(before - 1);
  scene.RemoveClumps({0, 2});
  EXPECT_EQ(scene.num_clumps(), before - 2);
  EXPECT_EQ(scene.num_spheres(), 2 * (before - 2));
  EXPECT_EQ(scene.clump(before - 3).position, kept.position);
  scene.Step(10);
  EXPECT_GT(scene.statistics().active_contacts, 0);
}

// A bed with friction, rotating dumbbells and a plate pressing down: every part of the state a
// checkpoint must carry (shear history, angular momentum, walls) is exercised.
Scene PressedBed() {
  SceneOptions o;
  o.contact.kn_N_per_m = 1e5;
  o.contact.ks_N_per_m = 5e4;
  Scene scene = DroppedBed(o, Dumbbell(0.004), 5, 3, 0.5);
  while (scene.time_s() < 0.3) scene.Step(500);  // landed, nearly at rest
  double top = 0.0;
  for (const auto& sp : scene.SpherePositions()) {
    if (std::abs(sp.x()) < 0.02 && std::abs(sp.y()) < 0.02) top = std::max(top, sp.z() + sp.w());
  }
  const int plate = scene.AddBox(Vector3d(0, 0, top + 0.0052), Vector3d(0.02, 0.02, 0.005));
  // Slow enough that the plate keeps pressing the top dumbbells rather than knocking them off.
  scene.SetWallVelocity(plate, Vector3d(0, 0, -0.05));
  return scene;
}

TEST(Checkpoint, AResumedSceneGivesTheSameBitsAsTheOneThatWroteIt) {
  pebbledem::testing::TempDir dir;
  Scene original = PressedBed();
  original.Step(1500);
  ASSERT_GT(original.statistics().active_contacts, 10);
  original.WriteCheckpoint(dir / "scene.bin");
  Scene resumed = Scene::ReadCheckpoint(dir / "scene.bin", original.options());
  EXPECT_EQ(resumed.step_count(), original.step_count());
  EXPECT_EQ(resumed.time_s(), original.time_s());
  // Different rebuild histories from here on: the forces must not depend on them.
  for (int i = 0; i < 10; ++i) {
    original.Step(150);
    resumed.Step(150);
  }
  ASSERT_EQ(original.num_clumps(), resumed.num_clumps());
  for (int c = 0; c < original.num_clumps(); ++c) {
    const ClumpState a = original.clump(c), b = resumed.clump(c);
    EXPECT_EQ(a.position, b.position) << c;
    EXPECT_EQ(a.velocity, b.velocity) << c;
    EXPECT_EQ(a.angular_momentum, b.angular_momentum) << c;
    EXPECT_EQ(a.orientation.coeffs(), b.orientation.coeffs()) << c;
  }
  const int plate = original.num_walls() - 1;
  EXPECT_EQ(original.wall_load(plate).force, resumed.wall_load(plate).force);
  EXPECT_EQ(original.Energy().dissipated_friction, resumed.Energy().dissipated_friction);
}

TEST(Checkpoint, ADamagedFileIsRefusedNamingIt) {
  pebbledem::testing::TempDir dir;
  Scene scene = PressedBed();
  scene.Step(10);
  scene.WriteCheckpoint(dir / "scene.bin");
  const auto size = std::filesystem::file_size(dir / "scene.bin");
  std::filesystem::resize_file(dir / "scene.bin", size / 2);
  const std::string message = pebbledem::testing::ErrorOf(
      [&] { Scene::ReadCheckpoint(dir / "scene.bin", scene.options()); });
  EXPECT_NE(message.find("scene.bin: truncated"), std::string::npos) << message;
  std::ofstream(dir / "other.bin") << "not a checkpoint at all";
  const std::string other = pebbledem::testing::ErrorOf(
      [&] { Scene::ReadCheckpoint(dir / "other.bin", scene.options()); });
  EXPECT_NE(other.find("not a pebbledem scene checkpoint"), std::string::npos) << other;
  SceneOptions denser = scene.options();
  denser.density_kg_m3 = 3000.0;
  const std::string density =
      pebbledem::testing::ErrorOf([&] { Scene::ReadCheckpoint(dir / "scene.bin", denser); });
  EXPECT_NE(density.find("density"), std::string::npos) << density;
}

// The checkpoint stores each wall's kind as its number (0 a plane, 1 a box), and refuses any
// other: a damaged byte there once read as a box.
TEST(Checkpoint, AWallsKindIsStoredAsWhatItIsAndAnUnknownOneIsRefused) {
  pebbledem::testing::TempDir dir;
  const auto bytes_of = [&](bool box, const std::string& name) {
    Scene scene{SceneOptions{}};
    if (box) {
      scene.AddBox(Vector3d(0, 0, 1), Vector3d(0.1, 0.1, 0.1));
    } else {
      scene.AddPlane(Vector3d(0, 0, 1), Vector3d::UnitZ());
    }
    scene.WriteCheckpoint(dir / name);
    return pebbledem::testing::ReadFile(dir / name);
  };
  const std::string plane = bytes_of(false, "plane.bin");
  std::string box = bytes_of(true, "box.bin");
  ASSERT_EQ(plane.size(), box.size());
  // The first byte that differs is the kind's: the walls' points are the same.
  const auto kind = static_cast<std::size_t>(
      std::mismatch(plane.begin(), plane.end(), box.begin()).first - plane.begin());
  ASSERT_LT(kind, plane.size());
  EXPECT_EQ(plane[kind], 0);
  EXPECT_EQ(box[kind], 1);
  box[kind] = 2;
  pebbledem::testing::WriteFile(dir / "box.bin", box);
  const std::string message =
      pebbledem::testing::ErrorOf([&] { Scene::ReadCheckpoint(dir / "box.bin", SceneOptions{}); });
  EXPECT_NE(message.find("box.bin: wall kind = 2: expected 0 (a plane) or 1 (a box)"),
            std::string::npos)
      << message;
}

TEST(MovingWall, PlateForceIsTheSumOfItsContactForces) {
  Scene scene = PressedBed();
  const int plate = scene.num_walls() - 1;
  int checked = 0;
  for (int i = 0; i < 40; ++i) {
    scene.Step(100);
    Vector3d sum = Vector3d::Zero();
    int n = 0;
    for (const ContactRecord& c : scene.Contacts()) {
      if (c.clump_b != -1 - plate) continue;
      sum -= c.force_on_a;  // the contact's force on the plate
      ++n;
    }
    const WallLoad& load = scene.wall_load(plate);
    EXPECT_EQ(load.contacts, n);
    // Same terms summed in the same order: equal to rounding.
    EXPECT_LE((load.force - sum).norm(), 1e-12 * std::max(1.0, sum.norm()));
    if (n > 0) ++checked;
  }
  EXPECT_GT(checked, 10);  // the plate did press on the bed
}

TEST(Statistics, UnbalancedForceRatioIsZeroAtRestAndLargeOnImpact) {
  SceneOptions o;
  o.local_damping = 0.7;
  Scene scene(o);
  scene.AddPlane(Vector3d::Zero(), Vector3d::UnitZ());
  const double r = 0.01;
  const int t = scene.AddTemplate(clump::MakeSingleSphere("s", r));
  for (int i = 0; i < 3; ++i) {
    scene.AddClump(
        {.template_index = t, .position = Vector3d(0, 0, r + 2 * r * i + 1e-4 * (i + 1))});
  }
  scene.Step(1);  // in the air: no contact force to compare with
  EXPECT_EQ(scene.statistics().UnbalancedForceRatio(), 1.0);
  double most = 0.0;
  for (int i = 0; i < 200; ++i) {
    scene.Step(1);
    most = std::max(most, scene.statistics().UnbalancedForceRatio());
  }
  EXPECT_GT(most, 0.3);  // landing: forces far from balance
  while (scene.time_s() < 0.5) scene.Step(100);
  // At rest each sphere's contacts carry its weight exactly: 1e-6 as the column's floor force.
  EXPECT_LT(scene.statistics().UnbalancedForceRatio(), 1e-6);
}

TEST(Slope, FrictionSetDuringTheRunTakesOverAtOnce) {
  // mu = 0.8 would hold the tile on 30 deg; set to 0.37 it slides at g (sin - 0.37 cos), 1 %.
  const double r = 0.01, theta = 30.0 * kPi / 180;
  const SlopeRun slide = OnSlope(Tile(r), 30.0, 0.8, r, 0.37);
  EXPECT_NEAR(slide.acceleration / (9.81 * (std::sin(theta) - 0.37 * std::cos(theta))), 1.0, 0.01);
  const SlopeRun stay = OnSlope(Tile(r), 30.0, 0.8, r);
  EXPECT_LT(std::abs(stay.acceleration), 1e-3);
}

TEST(Stiffness, ScalingHalvesTheCriticalStepForFourTimesTheStiffness) {
  Scene scene = PressedBed();
  const double before = scene.CriticalTimeStep();
  scene.ScaleStiffness(4.0);
  // sqrt(m / k): exact to rounding.
  EXPECT_NEAR(scene.CriticalTimeStep(), 0.5 * before, 1e-15);
  EXPECT_DOUBLE_EQ(scene.options().contact.kn_N_per_m, 4e5);
}

}  // namespace
}  // namespace pebbledem::solver
