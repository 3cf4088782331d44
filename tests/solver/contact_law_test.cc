#include "pebbledem/solver/contact_law.h"

#include <functional>
#include <limits>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

namespace pebbledem::solver {
namespace {

struct Impact {
  double duration;
  double restitution;
};

// A second method for the closed forms: integrates m x'' = f(x, v) for the overlap x of a normal
// impact (x = 0, v = v0 > 0 at first touch) with classical RK4 and a tiny step, until the
// overlap returns to zero, and returns contact duration and -v_end / v0.
Impact IntegrateImpact(double m,
                       double k,
                       double v0,
                       const std::function<double(double, double)>& force) {
  const double h = 1e-5 * ContactDuration(m, k);
  double x = 0.0, v = v0, t = 0.0;
  auto acc = [&](double xx, double vv) { return force(xx, vv) / m; };
  for (;;) {
    const double k1x = v, k1v = acc(x, v);
    const double k2x = v + 0.5 * h * k1v, k2v = acc(x + 0.5 * h * k1x, v + 0.5 * h * k1v);
    const double k3x = v + 0.5 * h * k2v, k3v = acc(x + 0.5 * h * k2x, v + 0.5 * h * k2v);
    const double k4x = v + h * k3v, k4v = acc(x + h * k3x, v + h * k3v);
    const double x_new = x + h / 6.0 * (k1x + 2 * k2x + 2 * k3x + k4x);
    const double v_new = v + h / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v);
    if (x_new < 0.0) {  // left contact within this step: interpolate the crossing
      const double s = x / (x - x_new);
      return {t + s * h, -(v + s * (v_new - v)) / v0};
    }
    x = x_new;
    v = v_new;
    t += h;
  }
}

TEST(ContactLaw, UndampedSpringTakesHalfAPeriodAndRestoresEnergy) {
  const double m = 0.01, k = 4.8e6;
  const Impact r = IntegrateImpact(m, k, 0.5, [k](double x, double) { return -k * x; });
  EXPECT_NEAR(r.duration / ContactDuration(m, k), 1.0, 1e-6);
  EXPECT_NEAR(r.restitution, 1.0, 1e-6);
}

TEST(ContactLaw, RestitutionFromDampingRatioMatchesTheDampedOscillator) {
  const double m = 0.02, k = 1e5;
  for (double zeta : {0.05, 0.2, 0.5, 0.8}) {
    const double c = 2.0 * zeta * std::sqrt(k * m);
    const Impact r =
        IntegrateImpact(m, k, 1.0, [k, c](double x, double v) { return -k * x - c * v; });
    EXPECT_NEAR(r.restitution / RestitutionFromDampingRatio(zeta), 1.0, 1e-6) << zeta;
    EXPECT_NEAR(r.duration / DampedContactDuration(m, k, zeta), 1.0, 1e-6) << zeta;
  }
}

TEST(ContactLaw, DampingRatioInvertsRestitution) {
  for (double e : {0.1, 0.42, 0.9, 1.0}) {
    EXPECT_NEAR(RestitutionFromDampingRatio(DampingRatioFromRestitution(e)), e, 1e-12);
  }
  // A value quoted in the DEM literature: e = 0.5 needs zeta = 0.2155.
  EXPECT_NEAR(DampingRatioFromRestitution(0.5), 0.2155, 1e-4);
}

TEST(ContactLaw, LocalDampingRestitutionMatchesIntegration) {
  const double m = 0.01, k = 4.8e6;
  for (double alpha : {0.1, 0.7, 0.9}) {
    // PFC local damping on the contact force: F - alpha |F| sign(v).
    const Impact r = IntegrateImpact(m, k, 0.3, [k, alpha](double x, double v) {
      const double f = -k * x;
      return f - alpha * std::abs(f) * (v > 0 ? 1.0 : (v < 0 ? -1.0 : 0.0));
    });
    EXPECT_NEAR(r.restitution / RestitutionFromLocalDamping(alpha), 1.0, 1e-4) << alpha;
  }
  EXPECT_NEAR(RestitutionFromLocalDamping(0.7), 0.420, 5e-4);  // the paper's alpha
}

TEST(ContactLaw, EffectiveMassOfAWallContactIsTheBodyMass) {
  EXPECT_DOUBLE_EQ(EffectiveMass(2.0, std::numeric_limits<double>::infinity()), 2.0);
  EXPECT_DOUBLE_EQ(EffectiveMass(2.0, 2.0), 1.0);
}

TEST(ContactLaw, CentralDifferenceStabilityLimitIsTwoOverTheAngularFrequency) {
  EXPECT_DOUBLE_EQ(CentralDifferenceStabilityLimit(1.0, 4.0), 1.0);
}

// Two touching spheres of radius r along x, each of mass ms (inertia by hand: about x 2 x 0.4
// ms r^2, about y and z 2 x (0.4 + 1) ms r^2). Reach from x: r; from y and z: 2 r. Bounds:
// translation sqrt(2 ms / k), about x sqrt(0.8 ms / k), about y sqrt(2.8 ms r^2 / (k 4 r^2)) =
// sqrt(0.7 ms / k), the smallest; the bounding-radius bound, sqrt(0.8 ms r^2 / (k 4 r^2)) =
// sqrt(0.2 ms / k), is 1.87 times shorter.
TEST(ContactLaw, ADumbbellsStepIsBoundByItsTumbleNotItsSpinAboutItsAxis) {
  const double r = 0.004, ms = 2777.0 * 4.0 / 3.0 * std::numbers::pi * r * r * r, k = 2.4e7;
  const std::vector<clump::Sphere> spheres{{Eigen::Vector3d(-r, 0, 0), r},
                                           {Eigen::Vector3d(r, 0, 0), r}};
  const Eigen::Vector3d reach = AxisReach(spheres);
  EXPECT_DOUBLE_EQ(reach.x(), r);
  EXPECT_DOUBLE_EQ(reach.y(), 2.0 * r);
  EXPECT_DOUBLE_EQ(reach.z(), 2.0 * r);
  const Eigen::Vector3d inertia(0.8 * ms * r * r, 2.8 * ms * r * r, 2.8 * ms * r * r);
  EXPECT_NEAR(
      RigidBodyStepBound(2.0 * ms, inertia, reach, k) / std::sqrt(0.7 * ms / k), 1.0, 1e-12);
  // A sphere: sqrt(0.4 m / k) about every axis, below sqrt(m / k).
  const std::vector<clump::Sphere> one{{Eigen::Vector3d::Zero(), r}};
  EXPECT_NEAR(
      RigidBodyStepBound(ms, Eigen::Vector3d::Constant(0.4 * ms * r * r), AxisReach(one), k) /
          std::sqrt(0.4 * ms / k),
      1.0,
      1e-12);
}

}  // namespace
}  // namespace pebbledem::solver
