#pragma once
// Closed-form relations of the linear spring-dashpot contact (Cundall & Strack 1979), one pure
// function per formula. Used to choose time steps, to turn a restitution into a damping ratio,
// and by the tests as the independent answers the integrator is checked against.

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include <Eigen/Core>

#include "pebbledem/clump/clump.h"

namespace pebbledem::solver {

// Effective mass of a two-body contact, m1 m2 / (m1 + m2). A wall is m2 = infinity: pass
// std::numeric_limits<double>::infinity() and get m1.
inline double EffectiveMass(double m1, double m2) {
  if (std::isinf(m2)) return m1;
  if (std::isinf(m1)) return m2;
  return m1 * m2 / (m1 + m2);
}

// Duration of one undamped linear-spring contact: half a period, pi sqrt(m_eff / k).
inline double ContactDuration(double m_eff, double k) {
  return std::numbers::pi * std::sqrt(m_eff / k);
}

// Duration with viscous damping ratio zeta (< 1): pi / (omega_0 sqrt(1 - zeta^2)).
inline double DampedContactDuration(double m_eff, double k, double zeta) {
  return ContactDuration(m_eff, k) / std::sqrt(1.0 - zeta * zeta);
}

// Coefficient of restitution of a linear spring-dashpot with damping ratio zeta (ratio of
// critical, 0 <= zeta < 1): e = exp(-pi zeta / sqrt(1 - zeta^2)). Valid while the dashpot force
// is kept even when it makes the total force attractive (the textbook oscillator).
inline double RestitutionFromDampingRatio(double zeta) {
  return std::exp(-std::numbers::pi * zeta / std::sqrt(1.0 - zeta * zeta));
}

// Inverse of RestitutionFromDampingRatio: zeta = -ln e / sqrt(pi^2 + ln^2 e), for 0 < e <= 1.
inline double DampingRatioFromRestitution(double e) {
  const double l = std::log(e);
  return -l / std::sqrt(std::numbers::pi * std::numbers::pi + l * l);
}

// Restitution of a normal impact under PFC-style local damping alpha alone (no viscous damping):
// the force is reduced by alpha |F| while the body approaches and raised by it while it leaves,
// so the spring is stiffer in (1 + alpha) loading than in unloading (1 - alpha) and
// e = sqrt((1 - alpha) / (1 + alpha)).
inline double RestitutionFromLocalDamping(double alpha) {
  return std::sqrt((1.0 - alpha) / (1.0 + alpha));
}

// The stability limit of the explicit central-difference scheme for one spring: 2 / omega with
// omega = sqrt(k / m). Not the step bound the solver uses: Scene::CriticalTimeStep is DEM
// practice's sqrt(m / k) (RigidBodyStepBound), of which the step is a fraction.
inline double CentralDifferenceStabilityLimit(double mass, double stiffness) {
  return 2.0 * std::sqrt(mass / stiffness);
}

// How far a body's surface reaches from each of its axes (through the body origin), m: the
// largest distance from the axis of a sphere's centre plus its radius. A contact force on the
// body has at most this lever arm about that axis.
inline Eigen::Vector3d AxisReach(const std::vector<clump::Sphere>& spheres) {
  Eigen::Vector3d reach = Eigen::Vector3d::Zero();
  for (const clump::Sphere& s : spheres) {
    const Eigen::Vector3d c = s.center;
    reach.x() = std::max(reach.x(), std::hypot(c.y(), c.z()) + s.radius);
    reach.y() = std::max(reach.y(), std::hypot(c.x(), c.z()) + s.radius);
    reach.z() = std::max(reach.z(), std::hypot(c.x(), c.y()) + s.radius);
  }
  return reach;
}

// The step bound of a rigid body on one spring of stiffness k (DEM practice takes a fraction
// of it): sqrt(m / k) in translation and, about each principal axis i, sqrt(I_i / (k a_i^2))
// with a_i the body's reach from that axis (AxisReach): a spring at the contact point turns
// the body about axis i as a torsion spring of stiffness k a_i^2 at most. For a sphere,
// sqrt(0.4) sqrt(m / k) about every axis; for an elongated clump the axis of least inertia is
// also the one of least reach, so the bound is not the one of its bounding radius.
inline double RigidBodyStepBound(double mass,
                                 const Eigen::Vector3d& principal_inertia,
                                 const Eigen::Vector3d& axis_reach,
                                 double k) {
  double dt = std::sqrt(mass / k);
  for (int i = 0; i < 3; ++i) {
    dt = std::min(dt, std::sqrt(principal_inertia[i] / (k * axis_reach[i] * axis_reach[i])));
  }
  return dt;
}

}  // namespace pebbledem::solver
