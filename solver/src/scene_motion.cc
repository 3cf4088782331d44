// Motion: from each clump's force and moment (summed by the contact loop in pair order), PFC
// local damping, leapfrog translation and free-body rotation; the critical time step.

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "pebbledem/solver/contact_law.h"
#include "rigid_rotation.h"
#include "scene_impl.h"

namespace pebbledem::solver {

using Eigen::Vector3d;
using internal::kClumpChunk;
using internal::Sign;

// Clump c over one step: takes its sums, applies local damping, advances
// velocity and position (leapfrog) and orientation (free-body splitting), places its spheres.
void Scene::Impl::MoveClump(
    int c, double alpha, const Vector3d& g, bool track_sphere_orientation, MotionSums& sums) {
  // Its sums, added by the contact loop in pair order, or gathered here in the same order (a
  // clump with a pair in another thread's share). Each contact's magnitude once, by the clump of
  // its sphere a: summed in clump order, so the mean contact force does not depend on the
  // neighbour list's history.
  Vector3d force = c_force[c];
  Vector3d torque = c_torque[c];
  double contact_force = c_force_norm_sum[c];
  if (!c_gathers.empty() && c_gathers[static_cast<std::size_t>(c)]) {
    GatherSums(c, force, torque, contact_force);
  }
  sums.contact_force += contact_force;
  sums.unbalanced += force.norm();
  // PFC local damping, component by component, against the half-step velocity.
  const Vector3d& v_old = c_vel[c];
  const Vector3d& omega_old = c_omega[c];
  Vector3d damp_f = Vector3d::Zero(), damp_t = Vector3d::Zero();
  if (alpha > 0.0) {
    for (int i = 0; i < 3; ++i) {
      damp_f[i] = -alpha * std::abs(force[i]) * Sign(v_old[i]);
      damp_t[i] = -alpha * std::abs(torque[i]) * Sign(omega_old[i]);
    }
  }
  const Vector3d v_new = v_old + dt * c_inv_mass[c] * (force + damp_f);
  const Vector3d l_old = c_ang_mom[c];
  const Vector3d l_new = l_old + dt * (torque + damp_t);
  const Vector3d v_mid = 0.5 * (v_old + v_new);
  const Vector3d l_mid = 0.5 * (l_old + l_new);
  const Vector3d omega_mid = Omega(c, l_mid);
  sums.damping -= (damp_f.dot(v_mid) + damp_t.dot(omega_mid)) * dt;
  sums.kin_t += 0.5 * c_mass[c] * v_mid.squaredNorm();
  sums.kin_r += 0.5 * l_mid.dot(omega_mid);
  sums.potential -= c_mass[c] * g.dot(c_pos[c]);

  c_vel[c] = v_new;
  c_ang_mom[c] = l_new;
  c_pos[c] += dt * v_new;
  if (c_isotropic[c]) {
    c_omega[c] = l_new * c_inv_inertia0[c];
    if (!c_point[c] || track_sphere_orientation) internal::RotateIsotropic(c_q[c], c_omega[c], dt);
  } else {
    internal::RotateFreeBody(c_q[c], l_new, c_inertia[c], dt);
    c_omega[c] = Omega(c, l_new);
  }
  PlaceSpheres(c, true);
  sums.max_skin_used = std::max(sums.max_skin_used, DisplacementBound(c) / c_half_skin[c]);
  sums.max_speed = std::max(sums.max_speed, v_new.squaredNorm());
  if (!c_pos[c].allFinite() || !v_new.allFinite() || !l_new.allFinite()) ++sums.bad;
}

// Adds clump c's pairs' results to its sums (gravity alone: the contact loop added none), in pair
// order, as the contact loop adds them: each pair in contact, + for its sphere a, - for its b.
void Scene::Impl::GatherSums(int c,
                             Vector3d& force,
                             Vector3d& torque,
                             double& contact_force) const {
  for (int e = gather_begin[static_cast<std::size_t>(c)];
       e < gather_begin[static_cast<std::size_t>(c) + 1];
       ++e) {
    const int entry = gather_pairs[static_cast<std::size_t>(e)];
    const std::size_t k = static_cast<std::size_t>(entry >> 1);
    if (p_overlap_fraction[k] == 0.0) continue;
    if (entry & 1) {
      const Vector3d on_b = -p_out[k].force;
      force += on_b;
      torque += (p_out[k].point - c_pos[c]).cross(on_b);
    } else {
      force += p_out[k].force;
      torque += (p_out[k].point - c_pos[c]).cross(p_out[k].force);
      contact_force += p_out[k].force.norm();
    }
  }
}

// Every clump over one step, each share of the contact loop moving its own clumps
// (PartitionWork) in chunks summed in order (as ComputeContacts), then the walls.
void Scene::Impl::Integrate() {
  const int nc = static_cast<int>(c_pos.size());
  const bool track_sphere_orientation = options.track_sphere_orientation;
  const double alpha = options.local_damping;
  const Vector3d g = options.gravity_m_s2;
  motion_sums.assign(static_cast<std::size_t>((nc + kClumpChunk - 1) / kClumpChunk), MotionSums{});
  RunShares(
      [&](int t) {
        const std::size_t share = static_cast<std::size_t>(t);
        for (int chunk = share_chunk[share]; chunk < share_chunk[share + 1]; ++chunk) {
          MotionSums sums;  // summed locally and stored once: neighbouring chunks share a line
          const int end = std::min(nc, (chunk + 1) * kClumpChunk);
          for (int c = chunk * kClumpChunk; c < end; ++c) {
            MoveClump(c, alpha, g, track_sphere_orientation, sums);
          }
          motion_sums[static_cast<std::size_t>(chunk)] = sums;
        }
      },
      stats.seconds_motion_busy,
      stats.seconds_motion_held);
  MotionSums total;
  for (const MotionSums& part : motion_sums) {
    total.kin_t += part.kin_t;
    total.kin_r += part.kin_r;
    total.potential += part.potential;
    total.damping += part.damping;
    total.max_skin_used = std::max(total.max_skin_used, part.max_skin_used);
    total.max_speed = std::max(total.max_speed, part.max_speed);
    total.bad += part.bad;
    total.unbalanced += part.unbalanced;
    total.contact_force += part.contact_force;
  }
  stats.mean_unbalanced_force_N = nc > 0 ? total.unbalanced / nc : 0.0;
  stats.mean_contact_force_N =
      stats.active_contacts > 0 ? total.contact_force / stats.active_contacts : 0.0;
  energy.kinetic_translational = total.kin_t;
  energy.kinetic_rotational = total.kin_r;
  energy.gravitational = total.potential;
  energy.dissipated_local_damping += total.damping;
  max_skin_used = total.max_skin_used;
  max_speed_sq = total.max_speed;
  non_finite = total.bad > 0;
  for (Wall& w : walls) {
    energy.work_by_walls -= w.load.force.dot(w.velocity) * dt;
    const Vector3d move = dt * w.velocity;
    w.point += move;
    w.moved_since_build += move;
  }
}

double Scene::CriticalTimeStep() const {
  const Impl& m = *impl_;
  if (m.c_pos.empty()) throw Error("CriticalTimeStep: the scene holds no clump");
  const double k = m.MaxStiffness();
  double dt = std::numeric_limits<double>::infinity();
  for (std::size_t c = 0; c < m.c_pos.size(); ++c) {
    const Vector3d reach =
        m.c_scale[c] * m.templates[static_cast<std::size_t>(m.c_template[c])].axis_reach;
    dt = std::min(dt, RigidBodyStepBound(m.c_mass[c], m.c_inertia[c], reach, k));
  }
  return dt;
}

double Scene::time_step() const {
  return impl_->dt;
}

void Scene::SetTimeStep(double dt_s) {
  const double critical = CriticalTimeStep();
  if (!(dt_s > 0.0) || dt_s > critical) {
    throw Error::BadValue("solver",
                          "time_step_s",
                          fmt::format("{:.6g}", dt_s),
                          fmt::format("a step in (0, {:.6g}] s, the critical step of this scene "
                                      "(smallest clump, stiffest contact)",
                                      critical));
  }
  impl_->dt = dt_s;
}

}  // namespace pebbledem::solver
