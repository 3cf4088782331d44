// The free-body splitting's written-out sub-rotations against the same splitting composed of
// Eigen's AngleAxis rotations and quaternion products (the second method), over random
// orientations, angular momenta and inertias, for the small angles of a DEM step and for
// large ones.

#include "../../solver/src/rigid_rotation.h"

#include <random>

#include <gtest/gtest.h>

namespace pebbledem::solver::internal {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;

void ReferenceFreeBody(Quaterniond& q, const Vector3d& l_world, const Vector3d& inertia, double h) {
  Vector3d l_body = q.conjugate() * l_world;
  auto sub_rotation = [&](int axis, double tau) {
    const double phi = tau * l_body[axis] / inertia[axis];
    const Quaterniond dq(Eigen::AngleAxisd(phi, Vector3d::Unit(axis)));
    q = q * dq;
    l_body = dq.conjugate() * l_body;
  };
  sub_rotation(0, 0.5 * h);
  sub_rotation(1, 0.5 * h);
  sub_rotation(2, h);
  sub_rotation(1, 0.5 * h);
  sub_rotation(0, 0.5 * h);
  q.normalize();
}

TEST(RigidRotation, TheWrittenOutSplittingIsEigensToRoundOff) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0), moment(0.2, 5.0);
  // Rotation per step (|L| h / I) of about 1e-5 to 1 rad: the series and the libm branches.
  for (double angle : {1e-5, 1e-4, 1e-3, 0.1, 1.0}) {
    for (int trial = 0; trial < 200; ++trial) {
      Quaterniond q(unit(rng), unit(rng), unit(rng), unit(rng));
      q.normalize();
      const Vector3d inertia(moment(rng), moment(rng), moment(rng));
      const Vector3d l(unit(rng), unit(rng), unit(rng));
      const double h = angle * inertia.minCoeff() / l.norm();
      Quaterniond fast = q, reference = q;
      // Many steps, so that differences of round-off that grew would show.
      for (int step = 0; step < 50; ++step) {
        RotateFreeBody(fast, l, inertia, h);
        ReferenceFreeBody(reference, l, inertia, h);
      }
      // q and -q are the same rotation.
      const double d = std::min((fast.coeffs() - reference.coeffs()).norm(),
                                (fast.coeffs() + reference.coeffs()).norm());
      EXPECT_LT(d, 1e-13) << "angle " << angle << ", trial " << trial;
    }
  }
}

TEST(RigidRotation, HalfAngleSeriesMeetsLibmAtItsBound) {
  for (double x : {1e-9, 1e-6, 1e-4, 9.99e-4, -5e-4}) {
    double s, c;
    HalfAngleSinCos(x, s, c);
    EXPECT_NEAR(s, std::sin(x), 2e-16 * std::abs(x)) << x;
    EXPECT_NEAR(c, std::cos(x), 2e-16) << x;
  }
}

}  // namespace
}  // namespace pebbledem::solver::internal
