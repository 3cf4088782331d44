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

// The sine and cosine of a half turn's angle: from their series below 1e-3 rad, where the
// truncation (x^7 / 5040) is far below double precision, and from libm above. A clump turns by
// about 1e-6 rad a step, where libm's sin and cos took a tenth of a clump bed's step (perf, the
// paper's plate).
inline void HalfAngleSinCos(double half, double& s, double& c) {
  if (std::abs(half) < 1e-3) {
    const double x2 = half * half;
    s = half * (1.0 - x2 / 6.0 * (1.0 - x2 / 20.0));
    c = 1.0 - x2 / 2.0 * (1.0 - x2 / 12.0);
  } else {
    s = std::sin(half);
    c = std::cos(half);
  }
}

// The exact rotation of a body with equal principal moments: one turn by |omega| h about
// omega (world frame).
inline void RotateIsotropic(Eigen::Quaterniond& q, const Eigen::Vector3d& omega_world, double h) {
  const double w = omega_world.norm();
  if (w == 0.0) return;
  double s, c;
  HalfAngleSinCos(0.5 * w * h, s, c);
  const Eigen::Vector3d axis = omega_world * (s / w);
  q = Eigen::Quaterniond(c, axis.x(), axis.y(), axis.z()) * q;
  q.normalize();
}

// One exact turn of the splitting: by phi = tau L_axis / I_axis about body axis kAxis, q by its
// quaternion (c, s e_axis) and the body-frame momentum, whose components turn the other way, by
// the plane rotation of its other two. Written out for a fixed axis: the general product with
// the turn's zero components, through a quaternion built by a run-time index, went through
// memory (its stores of zeros were a clump bed's hottest instructions, perf annotate).
template <int kAxis>
inline void TurnAboutBodyAxis(Eigen::Quaterniond& q,
                              Eigen::Vector3d& l_body,
                              const Eigen::Vector3d& inertia,
                              double tau) {
  constexpr int j = (kAxis + 1) % 3, k = (kAxis + 2) % 3;
  double s, c;
  HalfAngleSinCos(0.5 * tau * l_body[kAxis] / inertia[kAxis], s, c);
  Eigen::Vector4d& v = q.coeffs();  // x, y, z, w
  const double w = v[3], qa = v[kAxis], qj = v[j], qk = v[k];
  v[3] = c * w - s * qa;
  v[kAxis] = c * qa + s * w;
  v[j] = c * qj + s * qk;
  v[k] = c * qk - s * qj;
  const double cos_phi = 1.0 - 2.0 * s * s, sin_phi = 2.0 * s * c;
  const double lj = l_body[j], lk = l_body[k];
  l_body[j] = cos_phi * lj + sin_phi * lk;
  l_body[k] = cos_phi * lk - sin_phi * lj;
}

// Rotates `q` (body to world) by the free motion over `h` seconds with world angular momentum
// `angular_momentum_world` and principal moments `inertia` (body axes). For bodies with unequal
// moments; the scene sends bodies with equal ones to RotateIsotropic, once decided per clump.
inline void RotateFreeBody(Eigen::Quaterniond& q,
                           const Eigen::Vector3d& angular_momentum_world,
                           const Eigen::Vector3d& inertia,
                           double h) {
  Eigen::Vector3d l_body = q.conjugate() * angular_momentum_world;
  TurnAboutBodyAxis<0>(q, l_body, inertia, 0.5 * h);
  TurnAboutBodyAxis<1>(q, l_body, inertia, 0.5 * h);
  TurnAboutBodyAxis<2>(q, l_body, inertia, h);
  TurnAboutBodyAxis<1>(q, l_body, inertia, 0.5 * h);
  TurnAboutBodyAxis<0>(q, l_body, inertia, 0.5 * h);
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
