#include "pebbledem/solver/scene.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <numeric>
#include <ostream>
#include <type_traits>

#include <fmt/format.h>
#include <omp.h>

#include "linear_contact.h"
#include "neighbor_grid.h"
#include "pebbledem/core/atomic_file.h"
#include "pebbledem/core/check.h"
#include "pebbledem/solver/contact_law.h"
#include "rigid_rotation.h"

namespace pebbledem::solver {

using Eigen::Quaterniond;
using Eigen::Vector3d;

void ContactProperties::Validate(std::string_view where) const {
  auto bad = [&](std::string_view field, double value, std::string_view expected) {
    throw Error::BadValue(where, field, fmt::format("{}", value), expected);
  };
  if (!(kn_N_per_m > 0.0) || !std::isfinite(kn_N_per_m))
    bad("kn_N_per_m", kn_N_per_m, "a number > 0");
  if (!(ks_N_per_m > 0.0) || !std::isfinite(ks_N_per_m))
    bad("ks_N_per_m", ks_N_per_m, "a number > 0");
  if (!(friction >= 0.0) || !std::isfinite(friction)) bad("friction", friction, "a number >= 0");
  if (!(normal_damping_ratio >= 0.0 && normal_damping_ratio < 1.0)) {
    bad("normal_damping_ratio", normal_damping_ratio, "a number in [0, 1)");
  }
  if (!(shear_damping_ratio >= 0.0 && shear_damping_ratio < 1.0)) {
    bad("shear_damping_ratio", shear_damping_ratio, "a number in [0, 1)");
  }
}

void SceneOptions::Validate() const {
  const std::string_view where = "solver options";
  auto bad = [&](std::string_view field, double value, std::string_view expected) {
    throw Error::BadValue(where, field, fmt::format("{}", value), expected);
  };
  if (!gravity_m_s2.allFinite()) bad("gravity_m_s2", gravity_m_s2.norm(), "finite components");
  if (!(density_kg_m3 > 0.0)) bad("density_kg_m3", density_kg_m3, "a number > 0");
  contact.Validate("solver options: contact");
  if (!(local_damping >= 0.0 && local_damping < 1.0)) {
    bad("local_damping", local_damping, "a number in [0, 1)");
  }
  if (!(time_step_s >= 0.0)) bad("time_step_s", time_step_s, "0 (automatic) or a number > 0");
  if (!(time_step_fraction > 0.0 && time_step_fraction <= 1.0)) {
    bad("time_step_fraction", time_step_fraction, "a number in (0, 1]");
  }
  if (!(skin_fraction > 0.0 && skin_fraction <= 2.0)) {
    bad("skin_fraction", skin_fraction, "a number in (0, 2]");
  }
  if (!(max_speed_m_s > 0.0)) bad("max_speed_m_s", max_speed_m_s, "a number > 0");
  if (!(max_overlap_fraction > 0.0 && max_overlap_fraction <= 1.0)) {
    bad("max_overlap_fraction", max_overlap_fraction, "a number in (0, 1]");
  }
  if (safety_snapshot_interval < 1) {
    bad("safety_snapshot_interval", safety_snapshot_interval, "an integer >= 1");
  }
}

namespace {

struct Template {
  std::string id;  // the clump template's id, for the files a person reads
  int sphere_begin = 0;
  int sphere_count = 0;
  double volume_m3 = 0.0;
  Vector3d inertia_over_density = Vector3d::Zero();
  double bounding_radius = 0.0;
  double max_offset = 0.0;  // the farthest sphere centre from the clump's position, scale 1
  Vector3d axis_reach = Vector3d::Zero();  // AxisReach at scale 1, for the step bound
};

// The farthest sphere centre from the clump's position (Template::max_offset).
double MaxCentreOffset(const std::vector<clump::Sphere>& spheres) {
  double r = 0.0;
  for (const clump::Sphere& sp : spheres) r = std::max(r, sp.center.norm());
  return r;
}

enum class WallKind { kPlane, kBox };

struct Wall {
  WallKind kind = WallKind::kPlane;
  Vector3d point = Vector3d::Zero();    // a point of the plane, or the box centre
  Vector3d normal = Vector3d::UnitZ();  // plane only
  Vector3d half = Vector3d::Zero();     // box only
  Vector3d velocity = Vector3d::Zero();
  Vector3d moved_since_build = Vector3d::Zero();
  internal::LinearLaw law;
  WallLoad load;
};

// Closest approach of a sphere centre `p` to a wall: unit normal from the sphere towards the
// wall and the gap (distance from centre to wall surface, negative when the centre is beyond it).
struct WallGap {
  Vector3d normal;
  double distance;
};

WallGap GapToWall(const Wall& w, const Vector3d& p) {
  if (w.kind == WallKind::kPlane) {
    return {-w.normal, (p - w.point).dot(w.normal)};
  }
  const Vector3d lo = w.point - w.half;
  const Vector3d hi = w.point + w.half;
  const Vector3d q = p.cwiseMax(lo).cwiseMin(hi);
  const Vector3d d = q - p;
  const double dist = d.norm();
  if (dist > 0.0) return {d / dist, dist};
  // Centre inside the box: leave through the nearest face.
  const Vector3d rel = p - w.point;
  int axis = 0;
  double depth = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    const double dk = w.half[k] - std::abs(rel[k]);
    if (dk < depth) {
      depth = dk;
      axis = k;
    }
  }
  Vector3d n = Vector3d::Zero();
  n[axis] = rel[axis] >= 0.0 ? -1.0 : 1.0;
  return {n, -depth};
}

internal::LinearLaw LawOf(const ContactProperties& c) {
  return {c.kn_N_per_m, c.ks_N_per_m, c.friction, c.normal_damping_ratio, c.shear_damping_ratio};
}

// -1, 0 or 1, without a branch: velocity signs are random, and a mispredicted branch per
// component cost more than the rest of the damping (perf, bench/solver_bench).
double Sign(double x) {
  return static_cast<double>(static_cast<int>(x > 0.0) - static_cast<int>(x < 0.0));
}

// Removes the elements whose `gone` flag is set, keeping the order of the others.
template <typename T>
void EraseMarked(std::vector<T>& v, const std::vector<char>& gone) {
  std::size_t out = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!gone[i]) v[out++] = std::move(v[i]);
  }
  v.resize(out);
}

// Below this many items of work (spheres, pairs, a clump's contacts) a loop runs on one thread:
// starting a parallel region costs more than the work of a small scene.
constexpr int kParallelMin = 2048;
// Items per chunk of the parallel loops over pairs and over clumps. A chunk is the unit the
// threads share, so a scene needs several per thread: with 1024 clumps a chunk, a bed of 474
// clumps moved on one thread while the other waited (a third of a two-thread run's time was
// libgomp's spin, perf). A clump's step costs about 25 pairs' (its rotation, gather, spheres).
constexpr int kPairChunk = 128;
constexpr int kClumpChunk = 16;
// The most pairs the contact loop scatters on one thread when there are threads to share them.
constexpr int kScatterMaxShared = 512;
// Steps the Verlet skin is chosen to last (NextSkin).
constexpr double kSkinSteps = 50.0;

// Calls item(i, sums) for every i in [0, n), in fixed chunks of `chunk` items shared among the
// threads where `parallel`, each chunk summing into its own Sums; `partial` gets the chunk sums
// in chunk order, so a total added from it is the same bits for any thread count.
template <typename Sums, typename Item>
void ForEachChunk(int n, int chunk, bool parallel, std::vector<Sums>& partial, Item&& item) {
  const int chunks = (n + chunk - 1) / chunk;
  partial.assign(static_cast<std::size_t>(chunks), Sums{});
#pragma omp parallel for schedule(static) if (parallel && chunks > 1)
  for (int c = 0; c < chunks; ++c) {
    Sums sums;  // summed locally and stored once: neighbouring chunks share cache lines
    const int end = std::min(n, (c + 1) * chunk);
    for (int i = c * chunk; i < end; ++i) item(i, sums);
    partial[static_cast<std::size_t>(c)] = sums;
  }
}

}  // namespace

struct Scene::Impl {
  SceneOptions options;
  internal::LinearLaw law;
  double dt = 0.0;
  double time = 0.0;
  std::int64_t steps = 0;

  // Templates, stored once.
  std::vector<Template> templates;
  std::vector<Vector3d> template_offset;  // body frame, m
  std::vector<double> template_radius;

  // Clumps (structure of arrays). Velocities and angular momenta are at the half step.
  std::vector<int> c_template;
  std::vector<double> c_scale, c_mass, c_inv_mass;
  std::vector<Vector3d> c_inertia;  // principal, body frame
  std::vector<Vector3d> c_pos, c_vel, c_ang_mom;
  std::vector<Quaterniond> c_q;
  std::vector<Vector3d> c_omega;  // at the current time, from the angular momentum
  std::vector<int> c_sphere_begin;
  // Equal principal moments (a sphere, or any clump with a spherical inertia): omega = L / I
  // and the free rotation is one turn about L, without the quaternion round trips.
  std::vector<char> c_isotropic;
  std::vector<double> c_inv_inertia0;  // 1 / I for isotropic clumps
  std::vector<char> c_point;           // one sphere at the centroid: sphere position = clump

  // Spheres: world positions are a scratch buffer. Each step places only the spheres in the
  // Verlet list (the others touch nothing until the next build); a build places them all.
  std::vector<Vector3d> s_pos;
  std::vector<double> s_radius;
  std::vector<int> s_clump;

  std::vector<Wall> walls;

  // Verlet list of candidate contacts: a is a sphere, b a sphere (>= 0) or a wall (-1 - index).
  std::vector<int> p_a, p_b;
  std::vector<Vector3d> p_shear;                         // history: shear spring force on a
  std::vector<Vector3d> p_force, p_point;                // this step: force on a, contact point
  std::vector<double> p_force_norm;                      // this step: |force|, 0 if not in contact
  std::vector<double> p_overlap_fraction;                // this step, 0 if not in contact
  std::vector<int> clump_contact_begin, clump_contacts;  // CSR: 2 * pair + (clump is b)
  std::vector<int> wall_pairs;                           // pairs whose b is a wall
  // A small scene's contact loop runs on one thread and adds each force to its clumps as it
  // goes, in pair order: the same sums, in the same order, as the per-clump gather of a large
  // scene's parallel loop, without visiting the candidates that are not in contact.
  bool scatter = false;
  std::vector<Vector3d> c_force, c_torque;  // this step's, on each clump (scatter only)
  std::vector<double> c_force_norm_sum;     // of its contacts as sphere a (scatter only)
  std::vector<int> clump_listed_begin, listed_spheres;  // CSR: each clump's spheres in the list
  std::vector<Vector3d> c_pos_at_build;                 // each clump at the last build
  std::vector<Quaterniond> c_q_at_build;
  bool needs_rebuild = true;
  bool positions_current = false;  // s_pos (every sphere) and c_omega match the clump state
  double max_displacement = 0.0;   // a bound on any sphere's since the last build, m
  double max_speed_sq = 0.0;       // of any clump after the last step
  bool non_finite = false;         // a clump's state became NaN or infinite
  double skin = 0.0;
  std::int64_t steps_at_build = -1;  // the step count at the last build (-1: none yet)
  internal::NeighborGrid grid;

  // Energy bookkeeping, and the per-chunk partial sums of the last step.
  EnergyReport energy;
  StepStatistics stats;

  // The last good state (clump kinematics, walls, time) for InstabilityError.
  struct Snapshot {
    std::vector<Vector3d> pos, vel, ang_mom;
    std::vector<Quaterniond> q;
    std::vector<Vector3d> wall_point;
    double time = 0.0;
    std::int64_t steps = -1;
  } snapshot;

  // Adds a wall with its own contact law (the clumps' if none is given); returns its index.
  int AddWall(Wall w, const std::optional<ContactProperties>& contact) {
    const ContactProperties props = contact.value_or(options.contact);
    props.Validate("wall contact");
    w.law = LawOf(props);
    walls.push_back(w);
    needs_rebuild = true;
    return static_cast<int>(walls.size()) - 1;
  }

  double MinSphereRadius() const {
    double r = std::numeric_limits<double>::infinity();
    for (double x : s_radius) r = std::min(r, x);
    return r;
  }

  double MaxStiffness() const {
    double k = std::max(law.kn, law.ks);
    for (const Wall& w : walls) k = std::max({k, w.law.kn, w.law.ks});
    return k;
  }

  Vector3d Omega(int c, const Vector3d& angular_momentum) const {
    if (c_isotropic[c]) return angular_momentum * c_inv_inertia0[c];
    return internal::AngularVelocity(c_q[c], angular_momentum, c_inertia[c]);
  }

  // A bound on how far any sphere of clump c has moved since the last build: its position's
  // move plus the chord 2 rho sin(theta / 2) of the turn theta since then at the farthest sphere
  // centre rho (sin(theta / 2) is the vector part of the turn's unit quaternion).
  double DisplacementBound(int c) const {
    const double moved = (c_pos[c] - c_pos_at_build[c]).norm();
    if (c_point[c]) return moved;
    const double rho = c_scale[c] * templates[static_cast<std::size_t>(c_template[c])].max_offset;
    return moved + 2.0 * rho * (c_q[c] * c_q_at_build[c].conjugate()).vec().norm();
  }

  // World positions of clump c's spheres: every one, or only those in the Verlet list.
  void PlaceSpheres(int c, bool listed_only) {
    const int begin = c_sphere_begin[c];
    if (c_point[c]) {
      s_pos[begin] = c_pos[c];
      return;
    }
    const Template& t = templates[static_cast<std::size_t>(c_template[c])];
    const Eigen::Matrix3d rot = c_q[c].toRotationMatrix();
    const auto place = [&](int k) {
      s_pos[begin + k] = c_pos[c] + rot * (c_scale[c] * template_offset[t.sphere_begin + k]);
    };
    if (listed_only) {
      for (int e = clump_listed_begin[c]; e < clump_listed_begin[c + 1]; ++e) {
        place(listed_spheres[e] - begin);
      }
    } else {
      for (int k = 0; k < t.sphere_count; ++k) place(k);
    }
  }

  // Every sphere's position and every clump's angular velocity from the clump state (after any
  // change to it that did not come from Integrate, and before a build).
  void UpdateSpherePositions() {
    const int n = static_cast<int>(c_pos.size());
    const bool built = c_pos_at_build.size() == c_pos.size();
    const bool parallel = static_cast<int>(s_pos.size()) > kParallelMin;
    double max_d = 0.0;
#pragma omp parallel for schedule(static) if (parallel) reduction(max : max_d)
    for (int c = 0; c < n; ++c) {
      PlaceSpheres(c, false);
      c_omega[c] = Omega(c, c_ang_mom[c]);
      if (built) max_d = std::max(max_d, DisplacementBound(c));
    }
    max_displacement = max_d;
    if (!built) needs_rebuild = true;
    positions_current = true;
  }

  bool RebuildDue() const {
    if (needs_rebuild) return true;
    double max_wall = 0.0;
    for (const Wall& w : walls) max_wall = std::max(max_wall, w.moved_since_build.norm());
    return max_displacement + max_wall > 0.5 * skin;
  }

  // The skin for the next list: wide enough for about kSkinSteps steps at the rate the spheres
  // and walls moved since the last build, between a tenth of the largest skin
  // (`skin_fraction` of the smallest radius) and the largest. The pairs in contact, their
  // forces and their order do not depend on it, only the cost: a settled bed under a slow
  // plate rebuilt every 1,900 steps with the largest skin and carried six candidate pairs for
  // each contact; a falling batch needs the largest.
  double NextSkin() const {
    const double largest = options.skin_fraction * MinSphereRadius();
    if (steps_at_build < 0 || steps <= steps_at_build) return skin > 0.0 ? skin : largest;
    double max_wall = 0.0;
    for (const Wall& w : walls) max_wall = std::max(max_wall, w.moved_since_build.norm());
    const double rate = (max_displacement + max_wall) / static_cast<double>(steps - steps_at_build);
    return std::clamp(2.0 * kSkinSteps * rate, 0.1 * largest, largest);
  }

  void RebuildNeighbors() {
    const int n = static_cast<int>(s_pos.size());
    const int nc = static_cast<int>(c_pos.size());
    skin = NextSkin();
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
    grid.CandidatePairs({c_pos, sphere_begin, s_pos, s_radius, reach}, skin, new_a, new_b);
    // Wall candidates, before the sphere pairs of the same sphere in (a, b) order: walls have
    // negative b = -1 - wall, so each sphere's walls go from the last wall to the first (b
    // ascending), the order the shear-history merge below relies on.
    // (Each sphere's walls tested in parallel, gathered in order.)
    const std::size_t nw = walls.size();
    std::vector<char> near_wall(static_cast<std::size_t>(n) * nw);
#pragma omp parallel for schedule(static) if (n > kParallelMin)
    for (int i = 0; i < n; ++i) {
      for (std::size_t w = 0; w < nw; ++w) {
        near_wall[static_cast<std::size_t>(i) * nw + w] =
            GapToWall(walls[w], s_pos[i]).distance < s_radius[i] + skin;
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
    p_force.assign(p_a.size(), Vector3d::Zero());
    p_force_norm.assign(p_a.size(), 0.0);
    p_point.assign(p_a.size(), Vector3d::Zero());

    // Per-clump contact lists (CSR), in pair order, so each clump sums in a fixed order.
    clump_contact_begin.assign(static_cast<std::size_t>(nc) + 1, 0);
    wall_pairs.clear();
    for (std::size_t k = 0; k < p_a.size(); ++k) {
      ++clump_contact_begin[static_cast<std::size_t>(s_clump[p_a[k]]) + 1];
      if (p_b[k] >= 0) {
        ++clump_contact_begin[static_cast<std::size_t>(s_clump[p_b[k]]) + 1];
      } else {
        wall_pairs.push_back(static_cast<int>(k));
      }
    }
    std::partial_sum(
        clump_contact_begin.begin(), clump_contact_begin.end(), clump_contact_begin.begin());
    clump_contacts.assign(static_cast<std::size_t>(clump_contact_begin.back()), 0);
    std::vector<int> fill(clump_contact_begin.begin(), clump_contact_begin.end() - 1);
    for (std::size_t k = 0; k < p_a.size(); ++k) {
      clump_contacts[static_cast<std::size_t>(fill[static_cast<std::size_t>(s_clump[p_a[k]])]++)] =
          2 * static_cast<int>(k);
      if (p_b[k] >= 0) {
        clump_contacts[static_cast<std::size_t>(
            fill[static_cast<std::size_t>(s_clump[p_b[k]])]++)] = 2 * static_cast<int>(k) + 1;
      }
    }

    // Each clump's spheres in the list (in sphere order), and where each clump is now.
    std::vector<char> listed(static_cast<std::size_t>(n), 0);
    for (std::size_t k = 0; k < p_a.size(); ++k) {
      listed[static_cast<std::size_t>(p_a[k])] = 1;
      if (p_b[k] >= 0) listed[static_cast<std::size_t>(p_b[k])] = 1;
    }
    clump_listed_begin.assign(static_cast<std::size_t>(nc) + 1, 0);
    listed_spheres.clear();
    for (int c = 0; c < nc; ++c) {
      for (int sp = sphere_begin[c]; sp < sphere_begin[c + 1]; ++sp) {
        if (listed[static_cast<std::size_t>(sp)]) listed_spheres.push_back(sp);
      }
      clump_listed_begin[static_cast<std::size_t>(c) + 1] = static_cast<int>(listed_spheres.size());
    }
    c_pos_at_build = c_pos;
    c_q_at_build = c_q;
    steps_at_build = steps;
    max_displacement = 0.0;
    for (Wall& w : walls) w.moved_since_build.setZero();
    needs_rebuild = false;
    ++stats.neighbor_rebuilds;
    stats.candidate_pairs = static_cast<std::int64_t>(p_a.size());
  }

  // A pair that left contact: no force, and its shear spring forgotten.
  void Separate(int k) {
    p_shear[k].setZero();
    p_force[k].setZero();
    p_force_norm[k] = 0.0;
    p_overlap_fraction[k] = 0.0;
  }

  // Contact forces at the current positions; returns the step's elastic energy and adds the
  // step's friction and viscous dissipation to the bookkeeping.
  struct ContactSums {
    double elastic = 0.0, friction = 0.0, viscous = 0.0, max_overlap = 0.0;
    int active = 0;
  };
  std::vector<ContactSums> contact_sums;

  // The contact force of candidate pair k at the current positions.
  void ContactPair(int k, ContactSums& sums) {
    const int a = p_a[k];
    const int b = p_b[k];
    const int ca = s_clump[a];
    const Vector3d& pa = s_pos[a];
    const double ra = s_radius[a];
    Vector3d normal;
    double overlap;
    double m_eff;
    double r_min;
    const internal::LinearLaw* contact_law = &law;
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
      overlap = ra + s_radius[b] - dist;
      if (overlap <= 0.0) {
        if (p_overlap_fraction[k] != 0.0) Separate(k);
        return;
      }
      normal = d / dist;
      cb = s_clump[b];
      m_eff = c_mass[ca] * c_mass[cb] / (c_mass[ca] + c_mass[cb]);
      r_min = std::min(ra, s_radius[b]);
    } else {
      const Wall& w = walls[static_cast<std::size_t>(-1 - b)];
      const WallGap gap = GapToWall(w, pa);
      overlap = ra - gap.distance;
      if (overlap <= 0.0) {
        if (p_overlap_fraction[k] != 0.0) Separate(k);
        return;
      }
      normal = gap.normal;
      m_eff = c_mass[ca];
      r_min = ra;
      contact_law = &w.law;
      v_b_at_point = w.velocity;
    }
    const Vector3d point = pa + (ra - 0.5 * overlap) * normal;
    const Vector3d v_a_at_point = c_vel[ca] + c_omega[ca].cross(point - c_pos[ca]);
    if (cb >= 0) v_b_at_point = c_vel[cb] + c_omega[cb].cross(point - c_pos[cb]);
    const internal::ContactForce f = internal::LinearContactForce(
        *contact_law, normal, overlap, v_a_at_point - v_b_at_point, m_eff, dt, p_shear[k]);
    p_shear[k] = f.shear;
    p_force[k] = f.force_on_a;
    p_force_norm[k] = f.force_on_a.norm();
    p_point[k] = point;
    if (scatter) {
      c_force[ca] += f.force_on_a;
      c_torque[ca] += (point - c_pos[ca]).cross(f.force_on_a);
      c_force_norm_sum[ca] += p_force_norm[k];
      if (cb >= 0) {
        const Vector3d on_b = -f.force_on_a;
        c_force[cb] += on_b;
        c_torque[cb] += (point - c_pos[cb]).cross(on_b);
      }
    }
    const double fraction = overlap / r_min;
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
  void ComputeContacts() {
    const int np = static_cast<int>(p_a.size());
    // The scatter saves the gather, but runs on one thread: with threads to share the pairs it
    // pays only for a small list (a settled 442-clump bed's 1,970 pairs took 65 % of its step
    // on one thread where the shared loop took 38 %).
    scatter = np <= (omp_get_max_threads() > 1 ? kScatterMaxShared : kParallelMin);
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

  void AccumulateWallLoads() {
    for (Wall& w : walls) w.load = WallLoad{};
    for (int k : wall_pairs) {
      if (p_overlap_fraction[static_cast<std::size_t>(k)] <= 0.0) continue;
      Wall& w = walls[static_cast<std::size_t>(-1 - p_b[static_cast<std::size_t>(k)])];
      const Vector3d on_wall = -p_force[static_cast<std::size_t>(k)];
      w.load.force += on_wall;
      w.load.moment += (p_point[static_cast<std::size_t>(k)] - w.point).cross(on_wall);
      ++w.load.contacts;
    }
  }

  // Sums forces per clump, applies gravity and local damping, and advances velocities and
  // positions (leapfrog); orientation by the free-body splitting.
  // Sums forces per clump, applies gravity and local damping, advances velocities and positions
  // (leapfrog) and orientations (free-body splitting), then places the spheres for the next step.
  struct MotionSums {
    double kin_t = 0.0, kin_r = 0.0, potential = 0.0, damping = 0.0;
    double max_disp = 0.0, max_speed = 0.0, unbalanced = 0.0, contact_force = 0.0;
    int bad = 0;
  };
  std::vector<MotionSums> motion_sums;

  // Clump c over one step: sums its contacts, applies gravity and local damping, advances
  // velocity and position (leapfrog) and orientation (free-body splitting), places its spheres.
  void MoveClump(
      int c, double alpha, const Vector3d& g, bool track_sphere_orientation, MotionSums& sums) {
    Vector3d force, torque;
    // Each contact's magnitude once, by the clump of its sphere a: summed in clump order, so
    // the mean contact force does not depend on the neighbour list's history.
    double contact_force = 0.0;
    if (scatter) {
      force = c_force[c];
      torque = c_torque[c];
      contact_force = c_force_norm_sum[c];
    } else {
      force = c_mass[c] * g;
      torque = Vector3d::Zero();
      for (int e = clump_contact_begin[static_cast<std::size_t>(c)];
           e < clump_contact_begin[static_cast<std::size_t>(c) + 1];
           ++e) {
        const int entry = clump_contacts[static_cast<std::size_t>(e)];
        const std::size_t k = static_cast<std::size_t>(entry >> 1);
        // Most listed pairs are not in contact (85 % on a settled bed): their force is zero and
        // adds nothing, so the one load of its magnitude skips them (a well-predicted branch).
        const double magnitude = p_force_norm[k];
        if (magnitude == 0.0) continue;
        // +1 for the pair's sphere a, -1 for its sphere b (no branch: that pattern is random).
        const Vector3d f = static_cast<double>(1 - 2 * (entry & 1)) * p_force[k];
        contact_force += static_cast<double>(1 - (entry & 1)) * magnitude;
        force += f;
        torque += (p_point[k] - c_pos[c]).cross(f);
      }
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
      if (!c_point[c] || track_sphere_orientation)
        internal::RotateIsotropic(c_q[c], c_omega[c], dt);
    } else {
      internal::RotateFreeBody(c_q[c], l_new, c_inertia[c], dt);
      c_omega[c] = Omega(c, l_new);
    }
    PlaceSpheres(c, true);
    sums.max_disp = std::max(sums.max_disp, DisplacementBound(c));
    sums.max_speed = std::max(sums.max_speed, v_new.squaredNorm());
    if (!c_pos[c].allFinite() || !v_new.allFinite() || !l_new.allFinite()) ++sums.bad;
  }

  // Every clump over one step, in fixed chunks summed in order (as ComputeContacts), then the
  // walls.
  void Integrate() {
    const int nc = static_cast<int>(c_pos.size());
    const bool track_sphere_orientation = options.track_sphere_orientation;
    const double alpha = options.local_damping;
    const Vector3d g = options.gravity_m_s2;
    // A step's work on the clumps: their listed spheres and their contact entries (shared
    // among threads only from two chunks of clumps on).
    const int work = static_cast<int>(listed_spheres.size() + clump_contacts.size()) + nc;
    ForEachChunk(nc, kClumpChunk, work > kParallelMin, motion_sums, [&](int c, MotionSums& sums) {
      MoveClump(c, alpha, g, track_sphere_orientation, sums);
    });
    MotionSums total;
    for (const MotionSums& part : motion_sums) {
      total.kin_t += part.kin_t;
      total.kin_r += part.kin_r;
      total.potential += part.potential;
      total.damping += part.damping;
      total.max_disp = std::max(total.max_disp, part.max_disp);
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
    max_displacement = total.max_disp;
    max_speed_sq = total.max_speed;
    non_finite = total.bad > 0;
    for (Wall& w : walls) {
      energy.work_by_walls -= w.load.force.dot(w.velocity) * dt;
      const Vector3d move = dt * w.velocity;
      w.point += move;
      w.moved_since_build += move;
    }
  }

  void TakeSnapshot() {
    snapshot.pos = c_pos;
    snapshot.vel = c_vel;
    snapshot.ang_mom = c_ang_mom;
    snapshot.q = c_q;
    snapshot.wall_point.clear();
    for (const Wall& w : walls) snapshot.wall_point.push_back(w.point);
    snapshot.time = time;
    snapshot.steps = steps;
  }

  [[noreturn]] void Fail(const std::string& what) {
    const std::int64_t bad_step = steps;
    if (snapshot.steps >= 0) {
      c_pos = snapshot.pos;
      c_vel = snapshot.vel;
      c_ang_mom = snapshot.ang_mom;
      c_q = snapshot.q;
      for (std::size_t w = 0; w < walls.size(); ++w) walls[w].point = snapshot.wall_point[w];
      time = snapshot.time;
      steps = snapshot.steps;
      needs_rebuild = true;
      p_a.clear();
      p_b.clear();
      p_shear.clear();
      p_overlap_fraction.clear();
      UpdateSpherePositions();
    }
    throw InstabilityError(fmt::format("unstable at step {} (t = {:.6g} s): {}; the scene is back "
                                       "at step {}, the last good state",
                                       bad_step,
                                       time,
                                       what,
                                       steps),
                           steps);
  }

  // Checks the state after a step; throws InstabilityError naming the clump and the cause.
  void CheckSafety() {
    if (stats.max_overlap_fraction > options.max_overlap_fraction) {
      for (std::size_t k = 0; k < p_a.size(); ++k) {
        if (p_overlap_fraction[k] > options.max_overlap_fraction) {
          const std::string other = p_b[k] >= 0 ? fmt::format("clump {}", s_clump[p_b[k]])
                                                : fmt::format("wall {}", -1 - p_b[k]);
          Fail(fmt::format(
              "clump {} and {} overlap by {:.0f}% of the smaller radius (limit {:.0f}%); "
              "likely cause: clumps inserted overlapping, a stiffness too low for the "
              "load, or a time step too large",
              s_clump[p_a[k]],
              other,
              100.0 * p_overlap_fraction[k],
              100.0 * options.max_overlap_fraction));
        }
      }
    }
    if (!non_finite && max_speed_sq <= options.max_speed_m_s * options.max_speed_m_s) return;
    const int nc = static_cast<int>(c_pos.size());
    for (int c = 0; c < nc; ++c) {
      if (!c_pos[c].allFinite() || !c_vel[c].allFinite() || !c_ang_mom[c].allFinite()) {
        Fail(
            fmt::format("clump {} has a non-finite position or velocity; likely cause: a time "
                        "step too large for the stiffness",
                        c));
      }
      const double speed = c_vel[c].norm();
      if (speed > options.max_speed_m_s) {
        Fail(
            fmt::format("clump {} moves at {:.3g} m/s, above max_speed_m_s = {:.3g}; likely "
                        "cause: a time step too large for the stiffness, or clumps inserted "
                        "overlapping",
                        c,
                        speed,
                        options.max_speed_m_s));
      }
    }
  }
};

Scene::Scene(const SceneOptions& options) : impl_(std::make_unique<Impl>()) {
  options.Validate();
  impl_->options = options;
  impl_->law = LawOf(options.contact);
}
Scene::~Scene() = default;
Scene::Scene(Scene&&) noexcept = default;
Scene& Scene::operator=(Scene&&) noexcept = default;

const SceneOptions& Scene::options() const {
  return impl_->options;
}

int Scene::AddTemplate(const clump::ClumpTemplate& t) {
  const std::string where = fmt::format("clump template '{}'", t.id);
  if (t.spheres.empty())
    throw Error::BadField(where, "spheres", "empty: expected at least one sphere");
  if (!(t.volume_m3 > 0.0)) {
    throw Error::BadValue(where, "volume_m3", fmt::format("{}", t.volume_m3), "a number > 0");
  }
  if (!(t.inertia_over_density_m5.minCoeff() > 0.0)) {
    throw Error::BadField(where, "inertia_over_density_m5", "expected three numbers > 0");
  }
  Template tt;
  tt.sphere_begin = static_cast<int>(impl_->template_offset.size());
  tt.sphere_count = static_cast<int>(t.spheres.size());
  tt.volume_m3 = t.volume_m3;
  tt.inertia_over_density = t.inertia_over_density_m5;
  tt.id = t.id;
  tt.bounding_radius = t.BoundingRadius();
  tt.axis_reach = AxisReach(t.spheres);
  tt.max_offset = MaxCentreOffset(t.spheres);
  for (const clump::Sphere& s : t.spheres) {
    if (!(s.radius > 0.0)) throw Error::BadField(where, "spheres", "expected radii > 0");
    impl_->template_offset.push_back(s.center);
    impl_->template_radius.push_back(s.radius);
  }
  impl_->templates.push_back(tt);
  return static_cast<int>(impl_->templates.size()) - 1;
}

int Scene::AddClump(const ClumpInit& init) {
  Impl& m = *impl_;
  if (init.template_index < 0 || init.template_index >= static_cast<int>(m.templates.size())) {
    throw Error(fmt::format("AddClump: template_index = {}: expected an index in [0, {})",
                            init.template_index,
                            m.templates.size()));
  }
  if (!(init.scale > 0.0)) {
    throw Error(fmt::format("AddClump: scale = {}: expected a number > 0", init.scale));
  }
  const Template& t = m.templates[static_cast<std::size_t>(init.template_index)];
  const double s = init.scale;
  const double mass = m.options.density_kg_m3 * t.volume_m3 * s * s * s;
  const Vector3d inertia = m.options.density_kg_m3 * t.inertia_over_density * std::pow(s, 5);
  const int c = static_cast<int>(m.c_pos.size());
  m.c_template.push_back(init.template_index);
  m.c_scale.push_back(s);
  m.c_mass.push_back(mass);
  m.c_inv_mass.push_back(1.0 / mass);
  m.c_inertia.push_back(inertia);
  m.c_isotropic.push_back(std::abs(inertia[0] - inertia[1]) <= 1e-12 * inertia[0] &&
                          std::abs(inertia[0] - inertia[2]) <= 1e-12 * inertia[0]);
  m.c_inv_inertia0.push_back(1.0 / inertia[0]);
  m.c_point.push_back(t.sphere_count == 1 && m.template_offset[t.sphere_begin].isZero());
  m.c_pos.push_back(init.position);
  m.c_vel.push_back(init.velocity);
  const Quaterniond q = init.orientation.normalized();
  m.c_q.push_back(q);
  m.c_ang_mom.push_back(internal::AngularMomentum(q, init.angular_velocity, inertia));
  m.c_omega.push_back(init.angular_velocity);
  m.c_sphere_begin.push_back(static_cast<int>(m.s_radius.size()));
  const Eigen::Matrix3d rot = q.toRotationMatrix();
  for (int k = 0; k < t.sphere_count; ++k) {
    m.s_pos.push_back(init.position + rot * (s * m.template_offset[t.sphere_begin + k]));
    m.s_radius.push_back(s * m.template_radius[t.sphere_begin + k]);
    m.s_clump.push_back(c);
  }
  m.needs_rebuild = true;
  m.positions_current = false;
  return c;
}

void Scene::RemoveClumps(const std::vector<int>& clump_indices) {
  Impl& m = *impl_;
  const int nc = static_cast<int>(m.c_pos.size());
  std::vector<char> clump_gone(static_cast<std::size_t>(nc), 0);
  for (int c : clump_indices) {
    PEBBLEDEM_CHECK(c >= 0 && c < nc, "RemoveClumps: index out of range");
    clump_gone[static_cast<std::size_t>(c)] = 1;
  }
  // The spheres go with their clumps; survivors are renumbered in order (-1: removed).
  std::vector<char> sphere_gone(m.s_radius.size(), 0);
  std::vector<int> sphere_map(m.s_radius.size(), -1);
  int next_sphere = 0;
  for (std::size_t i = 0; i < m.s_radius.size(); ++i) {
    sphere_gone[i] = clump_gone[static_cast<std::size_t>(m.s_clump[i])];
    if (!sphere_gone[i]) sphere_map[i] = next_sphere++;
  }
  EraseMarked(m.c_template, clump_gone);
  EraseMarked(m.c_scale, clump_gone);
  EraseMarked(m.c_mass, clump_gone);
  EraseMarked(m.c_inv_mass, clump_gone);
  EraseMarked(m.c_inertia, clump_gone);
  EraseMarked(m.c_isotropic, clump_gone);
  EraseMarked(m.c_inv_inertia0, clump_gone);
  EraseMarked(m.c_point, clump_gone);
  EraseMarked(m.c_pos, clump_gone);
  EraseMarked(m.c_vel, clump_gone);
  EraseMarked(m.c_ang_mom, clump_gone);
  EraseMarked(m.c_q, clump_gone);
  EraseMarked(m.c_omega, clump_gone);
  EraseMarked(m.s_pos, sphere_gone);
  EraseMarked(m.s_radius, sphere_gone);
  m.c_sphere_begin.clear();
  m.s_clump.clear();
  for (std::size_t c = 0; c < m.c_pos.size(); ++c) {
    m.c_sphere_begin.push_back(static_cast<int>(m.s_clump.size()));
    const int count = m.templates[static_cast<std::size_t>(m.c_template[c])].sphere_count;
    m.s_clump.insert(m.s_clump.end(), static_cast<std::size_t>(count), static_cast<int>(c));
  }

  // Keep the contact history of the survivors (the renumbering keeps the list's order).
  std::vector<char> pair_gone(m.p_a.size(), 0);
  for (std::size_t k = 0; k < m.p_a.size(); ++k) {
    const int a = m.p_a[k], b = m.p_b[k];
    pair_gone[k] = sphere_gone[static_cast<std::size_t>(a)] ||
                   (b >= 0 && sphere_gone[static_cast<std::size_t>(b)]);
    m.p_a[k] = sphere_map[static_cast<std::size_t>(a)];
    if (b >= 0) m.p_b[k] = sphere_map[static_cast<std::size_t>(b)];
  }
  EraseMarked(m.p_a, pair_gone);
  EraseMarked(m.p_b, pair_gone);
  EraseMarked(m.p_shear, pair_gone);
  EraseMarked(m.p_overlap_fraction, pair_gone);
  m.needs_rebuild = true;
  m.positions_current = false;
  m.snapshot.steps = -1;
}

void Scene::RemoveWall(int wall) {
  Impl& m = *impl_;
  PEBBLEDEM_CHECK(wall >= 0 && wall < num_walls(), "RemoveWall: no such wall");
  m.walls.erase(m.walls.begin() + wall);
  // Contacts with that wall go; the later walls' indices move down by one (b = -1 - index, so
  // their b rises by one), which keeps the list's (a, b) order.
  const int gone = -1 - wall;
  std::vector<char> pair_gone(m.p_a.size(), 0);
  for (std::size_t k = 0; k < m.p_a.size(); ++k) {
    int& b = m.p_b[k];
    if (b == gone) {
      pair_gone[k] = 1;
    } else if (b < gone) {
      ++b;
    }
  }
  EraseMarked(m.p_a, pair_gone);
  EraseMarked(m.p_b, pair_gone);
  EraseMarked(m.p_shear, pair_gone);
  if (m.p_force.size() == pair_gone.size()) {  // this step's forces, for Contacts() until then
    EraseMarked(m.p_force, pair_gone);
    EraseMarked(m.p_force_norm, pair_gone);
    EraseMarked(m.p_point, pair_gone);
  }
  EraseMarked(m.p_overlap_fraction, pair_gone);
  m.needs_rebuild = true;
  m.snapshot.steps = -1;
}

int Scene::AddPlane(const Vector3d& point,
                    const Vector3d& normal,
                    const std::optional<ContactProperties>& contact) {
  if (!(normal.norm() > 0.0) || !normal.allFinite() || !point.allFinite()) {
    throw Error("AddPlane: normal: expected a finite non-zero vector");
  }
  Wall w;
  w.kind = WallKind::kPlane;
  w.point = point;
  w.normal = normal.normalized();
  return impl_->AddWall(w, contact);
}

int Scene::AddBox(const Vector3d& center,
                  const Vector3d& half_extents,
                  const std::optional<ContactProperties>& contact) {
  if (!(half_extents.minCoeff() > 0.0) || !center.allFinite()) {
    throw Error("AddBox: half_extents: expected three numbers > 0");
  }
  Wall w;
  w.kind = WallKind::kBox;
  w.point = center;
  w.half = half_extents;
  return impl_->AddWall(w, contact);
}

void Scene::SetWallVelocity(int wall, const Vector3d& velocity) {
  PEBBLEDEM_CHECK(wall >= 0 && wall < num_walls(), "SetWallVelocity: no such wall");
  impl_->walls[static_cast<std::size_t>(wall)].velocity = velocity;
}

Vector3d Scene::wall_position(int wall) const {
  PEBBLEDEM_CHECK(wall >= 0 && wall < num_walls(), "wall_position: no such wall");
  return impl_->walls[static_cast<std::size_t>(wall)].point;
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

void Scene::Step(int n) {
  Impl& m = *impl_;
  if (m.c_pos.empty()) return;
  if (m.dt <= 0.0) {
    if (m.options.time_step_s > 0.0) {
      SetTimeStep(m.options.time_step_s);
    } else {
      m.dt = m.options.time_step_fraction * CriticalTimeStep();
    }
  }
  try {
    StepUnchecked(n);
  } catch (const InstabilityError& e) {
    if (m.options.failure_state_path.empty()) throw;
    WriteState(m.options.failure_state_path);
    throw InstabilityError(
        std::string(e.what()) + ", written to " + m.options.failure_state_path.string(),
        e.good_step());
  }
}

void Scene::StepUnchecked(int n) {
  Impl& m = *impl_;
  for (int i = 0; i < n; ++i) {
    if (m.snapshot.steps < 0 || m.steps - m.snapshot.steps >= m.options.safety_snapshot_interval) {
      m.TakeSnapshot();
    }
    const double t0 = omp_get_wtime();
    if (!m.positions_current) m.UpdateSpherePositions();
    if (m.RebuildDue()) m.RebuildNeighbors();
    const double t1 = omp_get_wtime();
    m.ComputeContacts();
    const double t2 = omp_get_wtime();
    m.AccumulateWallLoads();
    const double t3 = omp_get_wtime();
    m.Integrate();
    const double t4 = omp_get_wtime();
    m.time += m.dt;
    ++m.steps;
    ++m.stats.steps;
    m.CheckSafety();
    const double t5 = omp_get_wtime();
    m.stats.seconds_neighbors += t1 - t0;
    m.stats.seconds_contacts += t2 - t1;
    m.stats.seconds_integrate += t4 - t3;
    m.stats.seconds_other += (t3 - t2) + (t5 - t4);
  }
}

double Scene::time_s() const {
  return impl_->time;
}
std::int64_t Scene::step_count() const {
  return impl_->steps;
}
int Scene::num_clumps() const {
  return static_cast<int>(impl_->c_pos.size());
}
int Scene::num_spheres() const {
  return static_cast<int>(impl_->s_radius.size());
}
int Scene::num_templates() const {
  return static_cast<int>(impl_->templates.size());
}
int Scene::num_walls() const {
  return static_cast<int>(impl_->walls.size());
}

ClumpState Scene::clump(int index) const {
  const Impl& m = *impl_;
  PEBBLEDEM_CHECK(index >= 0 && index < num_clumps(), "clump: index out of range");
  ClumpState s;
  s.template_index = m.c_template[index];
  s.scale = m.c_scale[index];
  s.mass_kg = m.c_mass[index];
  s.principal_inertia_kg_m2 = m.c_inertia[index];
  s.position = m.c_pos[index];
  s.orientation = m.c_q[index];
  s.velocity = m.c_vel[index];
  s.angular_momentum = m.c_ang_mom[index];
  s.angular_velocity =
      internal::AngularVelocity(m.c_q[index], m.c_ang_mom[index], m.c_inertia[index]);
  return s;
}

int Scene::clump_sphere_count(int index) const {
  PEBBLEDEM_CHECK(index >= 0 && index < num_clumps(), "clump_sphere_count: index out of range");
  return impl_->templates[static_cast<std::size_t>(impl_->c_template[index])].sphere_count;
}

std::vector<Eigen::Vector4d> Scene::SpherePositions() const {
  const Impl& m = *impl_;
  std::vector<Eigen::Vector4d> out;
  out.reserve(m.s_radius.size());
  for (std::size_t c = 0; c < m.c_pos.size(); ++c) {
    const Template& t = m.templates[static_cast<std::size_t>(m.c_template[c])];
    const Eigen::Matrix3d rot = m.c_q[c].toRotationMatrix();
    for (int k = 0; k < t.sphere_count; ++k) {
      const Vector3d p = m.c_pos[c] + rot * (m.c_scale[c] * m.template_offset[t.sphere_begin + k]);
      out.emplace_back(p.x(), p.y(), p.z(), m.c_scale[c] * m.template_radius[t.sphere_begin + k]);
    }
  }
  return out;
}

const WallLoad& Scene::wall_load(int wall) const {
  PEBBLEDEM_CHECK(wall >= 0 && wall < num_walls(), "wall_load: no such wall");
  return impl_->walls[static_cast<std::size_t>(wall)].load;
}

EnergyReport Scene::Energy() const {
  return impl_->energy;
}

std::vector<ContactRecord> Scene::Contacts() const {
  const Impl& m = *impl_;
  std::vector<ContactRecord> out;
  for (std::size_t k = 0; k < m.p_a.size(); ++k) {
    if (m.p_overlap_fraction[k] <= 0.0) continue;
    ContactRecord r;
    r.clump_a = m.s_clump[m.p_a[k]];
    r.clump_b = m.p_b[k] >= 0 ? m.s_clump[m.p_b[k]] : m.p_b[k];
    r.point = m.p_point[k];
    r.normal = (r.point - m.s_pos[m.p_a[k]]).normalized();
    r.force_on_a = m.p_force[k];
    r.normal_force = -m.p_force[k].dot(r.normal);
    r.tangential_force = (m.p_force[k] + r.normal_force * r.normal).norm();
    r.overlap_fraction = m.p_overlap_fraction[k];
    out.push_back(r);
  }
  return out;
}

StepStatistics Scene::statistics() const {
  return impl_->stats;
}

void Scene::WriteState(const std::filesystem::path& csv) const {
  WriteFileAtomically(csv, [this](std::ostream& out) {
    out << "clump,template,scale,x_m,y_m,z_m,qw,qx,qy,qz,vx_m_s,vy_m_s,vz_m_s,wx_rad_s,wy_rad_s,"
           "wz_rad_s,template_id\n";
    for (int c = 0; c < num_clumps(); ++c) {
      const ClumpState st = clump(c);
      out << fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
                         c,
                         st.template_index,
                         st.scale,
                         st.position.x(),
                         st.position.y(),
                         st.position.z(),
                         st.orientation.w(),
                         st.orientation.x(),
                         st.orientation.y(),
                         st.orientation.z(),
                         st.velocity.x(),
                         st.velocity.y(),
                         st.velocity.z(),
                         st.angular_velocity.x(),
                         st.angular_velocity.y(),
                         st.angular_velocity.z(),
                         impl_->templates[static_cast<std::size_t>(st.template_index)].id);
    }
  });
}

void Scene::ScaleStiffness(double factor) {
  if (!(factor > 0.0) || !std::isfinite(factor)) {
    throw Error(fmt::format("ScaleStiffness: factor = {}: expected a number > 0", factor));
  }
  Impl& m = *impl_;
  m.law.kn *= factor;
  m.law.ks *= factor;
  m.options.contact.kn_N_per_m = m.law.kn;
  m.options.contact.ks_N_per_m = m.law.ks;
  for (Wall& w : m.walls) {
    w.law.kn *= factor;
    w.law.ks *= factor;
  }
}

void Scene::SetFriction(double between_clumps, double walls) {
  if (!(between_clumps >= 0.0) || !(walls >= 0.0) || !std::isfinite(between_clumps) ||
      !std::isfinite(walls)) {
    throw Error(
        fmt::format("SetFriction: {} and {}: expected numbers >= 0", between_clumps, walls));
  }
  Impl& m = *impl_;
  m.law.friction = between_clumps;
  m.options.contact.friction = between_clumps;
  for (Wall& w : m.walls) w.law.friction = walls;
}

namespace {

constexpr char kCheckpointMagic[16] = "PEBBLEDEM-SCENE";
// 2: also the last step's contact forces, wall loads and statistics, so that what a caller
// reads of the scene before its next step (Contacts(), wall_load(), statistics()) is as written.
constexpr std::uint32_t kCheckpointVersion = 3;

// Raw little-endian values: a checkpoint is read back on the machine that wrote it (or one
// like it) and must give the same bits, which text could not promise as cheaply.
class BinaryWriter {
 public:
  explicit BinaryWriter(std::ostream& out) : out_(out) {}
  template <typename T>
  void Put(const T& value) {
    static_assert(std::is_trivially_copyable_v<T>);
    out_.write(reinterpret_cast<const char*>(&value), sizeof(T));
  }
  void Put(const Vector3d& v) {
    for (int i = 0; i < 3; ++i) Put(v[i]);
  }
  void Put(const internal::LinearLaw& law) {
    Put(law.kn);
    Put(law.ks);
    Put(law.friction);
    Put(law.normal_damping_ratio);
    Put(law.shear_damping_ratio);
  }

 private:
  std::ostream& out_;
};

class BinaryReader {
 public:
  BinaryReader(std::istream& in, std::string name) : in_(in), name_(std::move(name)) {}
  template <typename T>
  T Get() {
    static_assert(std::is_trivially_copyable_v<T>);
    T value;
    in_.read(reinterpret_cast<char*>(&value), sizeof(T));
    if (!in_) throw Error(fmt::format("{}: truncated: the checkpoint ends early", name_));
    return value;
  }
  Vector3d GetVector() {
    Vector3d v;
    for (int i = 0; i < 3; ++i) v[i] = Get<double>();
    return v;
  }
  // The state's numbers are finite, its sizes and masses > 0: a file damaged or made by hand
  // (the CRC-32 in driver.json checks only that the bytes are the ones written) is refused here,
  // before a NaN becomes a cell index of the neighbour grid or a zero volume an infinite
  // inverse mass.
  double GetFinite(std::string_view what) {
    const double v = Get<double>();
    if (!std::isfinite(v)) Refuse(what, v, "a finite number");
    return v;
  }
  double GetPositive(std::string_view what) {
    const double v = Get<double>();
    if (!(std::isfinite(v) && v > 0.0)) Refuse(what, v, "a finite number > 0");
    return v;
  }
  Vector3d GetFiniteVector(std::string_view what) {
    Vector3d v;
    for (int i = 0; i < 3; ++i) v[i] = GetFinite(what);
    return v;
  }
  internal::LinearLaw GetLaw() {
    internal::LinearLaw law;
    law.kn = GetPositive("kn");
    law.ks = GetPositive("ks");
    law.friction = GetFinite("friction");
    law.normal_damping_ratio = GetFinite("normal damping ratio");
    law.shear_damping_ratio = GetFinite("shear damping ratio");
    return law;
  }
  [[noreturn]] void Refuse(std::string_view what, double v, std::string_view expected) const {
    throw Error(
        fmt::format("{}: {} = {}: expected {}; the file is damaged", name_, what, v, expected));
  }
  // A count, checked against a bound so a damaged file cannot ask for terabytes.
  std::size_t GetCount(std::string_view what, std::uint64_t max) {
    const auto n = Get<std::uint64_t>();
    if (n > max) {
      throw Error(fmt::format(
          "{}: {} = {}: expected at most {}; the file is damaged", name_, what, n, max));
    }
    return static_cast<std::size_t>(n);
  }
  // A string of at most `max` bytes, stored as its length and its bytes.
  std::string GetString(std::string_view what, std::uint64_t max) {
    std::string text(GetCount(what, max), '\0');
    in_.read(text.data(), static_cast<std::streamsize>(text.size()));
    if (!in_) throw Error(fmt::format("{}: truncated: the checkpoint ends early", name_));
    return text;
  }
  const std::string& name() const { return name_; }

 private:
  std::istream& in_;
  std::string name_;
};

}  // namespace

void Scene::WriteCheckpoint(const std::filesystem::path& file) const {
  const Impl& m = *impl_;
  WriteFileAtomically(file, [&m](std::ostream& out) {
    BinaryWriter w(out);
    out.write(kCheckpointMagic, sizeof(kCheckpointMagic));
    w.Put(kCheckpointVersion);
    w.Put(m.options.density_kg_m3);
    w.Put(m.law);
    w.Put(m.dt);
    w.Put(m.time);
    w.Put(m.steps);
    const EnergyReport& e = m.energy;
    for (double x : {e.kinetic_translational,
                     e.kinetic_rotational,
                     e.gravitational,
                     e.elastic,
                     e.dissipated_friction,
                     e.dissipated_local_damping,
                     e.dissipated_viscous,
                     e.work_by_walls}) {
      w.Put(x);
    }
    w.Put(static_cast<std::uint64_t>(m.templates.size()));
    for (const Template& t : m.templates) {
      w.Put(static_cast<std::uint64_t>(t.id.size()));
      out.write(t.id.data(), static_cast<std::streamsize>(t.id.size()));
      w.Put(static_cast<std::uint64_t>(t.sphere_count));
      w.Put(t.volume_m3);
      w.Put(t.inertia_over_density);
      w.Put(t.bounding_radius);
      for (int k = 0; k < t.sphere_count; ++k) {
        w.Put(m.template_offset[static_cast<std::size_t>(t.sphere_begin + k)]);
        w.Put(m.template_radius[static_cast<std::size_t>(t.sphere_begin + k)]);
      }
    }
    w.Put(static_cast<std::uint64_t>(m.c_pos.size()));
    for (std::size_t c = 0; c < m.c_pos.size(); ++c) {
      w.Put(static_cast<std::int32_t>(m.c_template[c]));
      w.Put(m.c_scale[c]);
      w.Put(m.c_pos[c]);
      w.Put(m.c_vel[c]);
      w.Put(m.c_ang_mom[c]);
      for (double x : {m.c_q[c].w(), m.c_q[c].x(), m.c_q[c].y(), m.c_q[c].z()}) w.Put(x);
    }
    w.Put(static_cast<std::uint64_t>(m.walls.size()));
    for (const Wall& wall : m.walls) {
      w.Put(static_cast<std::uint8_t>(wall.kind == WallKind::kBox));
      w.Put(wall.point);
      w.Put(wall.normal);
      w.Put(wall.half);
      w.Put(wall.velocity);
      w.Put(wall.law);
      w.Put(wall.load.force);
      w.Put(wall.load.moment);
      w.Put(static_cast<std::int32_t>(wall.load.contacts));
    }
    // The shear history: every pair that was in contact at the last step.
    std::uint64_t in_contact = 0;
    for (double f : m.p_overlap_fraction) in_contact += f != 0.0 ? 1 : 0;
    w.Put(in_contact);
    for (std::size_t k = 0; k < m.p_a.size(); ++k) {
      if (m.p_overlap_fraction[k] == 0.0) continue;
      w.Put(static_cast<std::int32_t>(m.p_a[k]));
      w.Put(static_cast<std::int32_t>(m.p_b[k]));
      w.Put(m.p_shear[k]);
      w.Put(m.p_overlap_fraction[k]);
      const bool forces = m.p_force.size() == m.p_a.size();
      w.Put(forces ? m.p_force[k] : Vector3d::Zero());
      w.Put(forces ? m.p_point[k] : Vector3d::Zero());
    }
    w.Put(static_cast<std::int32_t>(m.stats.active_contacts));
    w.Put(m.stats.max_overlap_fraction);
    w.Put(m.stats.mean_unbalanced_force_N);
    w.Put(m.stats.mean_contact_force_N);
    out.write("END", 4);
  });
}

Scene Scene::ReadCheckpoint(const std::filesystem::path& file, const SceneOptions& options) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error(fmt::format("{}: cannot open the checkpoint", file.string()));
  BinaryReader r(in, file.string());
  char magic[sizeof(kCheckpointMagic)];
  in.read(magic, sizeof(magic));
  if (!in || std::memcmp(magic, kCheckpointMagic, sizeof(magic)) != 0) {
    throw Error(fmt::format("{}: not a pebbledem scene checkpoint", file.string()));
  }
  const auto version = r.Get<std::uint32_t>();
  if (version != kCheckpointVersion) {
    throw Error::BadValue(file.string(),
                          "format_version",
                          fmt::format("{}", version),
                          fmt::format("{}", kCheckpointVersion));
  }
  const auto density = r.Get<double>();
  if (density != options.density_kg_m3) {
    throw Error::BadValue(file.string(),
                          "density_kg_m3",
                          fmt::format("{}", density),
                          fmt::format("the run's density, {}", options.density_kg_m3));
  }
  Scene scene(options);
  Impl& m = *scene.impl_;
  m.law = r.GetLaw();
  m.options.contact.kn_N_per_m = m.law.kn;
  m.options.contact.ks_N_per_m = m.law.ks;
  m.dt = r.GetFinite("time step");  // 0 before the first is set
  if (m.dt < 0.0) r.Refuse("time step", m.dt, "a number >= 0");
  const double time = r.GetFinite("time");
  const auto steps = r.Get<std::int64_t>();
  EnergyReport e;
  for (double* x : {&e.kinetic_translational,
                    &e.kinetic_rotational,
                    &e.gravitational,
                    &e.elastic,
                    &e.dissipated_friction,
                    &e.dissipated_local_damping,
                    &e.dissipated_viscous,
                    &e.work_by_walls}) {
    *x = r.Get<double>();
  }
  constexpr std::uint64_t kMaxItems = 1ull << 31;
  const std::size_t num_templates = r.GetCount("templates", kMaxItems);
  for (std::size_t t = 0; t < num_templates; ++t) {
    Template tt;
    tt.id = r.GetString("template id", 1000);
    tt.sphere_count = static_cast<int>(r.GetCount("template spheres", kMaxItems));
    tt.sphere_begin = static_cast<int>(m.template_offset.size());
    tt.volume_m3 = r.GetPositive("template volume");
    for (int i = 0; i < 3; ++i) tt.inertia_over_density[i] = r.GetPositive("template inertia");
    tt.bounding_radius = r.GetPositive("template bounding radius");
    std::vector<clump::Sphere> spheres;
    for (int k = 0; k < tt.sphere_count; ++k) {
      m.template_offset.push_back(r.GetFiniteVector("sphere offset"));
      m.template_radius.push_back(r.GetPositive("sphere radius"));
      spheres.push_back({m.template_offset.back(), m.template_radius.back()});
    }
    tt.axis_reach = AxisReach(spheres);
    tt.max_offset = MaxCentreOffset(spheres);
    m.templates.push_back(tt);
  }
  const std::size_t num_clumps = r.GetCount("clumps", kMaxItems);
  for (std::size_t c = 0; c < num_clumps; ++c) {
    ClumpInit init;
    init.template_index = r.Get<std::int32_t>();
    init.scale = r.GetPositive("clump scale");
    init.position = r.GetFiniteVector("clump position");
    init.velocity = r.GetFiniteVector("clump velocity");
    const Vector3d angular_momentum = r.GetFiniteVector("clump angular momentum");
    const double qw = r.GetFinite("clump orientation"), qx = r.GetFinite("clump orientation"),
                 qy = r.GetFinite("clump orientation"), qz = r.GetFinite("clump orientation");
    if (!(qw * qw + qx * qx + qy * qy + qz * qz > 1e-12)) {
      r.Refuse("clump orientation's norm", std::sqrt(qw * qw + qx * qx + qy * qy + qz * qz), "1");
    }
    init.orientation = Quaterniond(qw, qx, qy, qz);
    const int index = scene.AddClump(init);
    // Exactly as written: AddClump normalises, and the momentum must not pass through omega.
    m.c_q[static_cast<std::size_t>(index)] = Quaterniond(qw, qx, qy, qz);
    m.c_ang_mom[static_cast<std::size_t>(index)] = angular_momentum;
  }
  const std::size_t num_walls = r.GetCount("walls", kMaxItems);
  for (std::size_t i = 0; i < num_walls; ++i) {
    Wall w;
    w.kind = r.Get<std::uint8_t>() != 0 ? WallKind::kBox : WallKind::kPlane;
    w.point = r.GetFiniteVector("wall point");
    w.normal = r.GetFiniteVector("wall normal");
    w.half = r.GetFiniteVector("wall half extents");
    if (w.kind == WallKind::kPlane && !(w.normal.squaredNorm() > 1e-12)) {
      r.Refuse("plane normal's length", w.normal.norm(), "1");
    }
    if (w.kind == WallKind::kBox && !(w.half.minCoeff() > 0.0)) {
      r.Refuse("box half extent", w.half.minCoeff(), "a number > 0");
    }
    w.velocity = r.GetFiniteVector("wall velocity");
    w.law = r.GetLaw();
    w.load.force = r.GetVector();
    w.load.moment = r.GetVector();
    w.load.contacts = r.Get<std::int32_t>();
    m.walls.push_back(w);
  }
  const std::size_t num_pairs = r.GetCount("contacts", kMaxItems);
  const auto num_spheres = static_cast<std::int32_t>(m.s_radius.size());
  for (std::size_t k = 0; k < num_pairs; ++k) {
    const auto a = r.Get<std::int32_t>();
    const auto b = r.Get<std::int32_t>();
    if (a < 0 || a >= num_spheres || b >= num_spheres ||
        (b < 0 && -1 - b >= static_cast<std::int32_t>(num_walls))) {
      throw Error(
          fmt::format("{}: contact {} names sphere or wall {} / {}, which the "
                      "checkpoint does not hold; the file is damaged",
                      file.string(),
                      k,
                      a,
                      b));
    }
    m.p_a.push_back(a);
    m.p_b.push_back(b);
    m.p_shear.push_back(r.GetFiniteVector("contact shear"));
    m.p_overlap_fraction.push_back(r.GetFinite("contact overlap"));
    m.p_force.push_back(r.GetFiniteVector("contact force"));
    m.p_force_norm.push_back(m.p_force.back().norm());
    m.p_point.push_back(r.GetFiniteVector("contact point"));
  }
  m.stats.active_contacts = r.Get<std::int32_t>();
  m.stats.max_overlap_fraction = r.Get<double>();
  m.stats.mean_unbalanced_force_N = r.Get<double>();
  m.stats.mean_contact_force_N = r.Get<double>();
  char end[4];
  in.read(end, 4);
  if (!in || std::memcmp(end, "END", 4) != 0) {
    throw Error(fmt::format("{}: truncated: the checkpoint ends early", file.string()));
  }
  m.time = time;
  m.steps = steps;
  m.energy = e;
  m.needs_rebuild = true;
  // The spheres where the writer had them: placed from the exact orientations (AddClump placed
  // them from normalised ones), so that Contacts() before the next step gives the same normals.
  m.UpdateSpherePositions();
  return scene;
}

std::size_t Scene::MemoryBytes() const {
  const Impl& m = *impl_;
  auto bytes = [](const auto& v) {
    return v.capacity() * sizeof(typename std::decay_t<decltype(v)>::value_type);
  };
  std::size_t total = bytes(m.template_offset) + bytes(m.template_radius) + bytes(m.templates);
  total += bytes(m.c_template) + bytes(m.c_scale) + bytes(m.c_mass) + bytes(m.c_inv_mass) +
           bytes(m.c_inertia) + bytes(m.c_pos) + bytes(m.c_vel) + bytes(m.c_ang_mom) +
           bytes(m.c_q) + bytes(m.c_omega) + bytes(m.c_sphere_begin) + bytes(m.c_isotropic) +
           bytes(m.c_inv_inertia0) + bytes(m.c_point);
  total += bytes(m.s_pos) + bytes(m.p_force_norm) + bytes(m.c_force) + bytes(m.c_torque) +
           bytes(m.c_force_norm_sum) + bytes(m.c_pos_at_build) + bytes(m.c_q_at_build) +
           bytes(m.clump_listed_begin) + bytes(m.listed_spheres) + bytes(m.s_radius) +
           bytes(m.s_clump);
  total += bytes(m.p_a) + bytes(m.p_b) + bytes(m.p_shear) + bytes(m.p_force) + bytes(m.p_point) +
           bytes(m.p_overlap_fraction) + bytes(m.clump_contact_begin) + bytes(m.clump_contacts) +
           bytes(m.wall_pairs);
  total += bytes(m.snapshot.pos) + bytes(m.snapshot.vel) + bytes(m.snapshot.ang_mom) +
           bytes(m.snapshot.q);
  total += m.grid.MemoryBytes();
  return total;
}

}  // namespace pebbledem::solver
