#pragma once
// The open-top box compression test (paper, sections 2.2 and 3) on a clump library, from the
// empty container to the pressure-strain curve and the micro-analysis at the strain
// checkpoints, writing a run folder (design.md, "Run folder"):
//
//   CompressionTest test(options, library, run_folder);   // or CompressionTest::Resume(...)
//   const CompressionTestSummary summary = test.Run();
//
// Stages: rain (clumps appear without overlap at random positions and orientations in a layer
// above the bed, in batches, and fall; softer springs and a larger step if
// deposition_stiffness_factor < 1) -> settle -> rain again while the settled surface is below
// the layer (a margin above it for the lid) -> level (specimen.levelling: by default the
// clumps whose centroid is above the layer are removed and a lid comes down to the layer height,
// is held while the bed settles and is taken away) -> settle -> the test's stiffness -> settle
// -> the plate moves down from the levelled surface to the final strain. The run's validity
// (pebbles on the plate, a column to the floor, overlaps, the inertial number) is in the
// summary.
//
// Restart files (checkpoint/) are written before the first step, at every stage end, at every
// strain checkpoint, every checkpoint_interval_s of wall-clock time and every
// checkpoint_every_steps steps; a run stopped at any step resumes (from the start if it was
// stopped before its first stage ended) and gives the same bits as one that was never stopped.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "pebbledem/clump/clump.h"
#include "pebbledem/core/metadata.h"
#include "pebbledem/solver/compression_config.h"

namespace pebbledem::solver {

// The specimen as it stands before the plate moves.
struct SpecimenReport {
  int clumps = 0;
  int spheres = 0;
  int clumps_removed_by_levelling = 0;
  double surface_mean_m = 0.0;  // mean over a grid of the highest sphere top in each cell
  double surface_max_m = 0.0;
  // Voids by voxel count. porosity: the interior, one mean diameter away from the side walls,
  // the floor and the layer's top (the stated definition; walls loosen the packing next to
  // them). porosity_layer: the whole layer [0, L] x [0, W] x [0, min(layer, surface_mean)].
  double porosity = 0.0;
  double porosity_layer = 0.0;
  // true when `porosity` is the interior's; false when the bed has none (a layer or box under
  // two mean diameters) and `porosity` is the whole layer's.
  bool porosity_interior = true;
  // 1 - (volume of the pebbles) / (container area x layer thickness): what a laboratory weighs
  // into the box, the figure specimen.target_porosity sets.
  double porosity_bulk = 0.0;
  // The friction the bed was made at, pebbles' and walls' (the deposition's, or lower where
  // specimen.target_porosity needed the bed to yield under the lid).
  double making_friction = 0.0;
  double making_wall_friction = 0.0;
  double coordination_number = 0.0;  // clump-clump contacts (distinct pairs) per clump
  double mass_kg = 0.0;
  double floor_force_over_weight = 0.0;  // at rest: what the floor carries of the bed's weight
  double walls_force_over_weight = 0.0;  // floor and side walls together: 1 at equilibrium
  double max_overlap_fraction = 0.0;     // largest overlap / smaller radius
  double mean_overlap_fraction = 0.0;    // over the active contacts
  double mean_diameter_m = 0.0;          // volume-equivalent, over the clumps
  // The surface under the plate's footprint (cells of a mean diameter, highest sphere top).
  double surface_mean_under_plate_m = 0.0;
  double surface_std_under_plate_m = 0.0;
  double lid_peak_pressure_kPa = 0.0;  // levelling by the lid: the most it carried
  double plate_zero_m = 0.0;           // the plate's bottom face at zero strain
  double plate_gap_m = 0.0;            // from the layer height down to the plate's zero
};

struct CompressionTestSummary {
  SpecimenReport specimen;
  double peak_pressure_kPa = 0.0;
  double final_pressure_kPa = 0.0;
  // (v / layer) d_mean sqrt(density / p), p the mean pressure of the second half of the
  // strain: quasi-static below compression.max_inertial_number (1e-3 by default); infinite
  // where the plate carried no load over that half (no pressure: nothing was measured).
  double inertial_number = 0.0;
  bool quasi_static = true;
  double time_step_deposition_s = 0.0;
  double time_step_test_s = 0.0;
  std::int64_t steps = 0;
  // Validity (design.md, the protocol): valid, or each reason why not.
  bool valid = false;
  std::vector<std::string> invalid_reasons;
  int plate_pebbles = 0;                // on the plate at validity.plate_pebbles_strain
  double floor_pebble_share_max = 0.0;  // one pebble's floor-force rise / plate force
  double floor_pebble_share_strain_percent = 0.0;
  double max_overlap_fraction = 0.0;         // during the compression
  double first_contact_penetration_mm = -1;  // below the plate's zero; -1: never touched
  // The yardstick (bearing_capacity.h): Vesic's capacity of the plate on the surface of this
  // bed, its unit weight from the reported porosity, at the friction angles of loose and dense
  // rounded gravel, 30 and 40 degrees; and the angle at which it equals the peak pressure.
  double unit_weight_kN_m3 = 0.0;
  double bearing_capacity_30_kPa = 0.0;
  double bearing_capacity_40_kPa = 0.0;
  double peak_friction_angle_deg = 0.0;  // NaN for a peak of 0
  std::vector<std::string> warnings;
  // (stage, wall-clock seconds, summed over its rounds) in the order they first ran, this
  // session only.
  std::vector<std::pair<std::string, double>> timings_s;
  // Where each stage's time went (this session only), in the order the stages first ran: a
  // line each for metadata.json, as "N steps, N neighbour rebuilds, N candidate pairs at the
  // end (N in contact); neighbours N %, contacts N %, motion N %, other N %".
  std::vector<std::pair<std::string, std::string>> solver_profile;
  // Every choice the paper does not state, one sentence each, for metadata.json.
  std::vector<std::string> assumptions;
};

// "the first contact came X mm below the plate's zero", or, for a plate that touched no pebble
// (first_contact_penetration_mm < 0), that it touched none.
std::string FirstContactText(double first_contact_penetration_mm);

// "Vesic's bearing capacity of the plate on this bed: A kPa at 30 degrees, B at 40 ...; the
// peak is a friction angle of C degrees", the console's and the report's line.
std::string BearingCapacityText(const CompressionTestSummary& summary);

// What a caller may watch. `on_chunk` runs after every few hundred steps with the stage and the
// scene's step count; an exception thrown from it stops the run there, as a kill would (the
// restart files are whatever was last written).
struct CompressionTestHooks {
  std::function<void(std::string_view stage, double stage_fraction, std::int64_t step)> on_chunk;
};

// Who runs a test, for its run folder's metadata.json: the command line, the threads and the
// configuration's text. A program that gives none gets a metadata.json with its own thread
// count, no command line and no configuration text (its config.toml is its own to write).
struct RunInvocation {
  std::vector<std::string> arguments;
  int threads = 0;  // 0: OpenMP's
  std::string config_toml;
};

// The fields every compression test's metadata.json starts with (the embedded solver's, a
// LIGGGHTS run's, the demo's): the command "simulate", who ran it, the seed, the threads
// (OpenMP's where the invocation gives none) and the configuration's text.
RunMetadata SimulateMetadata(const CompressionTestOptions& options,
                             const RunInvocation& invocation);

class CompressionTest {
 public:
  // A new run in `run_folder` (created if needed). Throws pebbledem::Error for an empty library.
  CompressionTest(const CompressionTestOptions& options,
                  const clump::Library& library,
                  std::filesystem::path run_folder,
                  CompressionTestHooks hooks = {});
  // Continues from `run_folder`/checkpoint. Throws pebbledem::Error naming the file if there is
  // no checkpoint, or it was written for another library or configuration.
  static CompressionTest Resume(const CompressionTestOptions& options,
                                const clump::Library& library,
                                std::filesystem::path run_folder,
                                CompressionTestHooks hooks = {});
  // A new run in `run_folder` that presses the specimen another run prepared
  // (`specimen_folder`: that run's specimen/, written when its bed was made, before the
  // test's friction was set): the test's friction and wall friction set, the last settle, the
  // plate, as that run did. With the same configuration it gives that run's bits; the plate's
  // keys, the friction, the compression's and the verdict's keys may differ. Throws
  // pebbledem::Error naming the file if the specimen was made for another library or by
  // another configuration of its making (the container, the gravel, the rain, the levelling,
  // the stiffness, the seed...).
  static CompressionTest FromSpecimen(const CompressionTestOptions& options,
                                      const clump::Library& library,
                                      const std::filesystem::path& specimen_folder,
                                      std::filesystem::path run_folder,
                                      CompressionTestHooks hooks = {});
  ~CompressionTest();
  CompressionTest(CompressionTest&&) noexcept;
  CompressionTest& operator=(CompressionTest&&) noexcept;

  // Who runs it (the metadata's command line, threads and configuration).
  void SetInvocation(RunInvocation invocation);

  // Runs the remaining stages and writes the run folder's results, metadata.json last (the
  // specimen, the curve's summary, the verdict, the timings and assumptions; a folder with it
  // holds a finished run). Throws InstabilityError or pebbledem::Error; what was written before
  // stays.
  CompressionTestSummary Run();

  // True if `run_folder` holds the restart files of a run.
  static bool HasCheckpoint(const std::filesystem::path& run_folder);
  // A run's saved specimen (FromSpecimen), `run_folder`/specimen.
  static std::filesystem::path SpecimenFolder(const std::filesystem::path& run_folder);
  // True if two configurations make the same specimen (FromSpecimen accepts the one's for the
  // other).
  static bool SameSpecimen(const CompressionTestOptions& a, const CompressionTestOptions& b);

 private:
  struct Impl;
  explicit CompressionTest(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// The label of a strain checkpoint in file names: 1.13 -> "1.13".
// What a run will cost, from its configuration and library before anything is built: the
// pebbles rained (the bulk volume of the layer, overfilled, at the porosity guess, over the mean
// pebble's volume), their spheres, the test's time step (time_step_fraction of the rigid-body
// bound of the lightest, smallest pebble on the stiffest spring) and the compression's steps at
// the laboratory speed (the quasi-static plate may take fewer).
struct RunEstimate {
  double pebbles = 0.0;
  double spheres = 0.0;
  double time_step_s = 0.0;
  double compression_steps = 0.0;
  double mean_diameter_m = 0.0;  // of the mean pebble's volume, as rained (size_ratio applied)
};
RunEstimate EstimateRun(const CompressionTestOptions& options, const clump::Library& library);

// Limits above which `simulate` refuses a run unless told `--no-limits`: a run that would never
// end on this kind of machine (kn = 1e15 N/m, a density of 1e-6 kg/m3, a box of a cubic metre).
inline constexpr double kMaxRunSpheres = 5e6;
inline constexpr double kMaxCompressionSteps = 1e8;
// Empty when the estimate is within the limits, else why not, naming the keys to check; where the
// pebbles are outside 1 mm to 1 m (a library imported in the wrong unit), it says so too.
std::string EstimateBeyondLimits(const RunEstimate& estimate);

// The largest clump the draw can make: its template (an index into the library) and its
// bounding diameter (m) at the scale the draw gives it.
struct LargestClump {
  int template_index = -1;
  double diameter_m = 0.0;
};
LargestClump FindLargestClump(const CompressionTestOptions& options, const clump::Library& library);
// Empty when the largest clump fits the container (narrower than its length and width, as the
// rain asks of every clump it draws), else "specimen.size_ratio = V: expected ..." with the
// bound and the clump: `simulate` asks before it writes anything.
std::string ClumpsBeyondContainer(const CompressionTestOptions& options,
                                  const clump::Library& library);

std::string StrainLabel(double strain_percent);

}  // namespace pebbledem::solver
