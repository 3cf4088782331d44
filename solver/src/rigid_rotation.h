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

// sin and cos of a half angle: from their series below 1e-3 rad (a step's rotation is about
// 1e-4 rad), where the truncation (x^7 / 5040) is far below double precision, and from libm
// above.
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

// Rotates `q` (body to world) by the free motion over `h` seconds with world angular momentum
// `angular_momentum_world` and principal moments `inertia` (body axes). For bodies with unequal
// moments; the scene sends bodies with equal ones to RotateIsotropic, once decided per clump.
// The free-body splitting (symmetric, second order): rotations about the body's principal
// axes x, y, z, y, x by the angle its angular momentum gives about each. A rotation about a
// principal axis is a quaternion with one vector component, so each is written out: q * dq in
// 8 products and the body-frame angular momentum turned back in the plane of the other two axes
// (the same as Eigen's AngleAxis and quaternion products to round-off; RigidRotation tests).
inline void RotateFreeBody(Eigen::Quaterniond& q,
                           const Eigen::Vector3d& angular_momentum_world,
                           const Eigen::Vector3d& inertia,
                           double h) {
  Eigen::Vector3d l_body = q.conjugate() * angular_momentum_world;
  double w = q.w();
  Eigen::Vector3d v = q.vec();
  auto sub_rotation = [&](int i, double tau) {
    const int a = (i + 1) % 3, b = (i + 2) % 3;
    const double phi = tau * l_body[i] / inertia[i];
    double s, c;
    HalfAngleSinCos(0.5 * phi, s, c);
    // q * (c, s e_i)
    const double w1 = c * w - s * v[i];
    const double vi = c * v[i] + s * w;
    const double va = c * v[a] + s * v[b];
    const double vb = c * v[b] - s * v[a];
    w = w1;
    v[i] = vi;
    v[a] = va;
    v[b] = vb;
    // l_body turned by -phi about e_i: cos phi = 1 - 2 s^2, sin phi = 2 s c.
    const double cp = 1.0 - 2.0 * s * s, sp = 2.0 * s * c;
    const double la = cp * l_body[a] + sp * l_body[b];
    const double lb = cp * l_body[b] - sp * l_body[a];
    l_body[a] = la;
    l_body[b] = lb;
  };
  sub_rotation(0, 0.5 * h);
  sub_rotation(1, 0.5 * h);
  sub_rotation(2, h);
  sub_rotation(1, 0.5 * h);
  sub_rotation(0, 0.5 * h);
  q = Eigen::Quaterniond(w, v.x(), v.y(), v.z());
  q.normalize();
}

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
