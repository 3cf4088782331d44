#include "pebbledem/geometry/mass_properties.h"

#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "pebbledem/core/error.h"

namespace pebbledem::geometry {
namespace {

using Eigen::Vector3d;
using Eigen::Vector4d;
constexpr double kPi = std::numbers::pi;

// An independent second method for spheres centred on the X axis: the union is a solid of
// revolution with squared radius rho^2(x) = max_i (r_i^2 - (x - x_i)^2), integrated along X by
// composite Simpson on a fine grid. Returns volume, centroid x, I about X, I about Y through the
// centroid.
struct Revolution {
  double volume, cx, ixx, iyy;
};
Revolution RevolutionIntegral(const std::vector<Vector4d>& spheres) {
  double lo = 1e300, hi = -1e300;
  for (const Vector4d& s : spheres) {
    lo = std::min(lo, s[0] - s[3]);
    hi = std::max(hi, s[0] + s[3]);
  }
  constexpr int kSteps = 400000;
  const double h = (hi - lo) / kSteps;
  double v = 0, mx = 0, ixx = 0, m2 = 0, quartic = 0;
  for (int k = 0; k <= kSteps; ++k) {
    const double x = lo + k * h;
    double rho2 = 0.0;
    for (const Vector4d& s : spheres) rho2 = std::max(rho2, s[3] * s[3] - (x - s[0]) * (x - s[0]));
    const double w = (k == 0 || k == kSteps ? 1.0 : (k % 2 ? 4.0 : 2.0)) * h / 3.0;
    v += w * kPi * rho2;
    mx += w * kPi * rho2 * x;
    m2 += w * kPi * rho2 * x * x;
    ixx += w * kPi * rho2 * rho2 / 2.0;
    quartic += w * kPi * rho2 * rho2 / 4.0;
  }
  const double cx = mx / v;
  return {v, cx, ixx, quartic + m2 - v * cx * cx};
}

TEST(UnionMassProperties, OneSphereIsExact) {
  const double r = 0.013;
  const auto m = ComputeUnionMassProperties({Vector4d(0.1, -0.2, 0.05, r)});
  const double v = 4.0 / 3.0 * kPi * r * r * r;
  EXPECT_NEAR(m.volume, v, 1e-3 * v);  // the 0.1 %
  EXPECT_NEAR(m.volume, v, 1e-10 * v);
  EXPECT_NEAR((m.centroid - Vector3d(0.1, -0.2, 0.05)).norm(), 0.0, 1e-12);
  for (int a = 0; a < 3; ++a)
    EXPECT_NEAR(m.principal_moments[a], 0.4 * v * r * r, 1e-9 * v * r * r);
  EXPECT_LT(m.relative_error, 1e-7);
}

TEST(UnionMassProperties, TwoOverlappingSpheresMatchTheLensAndARevolutionIntegral) {
  const double r = 1.0, d = 1.0;
  const std::vector<Vector4d> spheres = {Vector4d(0, 0, 0, r), Vector4d(d, 0, 0, r)};
  const auto m = ComputeUnionMassProperties(spheres);
  // Two spheres less their lens: V_lens = pi (4r + d)(2r - d)^2 / 12.
  const double lens = kPi * (4 * r + d) * (2 * r - d) * (2 * r - d) / 12.0;
  const double v = 2.0 * 4.0 / 3.0 * kPi * r * r * r - lens;
  EXPECT_NEAR(m.volume, v, 5e-3 * v);
  EXPECT_NEAR(m.volume, v, 1e-7 * v);
  const Revolution rev = RevolutionIntegral(spheres);
  EXPECT_NEAR(m.centroid.x(), 0.5 * d, 1e-9);
  EXPECT_NEAR(m.centroid.x(), rev.cx, 1e-7);
  EXPECT_NEAR(m.principal_moments[0], rev.ixx, 5e-3 * rev.ixx);
  EXPECT_NEAR(m.principal_moments[0], rev.ixx, 1e-6 * rev.ixx);
  EXPECT_NEAR(m.principal_moments[1], rev.iyy, 1e-6 * rev.iyy);
  EXPECT_NEAR(m.principal_moments[2], rev.iyy, 1e-6 * rev.iyy);
}

TEST(UnionMassProperties, AChainOfSpheresApproachesTheCapsule) {
  const double r = 1.0, length = 10.0;  // between the end spheres' centres
  std::vector<Vector4d> spheres;
  constexpr int kCount = 101;
  for (int k = 0; k < kCount; ++k) {
    spheres.emplace_back(-0.5 * length + length * k / (kCount - 1), 0, 0, r);
  }
  // Turned off the axes, so the slices cut the chain obliquely.
  const Eigen::Matrix3d turn =
      (Eigen::AngleAxisd(0.7, Vector3d::UnitZ()) * Eigen::AngleAxisd(0.4, Vector3d::UnitY()))
          .toRotationMatrix();
  std::vector<Vector4d> turned;
  for (const Vector4d& s : spheres) {
    Vector4d t;
    t << turn * s.head<3>(), s[3];
    turned.push_back(t);
  }
  const auto m = ComputeUnionMassProperties(turned, 1e-6);
  // The capsule: a cylinder of length L and two hemispheres.
  const double v = kPi * r * r * length + 4.0 / 3.0 * kPi * r * r * r;
  const double i_axis = kPi * r * r * r * r * length / 2.0 + 8.0 / 15.0 * kPi * std::pow(r, 5);
  const double hemi = 2.0 / 3.0 * kPi * r * r * r;
  const double i_hemi_own = 0.4 * hemi * r * r - hemi * std::pow(3.0 * r / 8.0, 2);
  const double i_cross = kPi * r * r * length * (r * r / 4.0 + length * length / 12.0) +
                         2.0 * (i_hemi_own + hemi * std::pow(0.5 * length + 3.0 * r / 8.0, 2));
  EXPECT_NEAR(m.volume, v, 5e-3 * v);
  const Eigen::Matrix3d body = turn.transpose() * m.inertia * turn;
  EXPECT_NEAR(body(0, 0), i_axis, 5e-3 * i_axis);
  EXPECT_NEAR(body(1, 1), i_cross, 5e-3 * i_cross);
  EXPECT_NEAR(body(2, 2), i_cross, 5e-3 * i_cross);
  EXPECT_NEAR(m.centroid.norm(), 0.0, 1e-9);
  // And tightly against the revolution integral of the same chain (its scallops included).
  const Revolution rev = RevolutionIntegral(spheres);
  EXPECT_NEAR(m.volume, rev.volume, 2e-6 * rev.volume);
  EXPECT_NEAR(body(0, 0), rev.ixx, 2e-6 * rev.ixx);
  EXPECT_NEAR(body(1, 1), rev.iyy, 2e-6 * rev.iyy);
  EXPECT_LT(m.relative_error, 1e-6);
}

TEST(UnionMassProperties, ThreeSpheresInGeneralPositionMatchMonteCarlo) {
  const std::vector<Vector4d> spheres = {
      Vector4d(0.0, 0.0, 0.0, 1.0), Vector4d(0.9, 0.5, 0.2, 0.7), Vector4d(-0.3, 0.8, 0.6, 0.6)};
  const auto m = ComputeUnionMassProperties(spheres);
  std::mt19937_64 rng(7);
  const Vector3d lo(-1.0, -1.0, -1.0), hi(1.6, 1.4, 1.2);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  constexpr int kSamples = 2'000'000;
  double n = 0;
  Vector3d first = Vector3d::Zero();
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();
  for (int k = 0; k < kSamples; ++k) {
    const Vector3d p = lo + Vector3d(u(rng), u(rng), u(rng)).cwiseProduct(hi - lo);
    bool in = false;
    for (const Vector4d& s : spheres) in = in || (p - s.head<3>()).squaredNorm() <= s[3] * s[3];
    if (!in) continue;
    n += 1;
    first += p;
    second += p * p.transpose();
  }
  const double box = (hi - lo).prod();
  const double v = box * n / kSamples;
  const Vector3d c = first / n;
  const Eigen::Matrix3d m2 = (second / n - c * c.transpose()) * v;
  const Eigen::Matrix3d inertia = Eigen::Matrix3d::Identity() * m2.trace() - m2;
  EXPECT_NEAR(m.volume, v, 5e-3 * v);
  EXPECT_NEAR((m.centroid - c).norm(), 0.0, 5e-3);
  EXPECT_NEAR((m.inertia - inertia).norm(), 0.0, 5e-3 * inertia.norm());
  // The principal axes diagonalise the tensor.
  const Eigen::Matrix3d diag = m.principal_axes.transpose() * m.inertia * m.principal_axes;
  EXPECT_NEAR(diag(0, 1), 0.0, 1e-12 * m.inertia.norm());
  EXPECT_NEAR(m.principal_axes.determinant(), 1.0, 1e-12);
}

TEST(UnionMassProperties, ANestedOrRepeatedSphereAddsNothing) {
  const auto one = ComputeUnionMassProperties({Vector4d(0, 0, 0, 1)});
  const auto nested = ComputeUnionMassProperties(
      {Vector4d(0, 0, 0, 1), Vector4d(0.2, 0.1, 0.0, 0.5), Vector4d(0, 0, 0, 1)});
  EXPECT_NEAR(nested.volume, one.volume, 1e-10 * one.volume);
  EXPECT_NEAR(nested.principal_moments[0], one.principal_moments[0], 1e-9);
}

TEST(UnionMassProperties, RefusesABadSphere) {
  EXPECT_THROW(ComputeUnionMassProperties({}), Error);
  EXPECT_THROW(ComputeUnionMassProperties({Vector4d(0, 0, 0, -1)}), Error);
}

}  // namespace
}  // namespace pebbledem::geometry
