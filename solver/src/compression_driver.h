#pragma once
// The compression test's driver, CompressionTest::Impl, and what its stages share. One file per
// stage, so that a change of the protocol touches one:
//   compression_test.cc  the public API, the stage loop, the scene and its walls
//   deposition.cc        rain: drawing clumps, inserting batches, letting them fall
//   levelling.cc         the strike-off and the lid
//   settling.cc          settling (and raining again, refilling after the lid), the stiffening
//   compression.cc       the plate, the curve, the micro-analysis, the validity measurements
//   restart.cc           restart files: the driver's state, its fingerprints, the folders
//   summary.cc           the summary: the inertial number, the verdict, the assumptions
// Private to the solver (src/), not part of its API.

#include "pebbledem/solver/compression_test.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "pebbledem/core/atomic_file.h"
#include "pebbledem/core/check.h"
#include "pebbledem/core/enum_names.h"
#include "pebbledem/core/error.h"
#include "pebbledem/core/metadata.h"
#include "pebbledem/solver/micro_analysis.h"
#include "pebbledem/solver/scene.h"
#include "pebbledem/solver/vtk.h"

namespace pebbledem::solver {

namespace fs = std::filesystem;
using Eigen::Vector3d;
using nlohmann::json;

// Steps between looks at the scene outside the compression (settling criteria, progress,
// wall-clock checkpoints). Fixed, so that every decision falls on the same step in a resumed run.
constexpr int kChunkSteps = 200;
constexpr int kDriverFormatVersion = 4;  // 4: scene.bin's CRC-32, the spheres' in the library's
// The switch from the deposition's stiffness to the test's: this many equal ratios.
constexpr int kStiffeningSteps = 8;
constexpr int kStiffeningChunks = 2;
// specimen.target_porosity: the lid waits this long on a bed that carries more than its limit
// before the making's friction is lowered by kMakingFrictionStep (about the time a pebble takes
// to fall its own diameter, sqrt(2 d / g) = 0.07 s for 25 mm: time to rearrange); below
// kLeastMakingFriction it goes to 0. The steps are small: a bed whose friction is lowered too
// far packs denser than the lid asks and slumps below it (halving, 0.37 to 0.185, made the
// interior of a bulk target of 0.47 as dense as one of 0.45's, 0.382, with the surface 5 mm
// below the lid).
constexpr double kLidStallSeconds = 0.1;
constexpr double kMakingFrictionStep = 0.8;
constexpr double kLeastMakingFriction = 0.01;
constexpr int kLidFrictionlessStalls = 4;  // at friction 0: this many kLidStallSeconds

// Rain and the settles before the stiffening run at the deposition's stiffness (cheap steps):
// the bed rearranges after levelling there, not at the test's stiffness.
enum class Stage {
  kRain,
  kSettleSoft,
  kLevel,
  kLidDown,
  kSettleLid,
  kSettleLevelled,
  kStiffen,
  kSettleStiff,
  kCompress,
  kDone
};

inline constexpr EnumNames<Stage, 10> kStageNames{
    "stage",
    {{{Stage::kRain, "rain"},
      {Stage::kSettleSoft, "settle"},
      {Stage::kLevel, "level"},
      {Stage::kLidDown, "lid down"},
      {Stage::kSettleLid, "settle under the lid"},
      {Stage::kSettleLevelled, "settle after levelling"},
      {Stage::kStiffen, "stiffen"},
      {Stage::kSettleStiff, "settle at test stiffness"},
      {Stage::kCompress, "compression"},
      {Stage::kDone, "done"}}}};

inline std::string_view StageName(Stage s) {
  return kStageNames.Name(s);
}

inline double SecondsSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// The entry of `stage` in a per-stage list kept in the order the stages first ran, made (zero)
// if it is new: the rounds of rain and levelling add to their stage's entry.
template <typename T>
T& StageEntry(std::vector<std::pair<std::string, T>>& per_stage, const std::string& stage) {
  auto it = std::find_if(
      per_stage.begin(), per_stage.end(), [&stage](const auto& e) { return e.first == stage; });
  if (it == per_stage.end()) it = per_stage.insert(per_stage.end(), {stage, T{}});
  return it->second;
}

// Adds the scene's counters between `before` and `after` (one round of a stage) to `sum`.
void AddStageStatistics(StepStatistics& sum,
                        const StepStatistics& before,
                        const StepStatistics& after);

// Volume-equivalent diameter of a template at scale 1, m.
inline double EquivalentDiameter(const clump::ClumpTemplate& t) {
  return std::cbrt(6.0 * t.volume_m3 / std::numbers::pi);
}

// A rotation drawn uniformly over SO(3): a normalised quaternion of four normal deviates.
inline Eigen::Quaterniond RandomOrientation(std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::Quaterniond q(normal(rng), normal(rng), normal(rng), normal(rng));
  return q.normalized();
}

// One row of pressure_strain.csv, its columns in the file's order (WriteCurve).
using CurveRow = std::array<double, 13>;

// The plate's next row: `steps` steps at `velocity_m_s` (downwards), from `start_m` of
// penetration to `end_m` (the quasi-static plate's row ends on it exactly).
struct PlateRow {
  std::int64_t steps = 1;
  double velocity_m_s = 0.0;
  double start_m = 0.0;
  double end_m = 0.0;
};

struct CompressionTest::Impl {
  CompressionTestOptions options;
  const clump::Library* library = nullptr;
  fs::path run;
  CompressionTestHooks hooks;
  RunInvocation invocation;
  bool resumed = false;  // Resume: the metadata's timings are this session's
  std::chrono::steady_clock::time_point created = std::chrono::steady_clock::now();

  Scene scene{SceneOptions{}};
  std::mt19937_64 rng;
  Stage stage = Stage::kRain;

  // Rain.
  double target_volume_m3 = 0.0;  // of pebbles to rain in this round
  double rained_volume_m3 = 0.0;  // so far, all rounds
  int round = 0;
  // The mean surface after the last round's levelling (m; negative before the first): a refill
  // round that raises it by less than a tenth of a pebble is the last.
  double levelled_surface_m = -1.0;
  double batch_start_time_s = 0.0;
  double batch_bottom_m = 0.0;  // lowest point of the batch's insertion layer
  bool batch_in_air = false;
  int pending_template = -1;  // a drawn clump still to be placed, and its scale
  double pending_scale = 1.0;
  // Settling.
  double stage_start_time_s = 0.0;
  // Levelling by the lid.
  int lid = -1;                       // its wall index while it is there
  std::int64_t lid_steps_left = 0;    // of its descent
  double lid_velocity_m_s = 0.0;      // while it moves (trimmed to land on the layer)
  std::int64_t lid_wait_chunks = 0;   // chunks it waited for the bed under it
  double lid_peak_pressure_Pa = 0.0;  // the most it carried, over the container's area
  // specimen.target_porosity: the making's friction as a share of the deposition's (lowered by
  // kMakingFrictionStep each time the bed under the lid has not yielded for kLidStallSeconds),
  // and the chunks the lid has waited at the present share.
  double making_friction_scale = 1.0;
  std::int64_t lid_stall_chunks = 0;
  // Validity, measured during the compression.
  int plate_pebbles = -1;        // pebbles on the plate at the validity strain
  double floor_share_max = 0.0;  // largest rise of one pebble's floor force / plate
  double floor_share_strain_percent = 0.0;
  double test_max_overlap_fraction = 0.0;
  double first_contact_penetration_m = -1.0;  // where the plate first touched a pebble
  std::vector<double> floor_force_at_rest;    // per clump, at the compression's start, N
  // Compression.
  int plate = -1;
  double plate_start_z_m = 0.0;  // bottom face of the plate at zero penetration
  std::int64_t compress_start_step = 0;
  std::int64_t compress_steps = 0;  // to the final strain
  std::int64_t record_steps = 1;    // steps per row of the curve
  std::size_t next_checkpoint = 0;  // index into options.checkpoints_percent
  // The quasi-static plate (plate.control): the penetration at the last row's end, m, and the
  // speed the plate last moved at, m/s.
  double penetration_m = 0.0;
  double plate_velocity_m_s = 0.0;
  std::vector<CurveRow> rows;
  std::vector<ContactForceSummary> table;

  SpecimenReport specimen;
  fs::path specimen_source;  // the folder of the specimen pressed here (FromSpecimen), or empty
  double dt_soft = 0.0, dt_test = 0.0;
  std::vector<std::string> warnings;
  std::vector<std::pair<std::string, double>> timings;
  // Per stage, the scene's counters summed over its rounds (this session).
  std::vector<std::pair<std::string, StepStatistics>> stage_statistics;
  std::chrono::steady_clock::time_point last_checkpoint_wall = std::chrono::steady_clock::now();
  std::int64_t last_checkpoint_step = 0;

  // Walls: floor, x = 0, x = L, y = 0, y = W (planes; the sides reach above the rim so that the
  // rain falls into the box), then the plate (a box) once the compression starts.
  static constexpr int kFloor = 0;

  // The pebbles' mean volume-equivalent diameter: over the templates (uniform draw), or the
  // mass-weighted mean of the size table's classes.
  double MeanDiameter() const;

  SceneOptions MakeSceneOptions() const;

  // The law between pebbles and the container or the plate, at the test's stiffness.
  ContactProperties WallContact() const;

  void BuildEmptyScene();

  double BulkVolume() const {
    return options.container_length_m * options.container_width_m * options.layer_thickness_m;
  }

  double HighestSphereTop() const;
  // The highest sphere top of each clump, m, in clump order.
  std::vector<double> ClumpTops() const;
  // The bed's weight per area at the floor, density x 0.6 x g x layer (porosity 0.4), Pa.
  double OverburdenPressure() const;

  // One clump's template and scale, as the config's draw says.
  std::pair<int, double> Draw();

  // The largest clump the draw can produce (bounding diameter, m).
  double LargestClumpDiameter() const;

  // The insertion layer's thickness: deposition.region_height_m, or 1.25 x the largest clump
  // where that does not fit in it (large size ratios).
  double RegionHeight() const;

  // Fills the insertion layer above the bed with clumps that overlap neither each other nor
  // anything already there (bounding spheres), until the round's volume is rained or the layer
  // is full. Returns the number inserted.
  int InsertBatch();

  // The highest clump centroid: the batch has fallen when it is below the batch's layer.
  double HighestCentroid() const;

  double MaxSpeed() const;

  bool Settled() const;

  // The settle before the plate moves is held to the test's equilibrium (PFC practice: a mean
  // ratio of 1e-4 to 1e-5), the others to the looser limit that ends a stage of the making.
  double UnbalancedLimit() const;

  // Restart files are written only where a loop would start its next turn (after its
  // decisions), so that a resumed run takes the same decisions on the same steps.
  void StepChunk(int n) { scene.Step(n); }

  void Notify(double fraction) {
    if (hooks.on_chunk) hooks.on_chunk(StageName(stage), fraction, scene.step_count());
  }

  void RunRain();

  // Settles until both criteria hold (checked every chunk) or the time limit passes.
  void RunSettle(Stage next);

  void RunLevel();

  double LidPressure() const;

  double LidMaxPressure() const;

  // The lid would press harder than its limit: the pebbles it touches that stand above the
  // layer by their centroid go (or, if none does, the one standing highest), as a screed
  // strikes off what it cannot push into the bed.
  void StrikeOffUnderLid();

  void RunLidDown();

  bool TargetPorosity() const { return options.target_porosity > 0.0; }

  // The friction the bed is being made at, between pebbles and at the walls.
  double MakingFriction() const { return making_friction_scale * options.deposition_friction; }
  double MakingWallFriction() const {
    return making_friction_scale * options.deposition_wall_friction;
  }

  // The lid has stalled on a bed that does not yield (specimen.target_porosity): the making's
  // friction, pebbles' and walls', lowered by kMakingFrictionStep (to 0 below
  // kLeastMakingFriction).
  void LowerMakingFriction();

  void RunStiffen();

  double PlateSpeed() const { return options.plate_speed_mm_per_min / 60000.0; }

  void StartCompression();

  bool QuasiStatic() const { return options.plate_control == PlateControl::kQuasiStatic; }

  std::int64_t CheckpointStep(std::size_t i) const;

  double CheckpointPenetration(std::size_t i) const {
    return options.checkpoints_percent[i] / 100.0 * options.layer_thickness_m;
  }

  double FinalPenetration() const {
    return options.final_strain_percent / 100.0 * options.layer_thickness_m;
  }

  // The constant plate's penetration after `j` steps of the compression.
  double Penetration(std::int64_t j) const;

  // The next row of the curve, from step `j` of the compression: to the next row's strain or
  // checkpoint, at the constant speed, or (quasi_static) at the speed QuasiStaticSpeed picks
  // trimmed to land on it in a whole number of steps.
  PlateRow PlanRow(std::int64_t j) const;

  // The quasi-static plate's speed for the next row (PlateControl), from the last row.
  double QuasiStaticSpeed() const;

  // Whether the plate, at step j of the compression, has reached checkpoint i; the final
  // strain.
  bool CheckpointReached(std::size_t i, std::int64_t j) const;
  bool Finished(std::int64_t j) const;

  // The weight of the bed under the plate's footprint (at porosity 0.4), N: below it the
  // floor's forces are the bed's own weight more than anything the plate adds.
  double FootprintWeight() const;

  // A column from plate to floor: the largest rise of one pebble's floor force since the
  // plate started, against the plate's force now (once the plate carries more than the weight
  // of the bed under it).
  void CheckColumn(const std::vector<ContactRecord>& contacts, double plate_force_N);

  void MicroAnalysis(double strain, double plate_force_N);

  void RunCompression();

  double KineticEnergy() const;

  void WriteCurve() const;

  void EndStage(Stage next);

  // --- restart files -------------------------------------------------------------------------

  fs::path CheckpointDir() const { return run / "checkpoint"; }

  json DriverState() const;

  // `whole`: the configuration must be the run's own (a resume); else only what makes the
  // specimen (FromSpecimen).
  void LoadDriverState(const json& j, const fs::path& file, bool whole = true);

  json LibraryFingerprint() const;

  json OptionsFingerprint() const;

  // What decides the specimen up to its saving (SaveSpecimen): everything but the test's
  // friction, the plate, the compression's records and the verdict's limits.
  static json SpecimenFingerprint(const CompressionTestOptions& o);

  // The restart files (scene.bin, driver.json) into `dir`, replaced by renames.
  void WriteRestartFiles(const fs::path& dir) const;

  // The driver's state and the scene from `dir`'s restart files; without them, an error naming
  // `named` with `missing`. `whole` as LoadDriverState's.
  void ReadRestartFiles(const fs::path& dir,
                        const fs::path& named,
                        std::string_view missing,
                        bool whole);

  // The bed as made, before the test's friction: specimen/ (FromSpecimen).
  void SaveSpecimen() const;

  // Scene and driver state go into a new folder that replaces the old one by renames, so a kill
  // at any moment leaves one complete checkpoint (checkpoint/ or, between the renames,
  // checkpoint.old/).
  void WriteCheckpoint();

  void MaybeCheckpoint();

  void ReadCheckpoint();

  CompressionTestSummary Summary() const;
  // The run folder's metadata.json (run_metadata.cc).
  RunMetadata Metadata(const CompressionTestSummary& summary) const;
};

}  // namespace pebbledem::solver
