#pragma once
// Orientation update of a free rigid body over one step, by the symplectic splitting of
// Dullweber, Leimkuhler & McLachlan (J. Chem. Phys. 107, 5840, 1997): the kinetic energy
// H = sum_k L_k^2 / (2 I_k) is split into its three principal terms, each of which is an exact
// rotation about one body axis, composed symmetrically (1/2, 2/2, 3, 2/2, 1/2). The world angular
// momentum is unchanged by a free rotation; the body-frame components turn with the body. |L| is
// kept exactly and the energy error stays bounded (no secular drift), which is what Euler's
// equations for an asymmetric clump need.

#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace pebbledem::solver::internal {

// The exact rotation of a body with equal principal moments: one turn by |omega| h about
// omega (world frame). The half-angle sine and cosine come from their series below 1e-3 rad,
// where the truncation (x^7 / 5040) is far below double precision, and from libm above.
inline void RotateIsotropic(Eigen::Quaterniond& q, const Eigen::Vector3d& omega_world, double h) {
  const double w = omega_world.norm();
  if (w == 0.0) return;
  const double half = 0.5 * w * h;
  double s, c;
  if (half < 1e-3) {
    const double x2 = half * half;
    s = half * (1.0 - x2 / 6.0 * (1.0 - x2 / 20.0));
    c = 1.0 - x2 / 2.0 * (1.0 - x2 / 12.0);
  } else {
    s = std::sin(half);
    c = std::cos(half);
  }
  const Eigen::Vector3d axis = omega_world * (s / w);
  q = Eigen::Quaterniond(c, axis.x(), axis.y(), axis.z()) * q;
  q.normalize();
}

// Rotates `q` (body to world) by the free motion over `h` seconds with world angular momentum
// `angular_momentum_world` and principal moments `inertia` (body axes). For bodies with unequal
// moments; the scene sends bodies with equal ones to RotateIsotropic, once decided per clump.
inline void RotateFreeBody(Eigen::Quaterniond& q,
                           const Eigen::Vector3d& angular_momentum_world,
                           const Eigen::Vector3d& inertia,
                           double h) {
  Eigen::Vector3d l_body = q.conjugate() * angular_momentum_world;
  auto sub_rotation = [&](int axis, double tau) {
    const double phi = tau * l_body[axis] / inertia[axis];
    const Eigen::Quaterniond dq(Eigen::AngleAxisd(phi, Eigen::Vector3d::Unit(axis)));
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

// World angular velocity from world angular momentum: omega = R I^-1 R^T L.
inline Eigen::Vector3d AngularVelocity(const Eigen::Quaterniond& q,
                                       const Eigen::Vector3d& angular_momentum_world,
                                       const Eigen::Vector3d& inertia) {
  const Eigen::Vector3d l_body = q.conjugate() * angular_momentum_world;
  return q * l_body.cwiseQuotient(inertia);
}

// World angular momentum from world angular velocity: L = R I R^T omega.
inline Eigen::Vector3d AngularMomentum(const Eigen::Quaterniond& q,
                                       const Eigen::Vector3d& omega_world,
                                       const Eigen::Vector3d& inertia) {
  const Eigen::Vector3d w_body = q.conjugate() * omega_world;
  return q * w_body.cwiseProduct(inertia);
}

}  // namespace pebbledem::solver::internal
