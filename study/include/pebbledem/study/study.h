#pragma once
// Studies: sets of independent compression tests (paper, sections 3.1 and 3.2) made from one
// configuration file with one key varied, each run in its own run folder, run by a queue on the
// machine's cores, resumable.
//
//   Study study(config, folder, queue, executor);
//   std::vector<RunOutcome> runs = study.Execute({study.Spec("material.friction", "0.3", 1), ..});
//
// The study folder holds configs/<run>.toml (the configuration each run was given), runs/<run>/
// (the run folders of `pebbledem simulate`), logs/<run>.log and the tables the callers write.
// Running the same study again skips finished runs, resumes started ones from their restart
// files and starts the others; a run given another configuration than before is refused (the
// folder is another study's) unless `force`.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "pebbledem/core/config.h"
#include "pebbledem/study/curve.h"

namespace pebbledem::study {

// One run: the base configuration with `key` set to `value` and `seed`.
struct RunSpec {
  std::string name;   // "friction=0.3_seed1": the run folder's and config's name
  std::string key;    // dotted config key, e.g. material.friction
  std::string value;  // as written in TOML
  std::uint64_t seed = 1;
  double number = 0.0;  // the value as a number (NaN if it is not one)
};

// What the executor is asked to do: run the compression test with `config` into `folder`
// (continuing from its restart files if `resume`), output to `log`, with `threads` threads.
// A run whose configuration makes the same specimen as another run of the call (the same
// seed, a key of the test varied: the friction, the plate) presses that run's saved specimen
// (`specimen`, a run folder) rather than making its own.
struct RunRequest {
  std::filesystem::path config;
  std::filesystem::path folder;
  std::filesystem::path log;
  std::filesystem::path specimen;  // press this run's specimen; empty: make one
  bool resume = false;
  int threads = 1;
};
// Returns the exit code (0: the run finished). Called from several threads at once. In the
// command: `pebbledem simulate` in a child process; in tests, anything that writes a run folder.
using RunExecutor = std::function<int(const RunRequest&)>;

struct QueueOptions {
  int cores = 1;       // the machine's cores (or those the user gives the study)
  int jobs = 0;        // runs at once; 0: one per core. Threads per run: cores / jobs.
  bool force = false;  // start again runs whose configuration changed
};

struct RunOutcome {
  RunSpec spec;
  std::filesystem::path folder;
  bool finished = false;  // metadata.json written and the curve read
  bool skipped = false;   // it had finished before this invocation
  std::string error;      // why it did not finish (exit code, log, unreadable result)
  Curve curve;            // pressure_strain.csv
  double peak_kPa = 0.0;
  // The run's verdict (metadata.json "validity"; a run without one counts as not valid). A
  // study builds on valid runs only: the calibration's means and best value, the tables' means.
  bool valid = false;
  std::vector<std::string> invalid_reasons;
  // The run folder whose specimen it pressed; empty: it made its own.
  std::filesystem::path specimen_from;
  // The specimen's density and the friction it was made at (metadata.json's notes; NaN where
  // the run wrote none): a calibration's curves are of specimens of this density.
  double porosity_bulk = std::numeric_limits<double>::quiet_NaN();
  double porosity_interior = std::numeric_limits<double>::quiet_NaN();
  double making_friction = std::numeric_limits<double>::quiet_NaN();
  // The friction angle whose Vesic bearing capacity is the peak (the run's yardstick).
  double peak_friction_angle_deg = std::numeric_limits<double>::quiet_NaN();
};

// Called as runs end: (outcome, runs ended so far, runs of this call).
using RunObserver = std::function<void(const RunOutcome&, int done, int total)>;

class Study {
 public:
  // Reads and validates `base_config` (throws pebbledem::Error naming the file and key).
  Study(std::filesystem::path base_config,
        std::filesystem::path folder,
        QueueOptions queue,
        RunExecutor executor,
        RunObserver observer = {});

  const std::filesystem::path& folder() const { return folder_; }
  // The base configuration's seed (used when a study names no seeds).
  std::uint64_t base_seed() const { return base_seed_; }
  const std::filesystem::path& base_config() const { return base_config_; }

  // Sets `key` = `value` in the base configuration of every run (the command's --set), before
  // the varied key. Throws pebbledem::Error if the result is not a valid configuration.
  void SetBase(const std::string& key, const std::string& value);

  // A run of the base configuration with `key` = `value` and `seed`. Throws pebbledem::Error
  // naming the key and value if the result is not a valid configuration.
  RunSpec Spec(const std::string& key, const std::string& value, std::uint64_t seed) const;

  // Sets deposition.friction and deposition.wall_friction to the base configuration's values
  // where it does not give them (they follow material.friction by default), so that a sweep of
  // material.friction presses one specimen per seed.
  void FixSpecimenFriction();

  // Writes every run's configuration (all are checked before any starts), then runs those not
  // finished, `jobs` at a time; a run that fails is reported in its outcome and the others go
  // on. Runs that make the same specimen (solver's SameSpecimen) share one: the first makes it,
  // the others press it once it is made (or make their own if it failed). Outcomes in the order
  // of `specs`.
  std::vector<RunOutcome> Execute(const std::vector<RunSpec>& specs);

 private:
  ConfigReader Config(const RunSpec& spec) const;
  std::string ConfigText(const RunSpec& spec) const;
  // The text of `config`, the run's configuration with its options loaded (defaults filled in).
  std::string ConfigText(const RunSpec& spec, const ConfigReader& config) const;

  std::filesystem::path base_config_;
  std::filesystem::path folder_;
  QueueOptions queue_;
  RunExecutor executor_;
  RunObserver observer_;
  std::uint64_t base_seed_ = 1;
  std::vector<std::pair<std::string, std::string>> base_overrides_;
};

// "0.3" -> 0.3; "top" -> NaN.
double ParseNumber(std::string_view text);
// A list "0.1,0.2,0.3" or a range "0.1:0.5:0.1" (from:to:step, both ends included) as TOML
// values. Throws pebbledem::Error naming `option` if it is neither.
std::vector<std::string> ParseValues(std::string_view option, std::string_view text);
std::vector<std::uint64_t> ParseSeeds(std::string_view option, std::string_view text);
// "KEY=VALUE" (spaces around either trimmed). Throws pebbledem::Error naming `option` otherwise.
std::pair<std::string, std::string> ParseSetting(std::string_view option, std::string_view text);

// --- friction calibration (paper, section 3.1) ---

struct CalibrationOptions {
  std::string key = "material.friction";
  std::vector<std::string> values;   // the sweep
  std::vector<std::uint64_t> seeds;  // empty: the configuration's seed
  int refine_steps = 0;              // golden-section steps on the mean RMSE after the sweep
  double grid_step_percent = 0.01;
};

struct CalibrationPoint {
  double friction = 0.0;
  std::vector<RunOutcome> runs;  // one per seed
  std::vector<double> rmse_kPa;  // each run's against the reference (NaN: did not finish)
  double mean_rmse_kPa = 0.0;    // over the seeds whose run finished and is valid (NaN: none)
  int invalid_runs = 0;          // finished, but not valid: left out of the means
  double mean_peak_kPa = 0.0;
  bool refinement = false;  // added by the refinement, not the sweep
};

struct CalibrationResult {
  std::vector<CalibrationPoint> points;  // sweep order, then the refinement's
  std::size_t best = 0;                  // the point of least mean RMSE
  // The friction of least RMSE for each seed alone, and their spread.
  std::vector<double> best_per_seed;
  double best_per_seed_mean = 0.0;
  double best_per_seed_std = 0.0;
  std::vector<std::string> failures;  // runs that did not finish
  std::vector<std::string> invalid;   // runs that finished but are not valid, and why
  // The best value is the sweep's lowest or highest: the minimum may lie outside the sweep.
  bool best_at_sweep_end = false;
};

CalibrationResult Calibrate(Study& study,
                            const ReferenceCurve& reference,
                            const CalibrationOptions& options);
// calibration.csv (friction, seed, rmse_kPa, peak_kPa, run), calibration_summary.csv (per
// friction), coefficients.csv (eq. (5) of each curve and the reference), calibration.json, and,
// against the paper, comparison.csv and comparison.md.
void WriteCalibration(const Study& study,
                      const ReferenceCurve& reference,
                      const CalibrationOptions& options,
                      const CalibrationResult& result);

// --- one-key studies (the size study of section 3.2, and any other key) ---

struct SweepOptions {
  std::string key;  // "specimen.size_ratio" for the size study
  std::vector<std::string> values;
  std::vector<std::uint64_t> seeds;                       // empty: the configuration's seed
  std::vector<double> strains_percent{3.39, 4.52, 5.65};  // PDFs and directions collected here
};

std::vector<RunOutcome> RunSweep(Study& study, const SweepOptions& options);
// study.csv (key, seed, peak_kPa, run), study_contact_forces.csv (Table 2 of every run),
// study_force_pdf.csv and study_directions.csv at the chosen strains, study_curves.csv; for the
// size study also comparison.csv and comparison.md against the paper.
void WriteSweep(const Study& study,
                const SweepOptions& options,
                const std::vector<RunOutcome>& outcomes);

// The paper's size study (section 3.2, Figure 19): the peak pressure at each size ratio, as
// {ratio, peak kPa}.
std::vector<std::pair<double, double>> PaperSizeStudyPeaks();

// The short name of a key in file and run names: "material.friction" -> "friction".
std::string ShortKey(std::string_view key);

}  // namespace pebbledem::study
