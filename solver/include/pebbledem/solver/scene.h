#pragma once
// The embedded rigid-clump DEM engine.
//
//   Scene scene(options);                      // gravity, density, contact law, damping, step
//   int t = scene.AddTemplate(clump_template); // stored once, referenced by index
//   scene.AddClump({.template_index = t, .position = {...}});
//   scene.AddPlane({0, 0, 0}, {0, 0, 1});      // container floor
//   int plate = scene.AddBox(centre, half_extents);
//   scene.SetWallVelocity(plate, {0, 0, -0.01});
//   scene.Step(1000);
//   scene.wall_load(plate).force;              // what the plate feels
//
// Physics: linear springs kn, ks (N/m) with Coulomb friction and an incremental shear spring
// whose history survives neighbour-list rebuilds and is rotated with the contact plane
// (Cundall & Strack 1979); optional viscous normal and shear dashpots (ratio of critical);
// PFC-style local damping of each clump's force and moment, component by component. Contacts
// only between spheres of different clumps, and between spheres and walls.
//
// Integration: leapfrog (central differences, as PFC) for translation; for rotation the
// angular momentum is advanced by the torque and the orientation by the symplectic splitting of
// the free rigid body into rotations about the principal axes (Dullweber, Leimkuhler &
// McLachlan 1997), so asymmetric clumps rotate with Euler's equations, no small-angle shortcut.
//
// Determinism: every contact force is computed independently and every clump sums its contacts
// in a fixed order, so the same input gives bit-identical results for any thread count.

#include <cstdint>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "pebbledem/clump/clump.h"
#include "pebbledem/core/error.h"

namespace pebbledem::solver {

// Contact law parameters of one pair of materials. Defaults: the paper's (reference/paper.md).
struct ContactProperties {
  double kn_N_per_m = 4.8e6;          // normal spring stiffness
  double ks_N_per_m = 2.4e7;          // shear spring stiffness (paper: ks > kn, as printed)
  double friction = 0.37;             // Coulomb coefficient
  double normal_damping_ratio = 0.0;  // viscous dashpot, ratio of critical, [0, 1)
  double shear_damping_ratio = 0.0;   // viscous dashpot, ratio of critical, [0, 1)

  // Throws pebbledem::Error naming `where` and the field for any value out of range.
  void Validate(std::string_view where) const;
};

struct SceneOptions {
  Eigen::Vector3d gravity_m_s2{0.0, 0.0, -9.81};
  double density_kg_m3 = 2777.0;  // applied to every template's volume and inertia
  ContactProperties contact;      // between clumps; walls default to it too
  double local_damping = 0.7;     // PFC local damping alpha, [0, 1)
  // Time step: 0 picks `time_step_fraction` of the critical step; a positive value is used as
  // given, and refused (pebbledem::Error) if above the critical step.
  double time_step_s = 0.0;
  double time_step_fraction = 0.2;
  // The largest Verlet skin, as a fraction of the smallest sphere radius in the scene (0, 2].
  // Each list is built with a skin for about 50 steps at the rate things moved since the last
  // build, down to a tenth of this: the contacts and the results are the same for any skin.
  double skin_fraction = 0.4;
  // Safety: a speed above this, or an overlap above this fraction of the smaller radius, or a
  // NaN, stops the run (InstabilityError) and puts back the last good state.
  double max_speed_m_s = 50.0;
  double max_overlap_fraction = 0.5;
  int safety_snapshot_interval = 500;  // steps between copies of the last good state
  // Where to write the last good state (Scene::WriteState) when a run goes unstable; empty:
  // kept in memory only.
  std::filesystem::path failure_state_path;
  // Orientation of single-sphere clumps: it never changes their motion, so like PFC (ball
  // orientation off by default) and LIGGGHTS (atom_style sphere) it is not integrated unless
  // asked. Multi-sphere clumps always carry their orientation.
  bool track_sphere_orientation = false;

  void Validate() const;
};

// A run that went unstable. The message names the clump, the step and the likely cause; the
// scene has been put back to the last good state it kept.
class InstabilityError : public Error {
 public:
  InstabilityError(const std::string& message, std::int64_t good_step)
      : Error(message), good_step_(good_step) {}
  std::int64_t good_step() const { return good_step_; }

 private:
  std::int64_t good_step_;
};

struct ClumpInit {
  int template_index = 0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();               // of the centroid, m
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // body to world
  double scale = 1.0;                                  // every length of the template times this
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // m/s
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();  // rad/s, world frame
};

struct ClumpState {
  int template_index = 0;
  double scale = 1.0;
  double mass_kg = 0.0;
  Eigen::Vector3d principal_inertia_kg_m2 = Eigen::Vector3d::Zero();  // body frame
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();          // at the current time
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();  // world frame, current time
  Eigen::Vector3d angular_momentum = Eigen::Vector3d::Zero();  // world frame, current time
};

// What a wall received from the spheres during the last step.
struct WallLoad {
  Eigen::Vector3d force = Eigen::Vector3d::Zero();   // N, on the wall
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();  // N m, about the wall's reference point
  int contacts = 0;
};

// Energy bookkeeping, J. The balance
//   kinetic + potential + elastic + dissipated_* - work_by_walls
// stays equal to its initial value up to the integrator's error.
struct EnergyReport {
  double kinetic_translational = 0.0;
  double kinetic_rotational = 0.0;
  double gravitational = 0.0;  // m g . x, relative to the origin
  double elastic = 0.0;        // stored in the contact springs
  double dissipated_friction = 0.0;
  double dissipated_local_damping = 0.0;
  double dissipated_viscous = 0.0;
  double work_by_walls = 0.0;  // done on the spheres by moving walls

  double Balance() const {
    return kinetic_translational + kinetic_rotational + gravitational + elastic +
           dissipated_friction + dissipated_local_damping + dissipated_viscous - work_by_walls;
  }
};

// One active contact, for statistics and pictures.
struct ContactRecord {
  int clump_a = 0;
  int clump_b = -1;  // -1 - wall index for a wall contact
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  // unit, from a towards b
  Eigen::Vector3d force_on_a = Eigen::Vector3d::Zero();
  double normal_force = 0.0;      // N, >= 0 in compression
  double tangential_force = 0.0;  // N, magnitude
  double overlap_fraction = 0.0;  // overlap / the smaller radius
};

struct StepStatistics {
  std::int64_t steps = 0;
  std::int64_t neighbor_rebuilds = 0;
  std::int64_t candidate_pairs = 0;  // entries of the current Verlet list
  int active_contacts = 0;
  double max_overlap_fraction = 0.0;  // largest overlap / smaller radius in the last step
  // Of the last step: the mean over clumps of the magnitude of the resultant of gravity and the
  // contact forces (the unbalanced force, before damping), and the mean magnitude of the active
  // contact forces. Their ratio is PFC's mean unbalanced-force ratio: near 0 at equilibrium.
  double mean_unbalanced_force_N = 0.0;
  double mean_contact_force_N = 0.0;
  double UnbalancedForceRatio() const {
    return mean_contact_force_N > 0.0 ? mean_unbalanced_force_N / mean_contact_force_N : 1.0;
  }
  // Wall-clock seconds spent in each phase of Step(), summed over all steps.
  double seconds_neighbors = 0.0;  // neighbour-list checks and rebuilds
  double seconds_contacts = 0.0;   // contact forces
  double seconds_integrate = 0.0;  // sums per clump, damping, motion, sphere placement
  double seconds_other = 0.0;      // wall loads, safety checks, snapshots
  // On more than one thread: the thread-seconds the shares of the contact and motion phases took
  // (busy), and those phases' wall time times the shares (held); busy / held is 1 where the work
  // is cut evenly.
  double seconds_contacts_busy = 0.0, seconds_contacts_held = 0.0;
  double seconds_motion_busy = 0.0, seconds_motion_held = 0.0;
  // busy / held of each phase; NaN where the step was not shared (nothing held).
  double ContactsBusyShare() const {
    return seconds_contacts_held > 0.0 ? seconds_contacts_busy / seconds_contacts_held
                                       : std::numeric_limits<double>::quiet_NaN();
  }
  double MotionBusyShare() const {
    return seconds_motion_held > 0.0 ? seconds_motion_busy / seconds_motion_held
                                     : std::numeric_limits<double>::quiet_NaN();
  }
};

class Scene {
 public:
  explicit Scene(const SceneOptions& options);
  ~Scene();
  Scene(Scene&&) noexcept;
  Scene& operator=(Scene&&) noexcept;

  const SceneOptions& options() const;

  // Stores a template once; returns its index. Throws pebbledem::Error for a template with no
  // spheres or non-positive mass properties.
  int AddTemplate(const clump::ClumpTemplate& clump_template);
  int AddClump(const ClumpInit& init);
  // Removes the clumps whose index is listed (for levelling); the others are renumbered in
  // order. Contact history of the removed clumps is dropped.
  void RemoveClumps(const std::vector<int>& clump_indices);

  // An infinite plane through `point`; spheres are kept on the side `normal` points to.
  int AddPlane(const Eigen::Vector3d& point,
               const Eigen::Vector3d& normal,
               const std::optional<ContactProperties>& contact = std::nullopt);
  // A finite axis-aligned box (the pressing plate): faces, edges and corners all touch.
  int AddBox(const Eigen::Vector3d& center,
             const Eigen::Vector3d& half_extents,
             const std::optional<ContactProperties>& contact = std::nullopt);
  // Removes a wall (a levelling lid once it has done its work) and its contacts; the walls after
  // it are renumbered down by one.
  void RemoveWall(int wall);
  void SetWallVelocity(int wall, const Eigen::Vector3d& velocity_m_s);
  Eigen::Vector3d wall_position(int wall) const;  // point or centre, moved with the wall

  // Multiplies the normal and shear stiffness of every contact law (between clumps and of every
  // wall) by `factor` > 0, keeping the stored shear forces. The time step is not changed: call
  // SetTimeStep() after it (a softer law allows a larger step; a stiffer one requires a smaller).
  void ScaleStiffness(double factor);

  // Sets the Coulomb coefficient between clumps and that of every wall there now (both >= 0),
  // keeping the stored shear forces (capped at the new limit on the next step).
  void SetFriction(double between_clumps, double walls);

  // The critical time step of the scene now: min over clumps of RigidBodyStepBound
  // (contact_law.h: sqrt(m / k), and sqrt(I_i / (k a_i^2)) about each principal axis with a_i
  // the clump's reach from it), k the largest stiffness of any contact law. Throws if the
  // scene holds no clump.
  double CriticalTimeStep() const;
  // The step in use (set on the first Step() from the options, or by SetTimeStep()).
  double time_step() const;
  // Throws pebbledem::Error if `dt_s` is above the critical step.
  void SetTimeStep(double dt_s);

  // Advances `n` steps. Throws InstabilityError (state put back to the last good one).
  void Step(int n = 1);

  double time_s() const;
  std::int64_t step_count() const;
  int num_clumps() const;
  int num_spheres() const;
  int num_templates() const;
  int num_walls() const;

  ClumpState clump(int index) const;
  int clump_sphere_count(int index) const;  // spheres of that clump (of its template)
  // World positions and radii of every sphere, in clump order.
  std::vector<Eigen::Vector4d> SpherePositions() const;
  const WallLoad& wall_load(int wall) const;
  EnergyReport Energy() const;
  std::vector<ContactRecord> Contacts() const;
  StepStatistics statistics() const;

  // Writes every clump's state as CSV (clump, template, scale, position, orientation quaternion,
  // velocity, angular velocity; SI units in the column names), atomically.
  void WriteState(const std::filesystem::path& csv) const;

  // Restart files. A checkpoint holds everything that decides the motion from here on: the
  // templates, every clump's kinematics, the walls and their laws, the shear history of every
  // contact, the step, the time and the energy bookkeeping, as raw binary (doubles exact). A
  // scene read back and stepped gives the same bits as the scene that wrote it, for any thread
  // count: forces do not depend on when the neighbour list was last rebuilt. Written
  // atomically.
  void WriteCheckpoint(const std::filesystem::path& file) const;
  // Throws pebbledem::Error naming the file if it is missing, truncated or not a checkpoint of
  // this format. `options` supplies what a checkpoint does not hold (threads, safety limits);
  // its density must be the one the checkpoint was written with.
  static Scene ReadCheckpoint(const std::filesystem::path& file, const SceneOptions& options);

  // Bytes held by the scene's arrays (for the memory-per-sphere figure of the benchmarks).
  std::size_t MemoryBytes() const;

 private:
  void StepUnchecked(int n);  // Step() without writing the state on failure

  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pebbledem::solver
