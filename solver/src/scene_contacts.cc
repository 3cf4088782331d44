// The contact forces of the candidate pairs at the current positions, through the contact
// law's slot (contact_model.h).

#include <algorithm>
#include <limits>

#include <omp.h>

#include "pebbledem/core/check.h"
#include "scene_impl.h"

namespace pebbledem::solver {

using Eigen::Vector3d;
using internal::kClumpChunk;
using internal::kParallelMin;
using internal::WallGap;

// The threads' shares of the step's work, after each rebuild (and when the number of threads
// changes): contiguous runs of clump chunks, cut where each share holds about as much work (its
// clumps, their listed spheres and the pairs it computes), and the clumps with a pair in another
// share, whose sums their motion gathers. How the work is cut does not change a bit of the
// results, only who does it.
void Scene::Impl::PartitionWork() {
  const int nc = static_cast<int>(c_pos.size());
  const int np = static_cast<int>(p_a.size());
  const int chunks = (nc + kClumpChunk - 1) / kClumpChunk;
  const int work = static_cast<int>(listed_spheres.size()) + 2 * np + nc;
  share_max_threads = omp_get_max_threads();
  share_threads = std::max(1, work > kParallelMin ? std::min(share_max_threads, chunks) : 1);
  share_chunk.assign(static_cast<std::size_t>(share_threads) + 1, chunks);
  share_chunk[0] = 0;
  share_pair.assign(static_cast<std::size_t>(share_threads) + 1, np);
  share_pair[0] = 0;
  c_gathers.clear();  // on one thread, no clump gathers
  gather_begin.clear();
  gather_pairs.clear();
  if (share_threads == 1) return;
  c_gathers.assign(static_cast<std::size_t>(nc), 0);
  PEBBLEDEM_CHECK(np <= std::numeric_limits<int>::max() / 2, "PartitionWork: too many pairs");
  const auto clump_chunk = [&](int sphere) {
    return static_cast<std::size_t>(s_clump[static_cast<std::size_t>(sphere)] / kClumpChunk);
  };
  // Each chunk's work: a clump's step costs about as much as 25 of its pairs' (its rotation and
  // sums), a listed sphere's placing about one.
  std::vector<double> chunk_work(static_cast<std::size_t>(chunks), 0.0);
  for (int c = 0; c < nc; ++c) {
    chunk_work[static_cast<std::size_t>(c / kClumpChunk)] +=
        25.0 + (clump_listed_begin[static_cast<std::size_t>(c) + 1] -
                clump_listed_begin[static_cast<std::size_t>(c)]);
  }
  for (int k = 0; k < np; ++k) chunk_work[clump_chunk(p_a[k])] += 1.0;
  double total = 0.0;
  for (double w : chunk_work) total += w;
  double done = 0.0;
  int share = 1;
  for (int chunk = 0; chunk + 1 < chunks && share < share_threads; ++chunk) {
    done += chunk_work[static_cast<std::size_t>(chunk)];
    // The chunk that crosses a share's end goes with it, and every share gets a chunk.
    if (done >= total * share / share_threads || chunks - (chunk + 1) <= share_threads - share) {
      share_chunk[static_cast<std::size_t>(share++)] = chunk + 1;
    }
  }
  std::vector<int> share_of_chunk(static_cast<std::size_t>(chunks));
  for (int t = 0; t < share_threads; ++t) {
    for (int chunk = share_chunk[static_cast<std::size_t>(t)];
         chunk < share_chunk[static_cast<std::size_t>(t) + 1];
         ++chunk) {
      share_of_chunk[static_cast<std::size_t>(chunk)] = t;
    }
  }
  // Each share's pairs: those of its clumps as sphere a's, a run of the list sorted by sphere a.
  int first = 0;
  for (int t = 1; t < share_threads; ++t) {
    const int first_clump = share_chunk[static_cast<std::size_t>(t)] * kClumpChunk;
    while (first < np && s_clump[p_a[first]] < first_clump) ++first;
    share_pair[static_cast<std::size_t>(t)] = first;
  }
  // The clumps with a pair across two shares, and their pairs in pair order (CSR).
  for (int k = 0; k < np; ++k) {
    if (p_b[k] < 0) continue;
    if (share_of_chunk[clump_chunk(p_a[k])] != share_of_chunk[clump_chunk(p_b[k])]) {
      c_gathers[static_cast<std::size_t>(s_clump[p_a[k]])] = 1;
      c_gathers[static_cast<std::size_t>(s_clump[p_b[k]])] = 1;
    }
  }
  // Calls visit(clump, 2 k + (clump is b's)) for each gathering clump of each pair, in order.
  const auto for_each_gathered = [&](auto&& visit) {
    for (int k = 0; k < np; ++k) {
      const int ca = s_clump[p_a[k]];
      if (c_gathers[static_cast<std::size_t>(ca)]) visit(ca, 2 * k);
      if (p_b[k] < 0) continue;
      const int cb = s_clump[p_b[k]];
      if (c_gathers[static_cast<std::size_t>(cb)]) visit(cb, 2 * k + 1);
    }
  };
  gather_begin.assign(static_cast<std::size_t>(nc) + 1, 0);
  for_each_gathered([&](int c, int) { ++gather_begin[static_cast<std::size_t>(c) + 1]; });
  for (int c = 0; c < nc; ++c) {
    gather_begin[static_cast<std::size_t>(c) + 1] += gather_begin[static_cast<std::size_t>(c)];
  }
  gather_pairs.assign(static_cast<std::size_t>(gather_begin.back()), 0);
  std::vector<int> fill(gather_begin.begin(), gather_begin.end() - 1);
  for_each_gathered([&](int c, int entry) {
    gather_pairs[static_cast<std::size_t>(fill[static_cast<std::size_t>(c)]++)] = entry;
  });
}

// A pair that left contact: no force, and its shear spring forgotten.
void Scene::Impl::Separate(int k) {
  p_shear[k].setZero();
  p_out[k].force.setZero();
  p_overlap_fraction[k] = 0.0;
}

// The contact force of candidate pair k at the current positions, added to its clumps but those
// whose sums are gathered (kMayGather: there are some).
template <bool kMayGather>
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
  p_out[k].point = point;
  if (!kMayGather || !c_gathers[static_cast<std::size_t>(ca)]) {
    c_force[ca] += f.force_on_a;
    c_torque[ca] += (point - c_pos[ca]).cross(f.force_on_a);
    c_force_norm_sum[ca] += f.force_on_a.norm();
  }
  if (cb >= 0 && (!kMayGather || !c_gathers[static_cast<std::size_t>(cb)])) {
    const Vector3d on_b = -f.force_on_a;
    c_force[cb] += on_b;
    c_torque[cb] += (point - c_pos[cb]).cross(on_b);
  }
  const double fraction = contact.overlap / r_min;
  p_overlap_fraction[k] = fraction;
  sums.max_overlap = std::max(sums.max_overlap, fraction);
  sums.elastic += f.elastic_energy;
  sums.friction += f.dissipated_friction;
  sums.viscous += f.dissipated_viscous;
  ++sums.active;
}

// One share's pairs, in pair order. Its clumps' sums start from gravity; each pair's energies
// go to the partial sums of its sphere a's chunk (the pairs are sorted by sphere a, and the
// spheres by clump, so the chunks come in order), which only this share writes.
void Scene::Impl::ComputeShare(int share) {
  const std::size_t t = static_cast<std::size_t>(share);
  const int c_begin = share_chunk[t] * kClumpChunk;
  const int c_end = std::min(static_cast<int>(c_pos.size()), share_chunk[t + 1] * kClumpChunk);
  for (int c = c_begin; c < c_end; ++c) {
    c_force[c] = c_mass[c] * options.gravity_m_s2;
    c_torque[c].setZero();
    c_force_norm_sum[c] = 0.0;
  }
  ContactSums sums;
  int chunk = -1;
  const bool may_gather = share_threads > 1;
  constexpr int kSphereAhead = 16, kClumpAhead = 8;
  const int end = share_pair[t + 1];
  for (int k = share_pair[t]; k < end; ++k) {
    const int chunk_k = s_clump[p_a[k]] / kClumpChunk;
    PEBBLEDEM_DCHECK(chunk_k >= chunk, "the candidate pairs are sorted by sphere a");
    if (chunk_k != chunk) {
      if (chunk >= 0) contact_sums[static_cast<std::size_t>(chunk)] = sums;
      chunk = chunk_k;
      sums = ContactSums{};
    }
    // Sphere b of a pair lies anywhere in the list's order: the pair kSphereAhead ahead has its
    // sphere fetched towards the cache, the one kClumpAhead ahead (its sphere there by now) its
    // clump. No result depends on it.
    if (k + kSphereAhead < end && p_b[k + kSphereAhead] >= 0) {
      const int b = p_b[k + kSphereAhead];
      __builtin_prefetch(&s_pos[b]);
      __builtin_prefetch(&s_radius[b]);
      __builtin_prefetch(&s_clump[b]);
    }
    if (k + kClumpAhead < end && p_b[k + kClumpAhead] >= 0) {
      const int cb = s_clump[p_b[k + kClumpAhead]];
      __builtin_prefetch(&c_vel[cb]);
      __builtin_prefetch(&c_omega[cb]);
      __builtin_prefetch(&c_pos[cb]);
      __builtin_prefetch(&c_mass[cb]);
      __builtin_prefetch(&c_force[cb], 1);  // 1: to be written
      __builtin_prefetch(&c_torque[cb], 1);
    }
    if (may_gather) {
      ContactPair<true>(k, sums);
    } else {
      ContactPair<false>(k, sums);
    }
  }
  if (chunk >= 0) contact_sums[static_cast<std::size_t>(chunk)] = sums;
}

// Contact forces at the current positions, each share on a thread of its own (PartitionWork).
// The sums' order does not depend on the shares, so the results are the same bits for any
// number of threads. (The pairs as one list cut among the threads, every clump then gathering
// its pairs' forces, took about half of a settled clump bed's step in that gather: a clump's
// pairs as sphere b lie anywhere in the list.)
void Scene::Impl::ComputeContacts() {
  const std::size_t nc = c_pos.size();
  c_force.resize(nc);
  c_torque.resize(nc);
  c_force_norm_sum.resize(nc);
  contact_sums.assign((nc + kClumpChunk - 1) / kClumpChunk, ContactSums{});
  if (share_max_threads != omp_get_max_threads()) PartitionWork();
  RunShares(
      [this](int t) { ComputeShare(t); }, stats.seconds_contacts_busy, stats.seconds_contacts_held);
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
