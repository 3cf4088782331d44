// The contact forces of the candidate pairs at the current positions, through the contact
// law's slot (contact_model.h).

#include <algorithm>

#include <omp.h>

#include "scene_impl.h"

namespace pebbledem::solver {

using Eigen::Vector3d;
using internal::ForEachChunk;
using internal::kPairChunk;
using internal::kScatterMaxShared;
using internal::WallGap;

// A pair that left contact: no force, and its shear spring forgotten.
void Scene::Impl::Separate(int k) {
  p_shear[k].setZero();
  p_out[k].force.setZero();
  p_out[k].norm = 0.0;
  p_overlap_fraction[k] = 0.0;
}

// The contact force of candidate pair k at the current positions.
void Scene::Impl::ContactPair(int k, ContactSums& sums) {
  const int a = p_a[k];
  const int b = p_b[k];
  const int ca = s_clump[a];
  const Vector3d& pa = s_pos[a];
  const double ra = s_radius[a];
  internal::ContactKinematics contact;
  contact.radius_a = ra;
  double r_min;
  const internal::ContactLaw* contact_law = &law;
  Vector3d v_b_at_point = Vector3d::Zero();
  int cb = -1;
  if (b >= 0) {
    const Vector3d d = s_pos[b] - pa;
    // Most candidates are apart: the square root only for those that may touch (the margin
    // leaves the exact test below to decide the pairs at contact).
    const double touch = ra + s_radius[b];
    if (d.squaredNorm() > touch * touch * (1.0 + 1e-9)) {
      if (p_overlap_fraction[k] != 0.0) Separate(k);
      return;
    }
    const double dist = d.norm();
    contact.overlap = ra + s_radius[b] - dist;
    if (contact.overlap <= 0.0) {
      if (p_overlap_fraction[k] != 0.0) Separate(k);
      return;
    }
    contact.normal = d / dist;
    cb = s_clump[b];
    contact.m_eff = c_mass[ca] * c_mass[cb] / (c_mass[ca] + c_mass[cb]);
    contact.radius_b = s_radius[b];
    r_min = std::min(ra, s_radius[b]);
  } else {
    const Wall& w = walls[static_cast<std::size_t>(-1 - b)];
    const WallGap gap = GapToWall(w, pa);
    contact.overlap = ra - gap.distance;
    if (contact.overlap <= 0.0) {
      if (p_overlap_fraction[k] != 0.0) Separate(k);
      return;
    }
    contact.normal = gap.normal;
    contact.m_eff = c_mass[ca];
    r_min = ra;
    contact_law = &w.law;
    v_b_at_point = w.velocity;
  }
  const Vector3d point = pa + (ra - 0.5 * contact.overlap) * contact.normal;
  const Vector3d v_a_at_point = c_vel[ca] + c_omega[ca].cross(point - c_pos[ca]);
  if (cb >= 0) v_b_at_point = c_vel[cb] + c_omega[cb].cross(point - c_pos[cb]);
  contact.v_rel = v_a_at_point - v_b_at_point;
  const internal::ContactForce f = internal::EvaluateContact(*contact_law, contact, dt, p_shear[k]);
  p_shear[k] = f.shear;
  p_out[k].force = f.force_on_a;
  p_out[k].norm = f.force_on_a.norm();
  p_out[k].point = point;
  if (scatter) {
    c_force[ca] += f.force_on_a;
    c_torque[ca] += (point - c_pos[ca]).cross(f.force_on_a);
    c_force_norm_sum[ca] += p_out[k].norm;
    if (cb >= 0) {
      const Vector3d on_b = -f.force_on_a;
      c_force[cb] += on_b;
      c_torque[cb] += (point - c_pos[cb]).cross(on_b);
    }
  }
  const double fraction = contact.overlap / r_min;
  p_overlap_fraction[k] = fraction;
  sums.max_overlap = std::max(sums.max_overlap, fraction);
  sums.elastic += f.elastic_energy;
  sums.friction += f.dissipated_friction;
  sums.viscous += f.dissipated_viscous;
  ++sums.active;
}

// Contact forces at the current positions. Pairs go in fixed chunks and the chunks' sums are
// added in chunk order, so the totals are the same bits for any thread count. (A dynamic
// schedule of the chunks measured no faster: each thread loses the cache affinity between the
// pairs it computes and the clumps it then moves.)
void Scene::Impl::ComputeContacts() {
  const int np = static_cast<int>(p_a.size());
  // The scatter saves the gather, but runs on one thread: with threads to share the pairs it
  // pays only for a small list (a settled 442-clump bed's 1,970 pairs took 65 % of its step
  // on one thread where the shared loop took 38 %). On one thread it is always the cheaper: the
  // gather read each pair's result a second time, and a clump's pairs as sphere b lie anywhere
  // in the list (the random bed of single spheres, 1 thread: 2.22e6 sphere-steps/s against
  // 1.76e6, medians of five runs of each build, interleaved).
  scatter = omp_get_max_threads() == 1 || np <= kScatterMaxShared;
  if (scatter) {
    const std::size_t nc = c_pos.size();
    c_force.resize(nc);
    c_torque.assign(nc, Vector3d::Zero());
    c_force_norm_sum.assign(nc, 0.0);
    for (std::size_t c = 0; c < nc; ++c) c_force[c] = c_mass[c] * options.gravity_m_s2;
  }
  ForEachChunk(np, kPairChunk, !scatter, contact_sums, [this](int k, ContactSums& sums) {
    ContactPair(k, sums);
  });
  ContactSums total;
  for (const ContactSums& part : contact_sums) {
    total.elastic += part.elastic;
    total.friction += part.friction;
    total.viscous += part.viscous;
    total.max_overlap = std::max(total.max_overlap, part.max_overlap);
    total.active += part.active;
  }
  energy.elastic = total.elastic;
  energy.dissipated_friction += total.friction;
  energy.dissipated_viscous += total.viscous;
  stats.active_contacts = total.active;
  stats.max_overlap_fraction = total.max_overlap;
}

std::vector<ContactRecord> Scene::Contacts() const {
  const Impl& m = *impl_;
  std::vector<ContactRecord> out;
  for (std::size_t k = 0; k < m.p_a.size(); ++k) {
    if (m.p_overlap_fraction[k] <= 0.0) continue;
    ContactRecord r;
    r.clump_a = m.s_clump[m.p_a[k]];
    r.clump_b = m.p_b[k] >= 0 ? m.s_clump[m.p_b[k]] : m.p_b[k];
    r.point = m.p_out[k].point;
    r.normal = (r.point - m.s_pos[m.p_a[k]]).normalized();
    r.force_on_a = m.p_out[k].force;
    r.normal_force = -m.p_out[k].force.dot(r.normal);
    r.tangential_force = (m.p_out[k].force + r.normal_force * r.normal).norm();
    r.overlap_fraction = m.p_overlap_fraction[k];
    out.push_back(r);
  }
  return out;
}

}  // namespace pebbledem::solver
