// `pebbledem calibrate` and `pebbledem study`: the study library's runs, each one
// `pebbledem simulate` in a child process (a crash or a bad run stops that run only), with
// their output in the study's logs/.

#include <unistd.h>

#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "cli.h"
#include "commands.h"
#include "pebbledem/core/error.h"
#include "pebbledem/core/metadata.h"
#include "pebbledem/core/process.h"
#include "pebbledem/study/curve.h"
#include "pebbledem/study/study.h"

namespace pebbledem::app {
namespace fs = std::filesystem;

namespace {

fs::path SelfExecutable() {
  std::array<char, 4096> buffer{};
  const ssize_t n = ::readlink("/proc/self/exe", buffer.data(), buffer.size() - 1);
  if (n <= 0) throw Error("cannot find this program's own path (/proc/self/exe)");
  return fs::path(std::string(buffer.data(), static_cast<std::size_t>(n)));
}

// `pebbledem --threads T simulate CONFIG -o RUN [--specimen FROM]` (or `simulate --resume
// RUN`) as a child
// process with stdout and stderr appended to the run's log; returns its exit code.
study::RunExecutor ChildProcessExecutor() {
  const std::string self = SelfExecutable().string();
  return [self](const study::RunRequest& r) {
    std::vector<std::string> args = {self, "--threads", std::to_string(r.threads), "simulate"};
    if (r.resume) {
      args.insert(args.end(), {"--resume", r.folder.string()});
    } else {
      args.insert(args.end(), {r.config.string(), "-o", r.folder.string()});
      if (!r.specimen.empty()) args.insert(args.end(), {"--specimen", r.specimen.string()});
    }
    const int rc = RunProgram({.arguments = args, .log = r.log, .append = true});
    if (rc == -1) throw Error(fmt::format("cannot start {}", self));
    return rc;
  };
}

study::RunObserver LogEachRun() {
  return [](const study::RunOutcome& o, int done, int total) {
    if (o.finished) {
      spdlog::info("[{}/{}] {}: peak {:.3g} kPa{}",
                   done,
                   total,
                   o.spec.name,
                   o.peak_kPa,
                   o.skipped ? " (finished before: kept)" : "");
    } else {
      spdlog::error("[{}/{}] {}: failed: {}", done, total, o.spec.name, o.error);
    }
  };
}

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void WriteStudyMetadata(const Context& ctx,
                        const StudyCommandOptions& options,
                        const std::string& command,
                        double seconds,
                        std::vector<std::pair<std::string, NoteValue>> notes) {
  RunMetadata meta;
  meta.command = command;
  meta.arguments = ctx.arguments;
  meta.threads = ctx.threads;
  meta.timings_s = {{"total", seconds}};
  notes.emplace_back("base_config", fs::absolute(options.config).lexically_normal().string());
  notes.emplace_back("jobs",
                     options.jobs > 0 ? NoteValue(options.jobs) : NoteValue("one per core"));
  meta.notes = std::move(notes);
  meta.assumptions = {
      "each run is `pebbledem simulate` on configs/<run>.toml in its own process; the runs are "
      "independent, so their order and the number at once do not change any result"};
  WriteRunMetadata(options.output / "metadata.json", meta);
}

// The study of `options`: runs as child processes, logged as they end, with every --set applied.
study::Study MakeStudy(const Context& ctx, const StudyCommandOptions& options) {
  study::Study s(options.config,
                 options.output,
                 {ctx.threads, options.jobs, options.force},
                 ChildProcessExecutor(),
                 LogEachRun());
  for (const std::string& set : options.sets) {
    const auto [key, value] = study::ParseSetting("--set", set);
    s.SetBase(key, value);
  }
  return s;
}

int ReportFailures(const std::vector<std::string>& failures, std::size_t total) {
  if (failures.empty()) return 0;
  spdlog::error("{} of {} runs did not finish:", failures.size(), total);
  for (const auto& f : failures) spdlog::error("  {}", f);
  return 1;
}

}  // namespace

int RunCalibrate(const Context& ctx, const StudyCommandOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const study::ReferenceCurve reference = study::LoadReference(options.reference);
  study::CalibrationOptions cal;
  cal.values = study::ParseValues("--friction", options.values);
  if (!options.seeds.empty()) cal.seeds = study::ParseSeeds("--seeds", options.seeds);
  cal.refine_steps = options.refine_steps;
  study::Study s = MakeStudy(ctx, options);
  spdlog::info(
      "calibrating {} against {} ({:.2f} - {:.2f} % strain): {} values x {} seeds{}",
      cal.key,
      reference.name,
      reference.min_strain_percent,
      reference.max_strain_percent,
      cal.values.size(),
      cal.seeds.empty() ? 1 : cal.seeds.size(),
      cal.refine_steps > 0 ? fmt::format(", then {} refinement steps", cal.refine_steps) : "");
  const study::CalibrationResult result = study::Calibrate(s, reference, cal);
  study::WriteCalibration(s, reference, cal, result);

  fmt::print("friction   mean RMSE (kPa)   mean peak (kPa)\n");
  for (const auto& p : result.points) {
    fmt::print("{:<10.4g} {:<17.4g} {:.4g}{}\n",
               p.friction,
               p.mean_rmse_kPa,
               p.mean_peak_kPa,
               p.refinement ? "   (refinement)" : "");
  }
  if (!result.invalid.empty()) {
    spdlog::warn(
        "{} runs finished but are not valid, and are left out of the means and the best "
        "value:",
        result.invalid.size());
    for (const auto& r : result.invalid) spdlog::warn("  {}", r);
  }
  const auto& best = result.points.at(result.best);
  if (!std::isfinite(best.mean_rmse_kPa)) {
    spdlog::error("no friction of the sweep has a valid finished run: there is no best value");
  }
  fmt::print("best friction {:.4g}: RMSE {:.3f} kPa against {}; per seed {:.4g} +- {:.2g}\n",
             best.friction,
             best.mean_rmse_kPa,
             reference.name,
             result.best_per_seed_mean,
             result.best_per_seed_std);
  if (result.best_at_sweep_end) {
    spdlog::warn(
        "the least RMSE is at the end of the sweep ({:.4g}): the best friction may lie beyond it; "
        "widen --friction",
        best.friction);
  }
  fmt::print(
      "wrote {0}/calibration.csv, calibration_summary.csv, coefficients.csv, "
      "calibration.json, comparison.md\n",
      options.output.string());
  std::size_t total = 0;
  for (const auto& p : result.points) total += p.runs.size();
  WriteStudyMetadata(ctx,
                     options,
                     "calibrate",
                     SecondsSince(start),
                     {{"reference", reference.name},
                      {"best_friction", best.friction},
                      {"best_mean_rmse_kPa", best.mean_rmse_kPa},
                      {"runs", total},
                      {"failed_runs", result.failures.size()}});
  return ReportFailures(result.failures, total);
}

int RunStudy(const Context& ctx, const StudyCommandOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  study::SweepOptions sweep;
  sweep.key = options.key == "size" ? "specimen.size_ratio" : options.key;
  sweep.values =
      study::ParseValues(options.key == "size" ? "--ratios" : "--values", options.values);
  if (!options.seeds.empty()) sweep.seeds = study::ParseSeeds("--seeds", options.seeds);
  study::Study s = MakeStudy(ctx, options);
  spdlog::info("study of {}: {} values x {} seeds",
               sweep.key,
               sweep.values.size(),
               sweep.seeds.empty() ? 1 : sweep.seeds.size());
  const std::vector<study::RunOutcome> outcomes = study::RunSweep(s, sweep);
  study::WriteSweep(s, sweep, outcomes);

  fmt::print("{:<14} seed   peak (kPa)\n", study::ShortKey(sweep.key));
  std::vector<std::string> failures;
  for (const auto& o : outcomes) {
    fmt::print("{:<14} {:<6} {}\n",
               o.spec.value,
               o.spec.seed,
               !o.finished ? std::string("failed")
               : o.valid   ? fmt::format("{:.4g}", o.peak_kPa)
                           : fmt::format("{:.4g} (not valid: left out of the means)", o.peak_kPa));
    if (!o.finished) failures.push_back(o.spec.name + ": " + o.error);
  }
  fmt::print(
      "wrote {0}/study.csv, study_summary.csv, study_curves.csv, study_contact_forces.csv, "
      "study_force_pdf.csv, study_directions.csv{1}\n",
      options.output.string(),
      sweep.key == "specimen.size_ratio" ? ", comparison.md" : "");
  WriteStudyMetadata(
      ctx,
      options,
      "study",
      SecondsSince(start),
      {{"key", sweep.key}, {"runs", outcomes.size()}, {"failed_runs", failures.size()}});
  return ReportFailures(failures, outcomes.size());
}

Subcommand AddCalibrateCommand(CLI::App& app) {
  auto o = std::make_shared<StudyCommandOptions>();
  o->values = "0.1:0.7:0.15";
  auto* cmd = app.add_subcommand(
      "calibrate", "Sweep the friction coefficient against a laboratory pressure-strain curve");
  cmd->add_option("CONFIG", o->config, "Run configuration (TOML)")->required();
  cmd->add_option("-o,--output", o->output, "Study folder to write")->required();
  cmd->add_option("--reference",
                  o->reference,
                  "Reference curve: paper (Table 1, laboratory), a CSV of strain_percent and "
                  "pressure_kPa, or a TOML with eq. (5) coefficients")
      ->capture_default_str();
  cmd->add_option("--friction", o->values, "Friction values: a list a,b,c or FROM:TO:STEP")
      ->capture_default_str();
  cmd->add_option("--seeds", o->seeds, "Seeds, each value run with each (default: CONFIG's)");
  cmd->add_option("--refine",
                  o->refine_steps,
                  "Golden-section evaluations on the mean RMSE after the sweep (0: none)")
      ->check(NumberFrom(0.0, true))
      ->capture_default_str();
  cmd->add_option("--jobs", o->jobs, "Runs at once (0: one per core)")
      ->check(NumberFrom(0.0, true))
      ->capture_default_str();
  cmd->add_flag("--force", o->force, "Run again runs whose configuration changed");
  cmd->add_option(
      "--set", o->sets, "KEY=VALUE in CONFIG for every run (e.g. deposition.friction=0.37)");
  return {cmd, [o](const Context& ctx) { return RunCalibrate(ctx, *o); }};
}

Subcommand AddStudyCommand(CLI::App& app) {
  auto o = std::make_shared<StudyCommandOptions>();
  auto ratios = std::make_shared<std::string>();
  auto* cmd = app.add_subcommand(
      "study", "Runs of the compression test over one varied key (size: the paper's size study)");
  cmd->add_option("KEY",
                  o->key,
                  "The varied config key, e.g. material.friction, or size (specimen.size_ratio)")
      ->required();
  cmd->add_option("CONFIG", o->config, "Run configuration (TOML)")->required();
  cmd->add_option("-o,--output", o->output, "Study folder to write")->required();
  auto* study_values =
      cmd->add_option("--values", o->values, "The key's values: a list a,b,c or FROM:TO:STEP");
  cmd->add_option("--ratios", *ratios, "study size: the size ratios (as --values)")
      ->excludes(study_values);
  cmd->add_option("--seeds", o->seeds, "Seeds, each value run with each (default: CONFIG's)");
  cmd->add_option("--jobs", o->jobs, "Runs at once (0: one per core)")
      ->check(NumberFrom(0.0, true))
      ->capture_default_str();
  cmd->add_flag("--force", o->force, "Run again runs whose configuration changed");
  cmd->add_option("--set", o->sets, "KEY=VALUE in CONFIG for every run");
  return {cmd, [o, ratios](const Context& ctx) {
            StudyCommandOptions options = *o;
            if (!ratios->empty()) options.values = *ratios;
            if (options.values.empty()) {
              spdlog::error("study: give the values with --values (or --ratios for study size)");
              return 1;
            }
            return RunStudy(ctx, options);
          }};
}

}  // namespace pebbledem::app
