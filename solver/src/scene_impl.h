#pragma once
// The scene's state and the declarations its parts share. Scene::Impl is defined here and its
// work is split by job, each in its own file:
//   scene.cc             templates, clumps, the step's driver, accessors, state CSV
//   scene_walls.cc       planes and boxes: adding, moving, removing, their loads
//   scene_neighbors.cc   the Verlet list: sphere placement, skin, rebuilds, shear-history merge
//   scene_contacts.cc    the threads' shares of a step; the contact forces and each clump's sums
//                        (the law behind contact_model.h's slot)
//   scene_motion.cc      local damping, leapfrog and free-body rotation, time step
//   scene_safety.cc      the last good state, and the checks that go back to it
//   scene_checkpoint.cc  restart files
// Private to the solver library.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <omp.h>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "contact_model.h"
#include "neighbor_grid.h"
#include "pebbledem/solver/scene.h"
#include "rigid_rotation.h"

namespace pebbledem::solver::internal {

using Eigen::Quaterniond;
using Eigen::Vector3d;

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
inline double MaxCentreOffset(const std::vector<clump::Sphere>& spheres) {
  double r = 0.0;
  for (const clump::Sphere& sp : spheres) r = std::max(r, sp.center.norm());
  return r;
}

// Stored in checkpoints as this number.
enum class WallKind : std::uint8_t { kPlane = 0, kBox = 1 };

struct Wall {
  WallKind kind = WallKind::kPlane;
  Vector3d point = Vector3d::Zero();    // a point of the plane, or the box centre
  Vector3d normal = Vector3d::UnitZ();  // plane only
  Vector3d half = Vector3d::Zero();     // box only
  Vector3d velocity = Vector3d::Zero();
  Vector3d moved_since_build = Vector3d::Zero();
  double half_skin = 0.0;  // its share of its pairs' skin at the last build (ChooseSkins)
  internal::ContactLaw law;
  WallLoad load;
};

// Closest approach of a sphere centre `p` to a wall: unit normal from the sphere towards the
// wall and the gap (distance from centre to wall surface, negative when the centre is beyond it).
struct WallGap {
  Vector3d normal;
  double distance;
};

inline WallGap GapToWall(const Wall& w, const Vector3d& p) {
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

inline ContactLaw LawOf(const ContactProperties& c) {
  return {c.kn_N_per_m, c.ks_N_per_m, c.friction, c.normal_damping_ratio, c.shear_damping_ratio};
}

// -1, 0 or 1, without a branch: velocity signs are random, and a mispredicted branch per
// component cost more than the rest of the damping (perf, bench/solver_bench).
inline double Sign(double x) {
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
// Clumps per chunk: the unit of the threads' shares of a step (PartitionWork) and of the partial
// sums added in chunk order. A share needs several: with 1024 clumps a chunk, a bed of 474
// clumps moved on one thread while the other waited (a third of a two-thread run's time was
// libgomp's spin, perf).
constexpr int kClumpChunk = 16;
// Steps each clump's and wall's share of the Verlet skin is chosen to last (ChooseSkins).
constexpr double kSkinSteps = 50.0;
// The largest share of the skin a fast clump may take, of its own bounding radius (ChooseSkins).
constexpr double kFastSkinOfReach = 0.25;

// One candidate pair's result of this step in one place, as a clump's step and the wall loads
// read it.
struct PairResult {
  Vector3d force = Vector3d::Zero();  // on sphere a
  Vector3d point = Vector3d::Zero();  // the contact point
};

}  // namespace pebbledem::solver::internal

namespace pebbledem::solver {

struct Scene::Impl {
  using Quaterniond = Eigen::Quaterniond;
  using Vector3d = Eigen::Vector3d;
  using Template = internal::Template;
  using Wall = internal::Wall;

  SceneOptions options;
  internal::ContactLaw law;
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
  std::vector<Vector3d> p_shear;            // history: shear spring force on a
  std::vector<internal::PairResult> p_out;  // this step's force and point
  std::vector<double> p_overlap_fraction;   // this step, 0 if not in contact
  std::vector<int> wall_pairs;              // pairs whose b is a wall
  // This step's sums on each clump, added by the contact loop in pair order: gravity and the
  // contact forces, their moments, and the magnitudes of its contacts as sphere a's clump.
  std::vector<Vector3d> c_force, c_torque;
  std::vector<double> c_force_norm_sum;
  // The threads' shares of a step (PartitionWork). Share t moves the clumps of the chunks
  // [share_chunk[t], share_chunk[t + 1]) and computes the pairs [share_pair[t],
  // share_pair[t + 1]), those whose sphere a's clump it moves (the list is sorted by sphere a).
  // The contact loop adds each force to its clumps as it goes, in pair order, except for a clump
  // with a pair in another share: that clump's sums are gathered by its own share's motion from
  // the pairs' results, in the same pair order. The same sums in the same order on any number of
  // threads, so the same bits, and no clump is written by two threads.
  int share_threads = 1;
  int share_max_threads = 0;                    // omp_get_max_threads() when cut
  std::vector<int> share_chunk, share_pair;     // share_threads + 1 chunk and pair indices
  std::vector<char> c_gathers;                  // the clump has a pair in another share
  std::vector<int> gather_begin, gather_pairs;  // CSR of those clumps' pairs: 2 pair + (is b)
  std::vector<int> clump_listed_begin, listed_spheres;  // CSR: each clump's spheres in the list
  std::vector<Vector3d> c_pos_at_build;                 // each clump at the last build
  std::vector<Quaterniond> c_q_at_build;
  // Each clump's share of the skin at the last build: a pair of spheres is listed where their
  // surfaces are closer than their clumps' shares together (a wall's: Wall::half_skin), so the
  // list holds while no clump or wall has moved farther than its share.
  std::vector<double> c_half_skin;
  bool needs_rebuild = true;
  bool positions_current = false;  // s_pos (every sphere) and c_omega match the clump state
  // The largest share of its half skin any clump has moved since the last build (> 1: rebuild).
  double max_skin_used = 0.0;
  double max_speed_sq = 0.0;         // of any clump after the last step
  bool non_finite = false;           // a clump's state became NaN or infinite
  std::int64_t steps_at_build = -1;  // the step count at the last build (-1: none yet)
  internal::NeighborGrid grid;

  // Energy bookkeeping.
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

  // Per-chunk partial sums of the last step's contact loop and motion loop.
  struct ContactSums {
    double elastic = 0.0, friction = 0.0, viscous = 0.0, max_overlap = 0.0;
    int active = 0;
  };
  std::vector<ContactSums> contact_sums;
  struct MotionSums {
    double kin_t = 0.0, kin_r = 0.0, potential = 0.0, damping = 0.0;
    double max_skin_used = 0.0, max_speed = 0.0, unbalanced = 0.0, contact_force = 0.0;
    int bad = 0;
  };
  std::vector<MotionSums> motion_sums;

  // scene_walls.cc
  // Adds a wall with its own contact law (the clumps' if none is given); returns its index.
  int AddWall(Wall w, const std::optional<ContactProperties>& contact);
  void AccumulateWallLoads();

  // scene_neighbors.cc
  // Every sphere's position and every clump's angular velocity from the clump state (after any
  // change to it that did not come from Integrate, and before a build).
  void UpdateSpherePositions();
  bool RebuildDue() const;
  void ChooseSkins();
  void ReleaseSpareCapacity();
  void RebuildNeighbors();

  // scene_contacts.cc
  void PartitionWork();
  void Separate(int k);
  template <bool kMayGather>
  void ContactPair(int k, ContactSums& sums);
  void ComputeShare(int share);
  // Runs body(share) for every share, each on a thread of its own where there are several, and
  // adds to busy the thread-seconds the shares took and to held the phase's wall time times the
  // shares (busy / held: how evenly the work was cut, 1 where no thread waited for another).
  template <class Body>
  void RunShares(const Body& body, double& busy, double& held) {
    const int shares = share_threads;
    if (shares == 1) {
      body(0);
      return;
    }
    const double start = omp_get_wtime();
    double busy_sum = 0.0;
#pragma omp parallel num_threads(shares) reduction(+ : busy_sum)
    {
      // However many threads the runtime gives, every share is run once.
      for (int t = omp_get_thread_num(); t < shares; t += omp_get_num_threads()) {
        const double t0 = omp_get_wtime();
        body(t);
        busy_sum += omp_get_wtime() - t0;
      }
    }
    held += shares * (omp_get_wtime() - start);
    busy += busy_sum;
  }
  void ComputeContacts();

  // scene_motion.cc
  void MoveClump(
      int c, double alpha, const Vector3d& g, bool track_sphere_orientation, MotionSums& sums);
  void GatherSums(int c, Vector3d& force, Vector3d& torque, double& contact_force) const;
  void Integrate();

  // scene_safety.cc
  void TakeSnapshot();
  [[noreturn]] void Fail(const std::string& what);
  void CheckSafety();

  // Inline: called for every clump in every step, from several of the files above.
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
};

}  // namespace pebbledem::solver
