// The Verlet list of candidate contacts: sphere placement, the skin, rebuilds through the
// neighbour grid, and the shear history carried from one list to the next.

#include <algorithm>
#include <utility>

#include <omp.h>

#include "scene_impl.h"

namespace pebbledem::solver {

using Eigen::Vector3d;
using internal::kFastSkinOfReach;
using internal::kParallelMin;
using internal::kSkinSteps;

// Every sphere's position and every clump's angular velocity from the clump state (after any
// change to it that did not come from Integrate, and before a build).
void Scene::Impl::UpdateSpherePositions() {
  const int n = static_cast<int>(c_pos.size());
  const bool built = c_pos_at_build.size() == c_pos.size() && c_half_skin.size() == c_pos.size();
  const bool parallel = static_cast<int>(s_pos.size()) > kParallelMin;
  double used = 0.0;
#pragma omp parallel for schedule(static) if (parallel) reduction(max : used)
  for (int c = 0; c < n; ++c) {
    PlaceSpheres(c, false);
    c_omega[c] = Omega(c, c_ang_mom[c]);
    if (built) used = std::max(used, DisplacementBound(c) / c_half_skin[c]);
  }
  max_skin_used = used;
  if (!built) needs_rebuild = true;
  positions_current = true;
}

bool Scene::Impl::RebuildDue() const {
  if (needs_rebuild || max_skin_used > 1.0) return true;
  for (const Wall& w : walls) {
    if (w.moved_since_build.norm() > w.half_skin) return true;
  }
  return false;
}

// Each clump's and wall's share of the skin for the next list: what about kSkinSteps steps need
// at the rate it moved since the last build, from a twentieth of the largest pair skin
// (`skin_fraction` of the smallest radius) to half of it, and a fast clump up to
// kFastSkinOfReach of its own bounding radius. A clump or wall not seen at the last build
// takes half the largest. The pairs in contact, their forces and their order do not depend on
// the shares, only the cost. With one skin for all, chosen by the fastest clump, a rain rebuilt
// the whole bed every 20 steps for the few clumps still falling through it, and gave the bed
// at rest their skin; a settled bed under a slow plate rebuilt every 1,900 steps with the
// largest skin and carried six candidate pairs for each contact.
void Scene::Impl::ChooseSkins() {
  const double largest = options.skin_fraction * MinSphereRadius();
  const double lo = 0.05 * largest, hi = 0.5 * largest;
  const int nc = static_cast<int>(c_pos.size());
  const bool measured = steps_at_build >= 0 && steps > steps_at_build;
  const double interval = measured ? static_cast<double>(steps - steps_at_build) : 1.0;
  const int known =
      measured
          ? static_cast<int>(std::min({c_pos_at_build.size(), c_q_at_build.size(), c_pos.size()}))
          : 0;
  c_half_skin.resize(static_cast<std::size_t>(nc));
  for (int c = 0; c < nc; ++c) {
    if (c >= known) {
      c_half_skin[c] = hi;
      continue;
    }
    const double reach =
        c_scale[c] * templates[static_cast<std::size_t>(c_template[c])].bounding_radius;
    const double wanted = kSkinSteps * DisplacementBound(c) / interval;
    c_half_skin[c] = std::clamp(wanted, lo, std::max(hi, kFastSkinOfReach * reach));
  }
  for (Wall& w : walls) {
    w.half_skin =
        measured ? std::clamp(kSkinSteps * w.moved_since_build.norm() / interval, lo, hi) : hi;
  }
}

// The clump and sphere arrays grow by doubling as clumps are added one by one (AddClump), so a
// bed of 70,000 spheres held room for 131,072: 200 bytes a sphere of its 1,054. Once the scene
// is built (clumps come in batches, a rain's or a bed's, and a rebuild follows each) the room
// beyond a quarter more is given back; a later batch grows them again.
void Scene::Impl::ReleaseSpareCapacity() {
  const auto trim = [](auto& v) {
    if (v.capacity() > v.size() + v.size() / 4 + 64) v.shrink_to_fit();
  };
  trim(c_template);
  trim(c_scale);
  trim(c_mass);
  trim(c_inv_mass);
  trim(c_inertia);
  trim(c_pos);
  trim(c_vel);
  trim(c_ang_mom);
  trim(c_q);
  trim(c_omega);
  trim(c_sphere_begin);
  trim(c_isotropic);
  trim(c_inv_inertia0);
  trim(c_point);
  trim(s_pos);
  trim(s_radius);
  trim(s_clump);
}

void Scene::Impl::RebuildNeighbors() {
  ReleaseSpareCapacity();
  const int n = static_cast<int>(s_pos.size());
  const int nc = static_cast<int>(c_pos.size());
  ChooseSkins();
  // Every sphere, listed or not.
#pragma omp parallel for schedule(static) if (n > kParallelMin)
  for (int c = 0; c < nc; ++c) PlaceSpheres(c, false);

  std::vector<int> new_a, new_b;
  std::vector<int> sphere_begin(c_sphere_begin);
  sphere_begin.push_back(n);
  // Each clump's bounding radius from its template: the farthest sphere surface, computed from
  // the placed spheres, differs from it by round-off only (and cost a square root a sphere,
  // serially: most of a rebuild in the rain, perf), so 1e-9 of it more is a bound.
  std::vector<double> reach(static_cast<std::size_t>(nc));
  for (int c = 0; c < nc; ++c) {
    reach[static_cast<std::size_t>(c)] =
        (1.0 + 1e-9) * c_scale[c] *
        templates[static_cast<std::size_t>(c_template[c])].bounding_radius;
  }
  grid.CandidatePairs({c_pos, sphere_begin, s_pos, s_radius, reach, c_half_skin}, new_a, new_b);
  // Wall candidates, before the sphere pairs of the same sphere in (a, b) order: walls have
  // negative b = -1 - wall, so each sphere's walls go from the last wall to the first (b
  // ascending), the order the shear-history merge below relies on.
  // (Each sphere's walls tested in parallel, gathered in order.)
  const std::size_t nw = walls.size();
  std::vector<char> near_wall(static_cast<std::size_t>(n) * nw);
#pragma omp parallel for schedule(static) if (n > kParallelMin)
  for (int i = 0; i < n; ++i) {
    const double near = s_radius[i] + c_half_skin[static_cast<std::size_t>(s_clump[i])];
    for (std::size_t w = 0; w < nw; ++w) {
      near_wall[static_cast<std::size_t>(i) * nw + w] =
          GapToWall(walls[w], s_pos[i]).distance < near + walls[w].half_skin;
    }
  }
  std::vector<std::pair<int, int>> wall_candidates;
  for (int i = 0; i < n; ++i) {
    for (std::size_t w = nw; w-- > 0;) {
      if (near_wall[static_cast<std::size_t>(i) * nw + w]) {
        wall_candidates.emplace_back(i, -1 - static_cast<int>(w));
      }
    }
  }
  // Merge sphere pairs (sorted by a, then b) with wall candidates (sorted by a, then b).
  std::vector<int> a, b;
  a.reserve(new_a.size() + wall_candidates.size());
  b.reserve(a.capacity());
  std::size_t i = 0, j = 0;
  while (i < new_a.size() || j < wall_candidates.size()) {
    const bool take_wall =
        j < wall_candidates.size() &&
        (i >= new_a.size() || wall_candidates[j].first < new_a[i] ||
         (wall_candidates[j].first == new_a[i] && wall_candidates[j].second < new_b[i]));
    if (take_wall) {
      a.push_back(wall_candidates[j].first);
      b.push_back(wall_candidates[j].second);
      ++j;
    } else {
      a.push_back(new_a[i]);
      b.push_back(new_b[i]);
      ++i;
    }
  }

  // Carry the shear history over by a merge walk of the old and new sorted lists.
  // The overlap fraction goes with it: non-zero marks a pair in contact at the last step, whose
  // spring must be reset if it has separated.
  std::vector<Vector3d> shear(a.size(), Vector3d::Zero());
  std::vector<double> overlap(a.size(), 0.0);
  std::size_t o = 0;
  for (std::size_t k = 0; k < a.size() && o < p_a.size(); ++k) {
    while (o < p_a.size() && (p_a[o] < a[k] || (p_a[o] == a[k] && p_b[o] < b[k]))) ++o;
    if (o < p_a.size() && p_a[o] == a[k] && p_b[o] == b[k]) {
      shear[k] = p_shear[o];
      overlap[k] = p_overlap_fraction[o];
    }
  }
  p_a = std::move(a);
  p_b = std::move(b);
  p_shear = std::move(shear);
  p_overlap_fraction = std::move(overlap);
  p_out.assign(p_a.size(), internal::PairResult{});

  wall_pairs.clear();
  for (std::size_t k = 0; k < p_a.size(); ++k) {
    if (p_b[k] < 0) wall_pairs.push_back(static_cast<int>(k));
  }

  // Each clump's spheres in the list (in sphere order), and where each clump is now.
  std::vector<char> listed(static_cast<std::size_t>(n), 0);
  for (std::size_t k = 0; k < p_a.size(); ++k) {
    listed[static_cast<std::size_t>(p_a[k])] = 1;
    if (p_b[k] >= 0) listed[static_cast<std::size_t>(p_b[k])] = 1;
  }
  clump_listed_begin.assign(static_cast<std::size_t>(nc) + 1, 0);
  listed_spheres.clear();
  // Sized once, not grown by doubling (the list's spheres are most of a settled bed's).
  listed_spheres.reserve(static_cast<std::size_t>(std::count(listed.begin(), listed.end(), 1)));
  for (int c = 0; c < nc; ++c) {
    for (int sp = sphere_begin[c]; sp < sphere_begin[c + 1]; ++sp) {
      if (listed[static_cast<std::size_t>(sp)]) listed_spheres.push_back(sp);
    }
    clump_listed_begin[static_cast<std::size_t>(c) + 1] = static_cast<int>(listed_spheres.size());
  }
  c_pos_at_build = c_pos;
  c_q_at_build = c_q;
  steps_at_build = steps;
  max_skin_used = 0.0;
  for (Wall& w : walls) w.moved_since_build.setZero();
  PartitionWork();
  needs_rebuild = false;
  ++stats.neighbor_rebuilds;
  stats.candidate_pairs = static_cast<std::int64_t>(p_a.size());
}

}  // namespace pebbledem::solver
