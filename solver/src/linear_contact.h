#pragma once
// The linear spring contact with Coulomb friction (Cundall & Strack 1979, as in PFC's linear
// model), as one pure function of the contact's kinematics and its shear history.

#include <cmath>

#include <Eigen/Core>

namespace pebbledem::solver::internal {

struct LinearLaw {
  double kn = 0.0;        // N/m
  double ks = 0.0;        // N/m
  double friction = 0.0;  // Coulomb coefficient
  double normal_damping_ratio = 0.0;
  double shear_damping_ratio = 0.0;
};

struct ContactForce {
  Eigen::Vector3d force_on_a = Eigen::Vector3d::Zero();
  Eigen::Vector3d shear = Eigen::Vector3d::Zero();  // updated shear spring force on a
  double normal_elastic = 0.0;                      // kn * overlap, N
  double elastic_energy = 0.0;                      // in both springs after the step, J
  double dissipated_friction = 0.0;                 // by slip during the step, J
  double dissipated_viscous = 0.0;                  // by the dashpots during the step, J
};

// `normal` is the unit vector from a to b, `overlap` > 0, `v_rel` the velocity of a's material
// point at the contact relative to b's, `m_eff` the effective mass (for the dashpots), `dt` the
// step, `shear_old` the shear spring force on a from the previous step (any orientation: it is
// rotated onto the current contact plane, keeping its magnitude). Always inlined into the contact
// loop: GCC kept it a call, and its 80-byte result through memory, at 19 % of a clump bed's
// step (perf); inlined, the bearing bed's press took 3 to 5 % less time, the same bits.
[[gnu::always_inline]] inline ContactForce LinearContactForce(const LinearLaw& law,
                                                              const Eigen::Vector3d& normal,
                                                              double overlap,
                                                              const Eigen::Vector3d& v_rel,
                                                              double m_eff,
                                                              double dt,
                                                              const Eigen::Vector3d& shear_old) {
  ContactForce out;
  const double vn = v_rel.dot(normal);  // > 0 while approaching
  const Eigen::Vector3d vt = v_rel - vn * normal;

  // Normal: spring plus optional dashpot, c = 2 zeta sqrt(m k).
  out.normal_elastic = law.kn * overlap;
  double fn_viscous = 0.0;
  if (law.normal_damping_ratio > 0.0) {
    fn_viscous = 2.0 * law.normal_damping_ratio * std::sqrt(m_eff * law.kn) * vn;
  }
  Eigen::Vector3d force = -(out.normal_elastic + fn_viscous) * normal;

  // Shear: rotate the old spring force onto the current plane, keeping its magnitude.
  Eigen::Vector3d shear = shear_old;
  const double old_sq = shear_old.squaredNorm();
  if (old_sq > 0.0) {
    shear -= shear_old.dot(normal) * normal;
    const double new_sq = shear.squaredNorm();
    if (new_sq > 0.0) shear *= std::sqrt(old_sq / new_sq);
  }
  const Eigen::Vector3d rotated_old = shear;
  shear -= law.ks * dt * vt;

  // Coulomb limit on the elastic normal force. While sliding, the friction force does work on
  // the slip: the part of this step's tangential displacement that the spring did not take up,
  // du_slip = du - du_elastic with du_elastic = -(F_new - F_rotated_old) / ks.
  const double limit = law.friction * out.normal_elastic;
  const double trial_sq = shear.squaredNorm();
  bool sliding = false;
  if (trial_sq > limit * limit) {
    sliding = true;
    shear *= limit / std::sqrt(trial_sq);
    const Eigen::Vector3d du_slip = dt * vt + (shear - rotated_old) / law.ks;
    out.dissipated_friction = -shear.dot(du_slip);
  }
  out.shear = shear;
  force += shear;

  // Shear dashpot only while the contact sticks (a sliding contact is bounded by friction).
  double dissipated = fn_viscous * vn * dt;
  if (!sliding && law.shear_damping_ratio > 0.0) {
    const double cs = 2.0 * law.shear_damping_ratio * std::sqrt(m_eff * law.ks);
    force -= cs * vt;
    dissipated += cs * vt.squaredNorm() * dt;
  }
  out.dissipated_viscous = dissipated;
  out.force_on_a = force;
  out.elastic_energy = 0.5 * out.normal_elastic * overlap + shear.squaredNorm() / (2.0 * law.ks);
  return out;
}

}  // namespace pebbledem::solver::internal
