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

// sin and cos of `x`: from their series below 1e-3 rad in magnitude, where the truncation
// (x^7 / 5040, x^6 / 720) is far below double precision, and from libm above. A step turns a
// clump by far less than 1e-3 rad, so the step's rotations call no libm.
inline void SinCos(double x, double& s, double& c) {
  if (std::abs(x) < 1e-3) {
    const double x2 = x * x;
    s = x * (1.0 - x2 / 6.0 * (1.0 - x2 / 20.0));
    c = 1.0 - x2 / 2.0 * (1.0 - x2 / 12.0);
  } else {
    s = std::sin(x);
    c = std::cos(x);
  }
}

// The exact rotation of a body with equal principal moments: one turn by |omega| h about
// omega (world frame).
inline void RotateIsotropic(Eigen::Quaterniond& q, const Eigen::Vector3d& omega_world, double h) {
  const double w = omega_world.norm();
  if (w == 0.0) return;
  double s, c;
  SinCos(0.5 * w * h, s, c);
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
  Eigen::Vector4d qc = q.coeffs();  // x, y, z, w
  // The three divisions at once, off the chain of the five turns (each turn needs the last).
  const Eigen::Vector3d inverse_inertia = inertia.cwiseInverse();
  // A turn by phi about body axis i, written out: q = q (cos phi/2, sin phi/2 e_i), and the
  // body-frame momentum turned by -phi about e_i (a plane rotation of its other two components).
  auto sub_rotation = [&](int i, double tau) {
    const double phi = tau * l_body[i] * inverse_inertia[i];
    double s, c;
    SinCos(0.5 * phi, s, c);
    const int j = (i + 1) % 3, k = (i + 2) % 3;
    const Eigen::Vector4d old = qc;
    qc[3] = c * old[3] - s * old[i];
    qc[i] = c * old[i] + s * old[3];
    qc[j] = c * old[j] + s * old[k];
    qc[k] = c * old[k] - s * old[j];
    const double cos_phi = 1.0 - 2.0 * s * s, sin_phi = 2.0 * s * c;
    const double lj = l_body[j], lk = l_body[k];
    l_body[j] = cos_phi * lj + sin_phi * lk;
    l_body[k] = cos_phi * lk - sin_phi * lj;
  };
  sub_rotation(0, 0.5 * h);
  sub_rotation(1, 0.5 * h);
  sub_rotation(2, h);
  sub_rotation(1, 0.5 * h);
  sub_rotation(0, 0.5 * h);
  q.coeffs() = qc;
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
