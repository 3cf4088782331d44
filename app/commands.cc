#include "commands.h"
#include "cli.h"
#include "pebbledem/report/report.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <fstream>
#include <memory>
#include <optional>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "pebbledem/clump/clump.h"
#include "pebbledem/core/atomic_file.h"
#include "pebbledem/core/config.h"
#include "pebbledem/core/error.h"
#include "pebbledem/core/metadata.h"
#include "pebbledem/core/progress.h"
#include "pebbledem/liggghts/liggghts.h"
#include "pebbledem/solver/compression_config.h"
#include "pebbledem/solver/compression_test.h"

namespace pebbledem::app {
namespace fs = std::filesystem;

namespace {

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// Reads a library and logs each template that could not be read; the others go on.
clump::Library LoadLibraryReportingFailures(const fs::path& folder) {
  clump::Library lib = clump::ReadLibrary(folder);
  for (const auto& failure : lib.failures) spdlog::warn("skipped: {}", failure.message);
  spdlog::info("library {}: {} clump templates", folder.string(), lib.clumps.size());
  return lib;
}

std::string LibrarySummaryCsv(const clump::Library& lib, double density_kg_m3) {
  std::ostringstream csv;
  csv << "id,builder,spheres,volume_mm3,mass_g,bounding_radius_mm,length_mm,width_mm,height_mm\n";
  for (const auto& c : lib.clumps) {
    csv << fmt::format("{},{},{},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g}\n",
                       c.id,
                       c.builder,
                       c.spheres.size(),
                       c.volume_m3 * 1e9,
                       c.volume_m3 * density_kg_m3 * 1e3,
                       c.BoundingRadius() * 1e3,
                       c.dimensions_mm.length,
                       c.dimensions_mm.width,
                       c.dimensions_mm.height);
  }
  return csv.str();
}

}  // namespace

namespace {

// A name a run writes in its folder (simulate with either engine, and report on the run),
// with the temporary files of its atomic writes: what --force may remove, and all a folder may
// hold for a run to start there.
bool IsRunOutput(const fs::directory_entry& entry) {
  static const std::set<std::string> folders = {"checkpoint",
                                                "checkpoint.new",
                                                "checkpoint.old",
                                                "specimen",
                                                "specimen.new",
                                                "specimen.old",
                                                "vtk",
                                                "liggghts",
                                                "figures"};
  static const std::set<std::string> files = {"config.toml",
                                              "metadata.json",
                                              "specimen.json",
                                              "pressure_strain.csv",
                                              "contact_forces.csv",
                                              "specimen_clumps.csv",
                                              "porosity_profile.csv",
                                              "report.html"};
  const std::string name = entry.path().filename().string();
  if (entry.is_directory() && !entry.is_symlink()) return folders.count(name) > 0;
  if (!entry.is_regular_file() || entry.is_symlink()) return false;
  // contacts_3.39.csv, directions_..., force_pdf_...: a checkpoint's strain, digits.digits.
  const auto per_checkpoint = [&name] {
    for (std::string_view prefix : {"contacts_", "directions_", "force_pdf_"}) {
      if (!name.starts_with(prefix) || !name.ends_with(".csv")) continue;
      const std::string_view strain = std::string_view(name).substr(
          prefix.size(), name.size() - prefix.size() - std::string_view(".csv").size());
      const std::size_t dot = strain.find('.');
      const auto digits = [](std::string_view d) {
        return !d.empty() && d.find_first_not_of("0123456789") == std::string_view::npos;
      };
      return dot != std::string_view::npos && digits(strain.substr(0, dot)) &&
             digits(strain.substr(dot + 1));
    }
    return false;
  };
  // An atomic write's temporary file: .NAME.tmp-...
  const bool temporary =
      name.size() > 1 && name[0] == '.' && name.find(".tmp-") != std::string::npos;
  return files.count(name) > 0 || per_checkpoint() || temporary;
}

// Whether `run` holds a finished run: a metadata.json that simulate wrote.
bool HoldsFinishedRun(const fs::path& run) {
  std::ifstream in(run / "metadata.json");
  if (!in) return false;
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  return j.is_object() && j.contains("command") && j["command"] == "simulate";
}

// The folder -o names, before a new run writes there: a new or empty folder, or one that holds
// a run (`holds_run`: finished, or with restart files or a deck), which only --force replaces,
// removing the run's own files and nothing else. Any other folder with anything in it is
// refused, --force or not, naming its first entry: it is somebody's folder (even a file named as
// a run's, a config.toml of one's own, is not the program's to overwrite). The one exception:
// a folder holding only the config.toml this run would write (a run that failed before its
// first step, started again: a study retries such runs) is this run's own.
// Returns the earlier run's files, for the caller to set aside (RunFolderGuard) rather than
// remove, so that a new run refused on the way does not lose it.
std::vector<fs::path> PrepareRunFolder(const fs::path& run,
                                       bool force,
                                       bool holds_run,
                                       const std::string& config_text = {}) {
  if (!fs::exists(run)) return {};
  if (!fs::is_directory(run)) {
    throw Error::BadFile(run.string(), "is not a folder: -o names the run's folder");
  }
  std::vector<fs::path> ours;
  std::string first;
  int entries = 0;
  for (const auto& entry : fs::directory_iterator(run)) {
    const std::string name = entry.path().filename().string();
    if (first.empty() || name < first) first = name;
    if (IsRunOutput(entry)) ours.push_back(entry.path());
    ++entries;
  }
  if (!holds_run) {
    bool only_this_config = false;
    if (!config_text.empty() && entries == 1 && first == "config.toml") {
      std::ifstream in(run / "config.toml", std::ios::binary);
      std::ostringstream text;
      text << in.rdbuf();
      only_this_config = text.str() == config_text;
    }
    if (!first.empty() && !only_this_config) {
      throw Error::BadFile(run.string(),
                           fmt::format("holds '{}' and no run (no metadata.json that simulate "
                                       "wrote, no restart files): choose a new or empty folder "
                                       "for the run",
                                       first));
    }
    return {};
  }
  if (!force) {
    throw Error::BadFile(run.string(),
                         "holds a finished run; choose another folder or pass --force to "
                         "overwrite it");
  }
  return ours;
}

// A new run's folder as it was before the run, until Keep(): on an Error on the way (a user's
// mistake found once the run has begun) the destructor removes what the run wrote and puts back
// the earlier run that --force replaced, which waits meanwhile in a staging folder beside the
// run folder (StagedFolder). Keep() (the run finished) lets the earlier run go.
class RunFolderGuard {
 public:
  explicit RunFolderGuard(fs::path run)
      : run_(std::move(run)), existed_(fs::exists(run_)), folder_(fs::is_directory(run_)) {
    if (!folder_) return;  // none yet, or a file (PrepareRunFolder refuses it)
    for (const auto& entry : fs::directory_iterator(run_)) {
      before_.insert(entry.path().filename().string());
    }
  }
  ~RunFolderGuard() {
    if (kept_) return;
    try {
      if (!existed_) {
        fs::remove_all(run_);
      } else if (folder_) {
        for (const auto& entry : fs::directory_iterator(run_)) {
          const std::string name = entry.path().filename().string();
          if (before_.count(name) == 0 && IsRunOutput(entry)) fs::remove_all(entry.path());
        }
      }
      if (earlier_) earlier_->Commit(StagedFolder::Mode::kMerge);
    } catch (const std::exception& e) {
      spdlog::error("{}: could not restore the folder as it was: {}", run_.string(), e.what());
    }
  }
  RunFolderGuard(const RunFolderGuard&) = delete;
  RunFolderGuard& operator=(const RunFolderGuard&) = delete;

  // Moves the earlier run's files (PrepareRunFolder's list) aside.
  void SetAside(const std::vector<fs::path>& files) {
    if (files.empty()) return;
    earlier_.emplace(run_);
    for (const fs::path& p : files) {
      fs::rename(p, earlier_->path() / p.filename());
      before_.erase(p.filename().string());
    }
  }
  void Keep() { kept_ = true; }

 private:
  fs::path run_;
  bool existed_;
  bool folder_;
  std::set<std::string> before_;
  std::optional<StagedFolder> earlier_;  // uncommitted at the end: removed
  bool kept_ = false;
};

// One progress bar per stage of the test.
class StageProgress {
 public:
  explicit StageProgress(bool quiet) : quiet_(quiet) {}
  void operator()(std::string_view stage, double fraction) {
    if (quiet_) return;
    if (!bar_ || stage != stage_) {
      if (bar_) bar_->Finish();
      stage_ = std::string(stage);
      bar_ = std::make_unique<Progress>(stage_, "%", 100);
    }
    bar_->Set(static_cast<std::uint64_t>(std::clamp(100.0 * fraction, 0.0, 100.0)));
  }
  void Finish() {
    if (bar_) bar_->Finish();
  }

 private:
  bool quiet_;
  std::string stage_;
  std::unique_ptr<Progress> bar_;
};

}  // namespace

// `pebbledem simulate CONFIG --engine liggghts -o RUN`: the deck in RUN/liggghts/, LIGGGHTS run
// on it under mpirun, its output converted into RUN's files.
int RunSimulateLiggghts(const Context& ctx, const SimulateOptions& sim) {
  const auto start = std::chrono::steady_clock::now();
  if (sim.resume) {
    throw Error::BadFile(sim.run.string(),
                         "is a LIGGGHTS run: it cannot be resumed; run it again with --force");
  }
  const fs::path run = sim.run;
  const fs::path deck_folder = run / "liggghts";
  if (sim.convert_only && !fs::is_regular_file(deck_folder / "deck.json")) {
    throw Error::BadFile(deck_folder.string(),
                         "holds no deck (deck.json): write it with --deck-only, run it, then "
                         "convert");
  }
  ConfigReader config = ConfigReader::FromFile(sim.convert_only ? run / "config.toml" : sim.config);
  const solver::CompressionTestOptions options = solver::LoadCompressionTestOptions(config);
  const clump::Library lib = LoadLibraryReportingFailures(options.library);
  if (const std::string beyond = solver::ClumpsBeyondContainer(options, lib);
      !beyond.empty() && !sim.convert_only) {
    throw Error::BadFile(sim.config.string(), beyond);
  }
  if (sim.convert_only) {
    const liggghts::LiggghtsRun r = liggghts::ConvertOutput(deck_folder, options, run);
    fmt::print("converted {}: {} clumps, surface {:.1f} mm, peak pressure {:.2f} kPa\n",
               deck_folder.string(),
               r.clumps,
               1e3 * r.surface_mean_m,
               r.peak_pressure_kPa);
    return 0;
  }
  RunFolderGuard guard(run);
  guard.SetAside(
      PrepareRunFolder(run, sim.force, HoldsFinishedRun(run) || fs::exists(run / "liggghts")));
  fs::create_directories(run);
  WriteTextAtomically(run / "config.toml", config.EffectiveToml());
  const liggghts::DeckSummary deck = liggghts::WriteDeck(options, lib, deck_folder);
  guard.Keep();  // the deck is written: what LIGGGHTS does with it stays for the log's reader
  fmt::print(
      "deck: {} ({} templates, {} clumps to rain, {:.3f} kg; time steps {:.3g} s deposition, "
      "{:.3g} s test; {} plate steps)\n",
      deck.deck.string(),
      deck.templates,
      deck.clumps,
      deck.planned_mass_kg,
      deck.time_step_deposition_s,
      deck.time_step_test_s,
      deck.plate_steps);
  if (sim.deck_only) {
    fmt::print("run it with: cd {} && mpirun -np {} liggghts -in in.pebbledem\n",
               deck_folder.string(),
               sim.processes);
    return 0;
  }
  spdlog::info("running LIGGGHTS on {} MPI processes (output: {})",
               sim.processes,
               (deck_folder / "liggghts.out").string());
  const auto engine_start = std::chrono::steady_clock::now();
  liggghts::RunDeck(deck_folder, {.processes = sim.processes});
  const double engine_s = SecondsSince(engine_start);
  const liggghts::LiggghtsRun r = liggghts::ConvertOutput(deck_folder, options, run);

  liggghts::WriteRunMetadata(
      run,
      options,
      deck,
      r,
      {.arguments = ctx.arguments, .threads = sim.processes, .config_toml = config.EffectiveToml()},
      engine_s,
      SecondsSince(start));
  fmt::print(
      "specimen (LIGGGHTS): {} clumps ({} spheres, {:.3f} kg), surface {:.1f} mm (layer "
      "{:.1f} mm)\n",
      r.clumps,
      r.spheres,
      r.mass_kg,
      1e3 * r.surface_mean_m,
      1e3 * options.layer_thickness_m);
  fmt::print("compression to {:.2f} %: peak pressure {:.2f} kPa\n",
             options.final_strain_percent,
             r.peak_pressure_kPa);
  fmt::print(
      "wrote {}/pressure_strain.csv, contact_forces.csv and the micro-analysis at {} "
      "checkpoints (LIGGGHTS's own files in liggghts/)\n",
      run.string(),
      options.checkpoints_percent.size());
  return 0;
}

namespace {

// The deposition's friction follows material.friction (and its wall friction the walls') unless
// given: printed as comments where the configuration does not give them, so that a file started
// from the print keeps that link (a written value would freeze it at 0.37).
std::string CommentDerivedKeys(const ConfigReader& config, std::string text) {
  const std::size_t table = text.find("\n[deposition]\n");
  if (table == std::string::npos) return text;
  const char* wall_follows =
      config.Has("deposition.friction") ? "deposition.friction" : "material.wall_friction";
  for (const auto& [key, follows] :
       {std::pair{"friction", "material.friction"}, {"wall_friction", wall_follows}}) {
    if (config.Has(fmt::format("deposition.{}", key))) continue;
    // The table's end after the last insertion (the first comment lengthened it, and the wall
    // friction, the table's last key, fell beyond an end taken before: it was printed fixed).
    const std::size_t end = std::min(text.find("\n[", table + 1), text.size());
    const std::string line = fmt::format("\n{} = ", key);
    const std::size_t at = text.find(line, table);
    if (at == std::string::npos || at > end) continue;
    const std::size_t eol = text.find('\n', at + 1);
    text.insert(eol, fmt::format("  (follows {} unless set)", follows));
    text.insert(at + 1, "# ");
  }
  return text;
}

}  // namespace

std::string SimulateConfigText(const fs::path& config_path) {
  if (!config_path.empty()) {
    ConfigReader config = ConfigReader::FromFile(config_path);
    solver::LoadCompressionTestOptions(config);
    return fmt::format("# {} as `pebbledem simulate` uses it, every default filled in\n{}",
                       config_path.string(),
                       CommentDerivedKeys(config, config.EffectiveToml()));
  }
  ConfigReader config = ConfigReader::FromString("library = \"LIBRARY\"\n", "(the defaults)");
  solver::LoadCompressionTestOptions(config);
  std::string text = CommentDerivedKeys(config, config.EffectiveToml());
  // The library is the one key without a default: a placeholder, not this folder's LIBRARY.
  const std::string absolute = fs::absolute("LIBRARY").lexically_normal().string();
  const std::size_t at = text.find(absolute);
  if (at != std::string::npos) text.replace(at, absolute.size(), "PATH/TO/YOUR/LIBRARY");
  return "# Every key of `pebbledem simulate` with its default (the README's configuration table\n"
         "# says what each means); set library to your clump library's folder.\n" +
         text;
}

namespace {

// Ctrl-C or a kill stops a run at once (its restart files are whole at every moment); the
// handler only says how to go on, then dies of the signal as before. The line is made before
// the run starts: a handler may only write().
char g_stop_hint[2048];
std::size_t g_stop_hint_size = 0;

void SayHowToResume(int signal_number) {
  if (write(STDERR_FILENO, g_stop_hint, g_stop_hint_size) < 0) {
    // nothing to do: the process is going anyway
  }
  std::signal(signal_number, SIG_DFL);
  std::raise(signal_number);
}

void ArmStopHint(const fs::path& run) {
  const std::string hint = fmt::format(
      "\nstopped: `pebbledem simulate --resume {}` goes on from its last restart files\n",
      run.string());
  g_stop_hint_size = std::min(hint.size(), sizeof(g_stop_hint));
  std::copy_n(hint.data(), g_stop_hint_size, g_stop_hint);
  std::signal(SIGINT, SayHowToResume);
  std::signal(SIGTERM, SayHowToResume);
}

void DisarmStopHint() {
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
}

}  // namespace

int RunSimulate(const Context& ctx, const SimulateOptions& sim) {
  const fs::path specimen =
      sim.specimen.empty() ? fs::path() : solver::CompressionTest::SpecimenFolder(sim.specimen);
  if (!specimen.empty() && sim.engine != "embedded") {
    throw Error::BadValue("simulate",
                          "--specimen",
                          sim.specimen.string(),
                          "the embedded engine (LIGGGHTS makes its own specimen)");
  }
  if (!specimen.empty() &&
      fs::absolute(sim.specimen).lexically_normal() == fs::absolute(sim.run).lexically_normal()) {
    throw Error::BadValue("simulate",
                          "--specimen",
                          sim.specimen.string(),
                          "another run's folder than -o (the run writes its own specimen/)");
  }
  if (sim.engine == "liggghts") return RunSimulateLiggghts(ctx, sim);
  const fs::path run = sim.run;
  const fs::path config_path = sim.resume ? run / "config.toml" : sim.config;
  if (sim.resume && fs::exists(run / "metadata.json")) {
    throw Error::BadFile(run.string(), "holds a finished run: nothing to resume");
  }
  if (sim.resume && !solver::CompressionTest::HasCheckpoint(run)) {
    throw Error::BadFile(run.string(), "holds no restart files (checkpoint/): nothing to resume");
  }
  ConfigReader config = ConfigReader::FromFile(config_path);
  const solver::CompressionTestOptions options = solver::LoadCompressionTestOptions(config);
  const clump::Library lib = LoadLibraryReportingFailures(options.library);
  // What the run will cost, before anything is written: one that could never end is refused.
  const solver::RunEstimate estimate = solver::EstimateRun(options, lib);
  if (options.density_kg_m3 < 1000.0 || options.density_kg_m3 > 10000.0) {
    spdlog::warn(
        "{}: material.density_kg_m3 = {}: rock is about 2,000 to 3,500 kg/m3 (the paper's "
        "pebbles 2,777): is it in another unit (g/cm3)?",
        config_path.string(),
        options.density_kg_m3);
  }
  spdlog::info(
      "estimate: about {:.0f} pebbles ({:.3g} spheres), time step {:.3g} s, {:.3g} compression "
      "steps at plate.speed_mm_per_min",
      estimate.pebbles,
      estimate.spheres,
      estimate.time_step_s,
      estimate.compression_steps);
  if (const std::string beyond = solver::EstimateBeyondLimits(estimate);
      !beyond.empty() && !sim.no_limits) {
    throw Error::BadFile(config_path.string(),
                         beyond + "; or, if it is meant, run it with --no-limits");
  }
  if (const std::string beyond = solver::ClumpsBeyondContainer(options, lib);
      !beyond.empty() && !sim.resume) {
    throw Error::BadFile(config_path.string(), beyond);
  }
  std::optional<RunFolderGuard> guard;  // a resumed run's folder is its own already
  if (!sim.resume) guard.emplace(run);
  if (!sim.resume && fs::exists(run)) {
    const bool finished = HoldsFinishedRun(run);
    const bool started = !finished && solver::CompressionTest::HasCheckpoint(run);
    if (started && !sim.force) {
      throw Error::BadFile(run.string(),
                           "holds an unfinished run; continue it with `pebbledem simulate "
                           "--resume " +
                               run.string() + "` or pass --force to start again");
    }
    guard->SetAside(PrepareRunFolder(run, sim.force, finished || started, config.EffectiveToml()));
  }
  fs::create_directories(run);
  if (!sim.resume) WriteTextAtomically(run / "config.toml", config.EffectiveToml());
  spdlog::info("{} {}: {} clump templates, seed {}",
               sim.resume ? "resuming" : "running",
               run.string(),
               lib.clumps.size(),
               options.seed);

  StageProgress progress(ctx.quiet);
  solver::CompressionTestHooks hooks;
  hooks.on_chunk = [&progress](std::string_view stage, double fraction, std::int64_t) {
    progress(stage, fraction);
  };
  solver::CompressionTest test =
      sim.resume ? solver::CompressionTest::Resume(options, lib, run, hooks)
      : specimen.empty()
          ? solver::CompressionTest(options, lib, run, hooks)
          : solver::CompressionTest::FromSpecimen(options, lib, specimen, run, hooks);
  test.SetInvocation(
      {.arguments = ctx.arguments, .threads = ctx.threads, .config_toml = config.EffectiveToml()});
  ArmStopHint(run);
  const solver::CompressionTestSummary summary = test.Run();
  DisarmStopHint();
  progress.Finish();
  for (const auto& w : summary.warnings) spdlog::warn("{}", w);

  const solver::SpecimenReport& sp = summary.specimen;
  if (guard) guard->Keep();

  fmt::print(
      "specimen: {} clumps ({} spheres), surface {:.1f} mm (layer {:.1f} mm), porosity {:.3f} "
      "({}; bulk {:.3f}{}), made at friction {:.3g}, coordination number {:.2f}\n",
      sp.clumps,
      sp.spheres,
      1e3 * sp.surface_mean_m,
      1e3 * options.layer_thickness_m,
      sp.porosity,
      sp.porosity_interior
          ? fmt::format("interior; whole layer {:.3f}", sp.porosity_layer)
          : std::string("the whole layer's: no interior a mean diameter thick a mean diameter "
                        "from the walls, the floor and the top"),
      sp.porosity_bulk,
      options.target_porosity > 0.0 ? fmt::format(", target {}", options.target_porosity)
                                    : std::string(),
      sp.making_friction,
      sp.coordination_number);
  fmt::print("compression to {:.2f} %: peak pressure {:.2f} kPa, {}\n",
             options.final_strain_percent,
             summary.peak_pressure_kPa,
             !std::isfinite(summary.inertial_number) ? std::string("no load on the plate")
             : summary.quasi_static                  ? std::string("quasi-static")
                                    : fmt::format("NOT quasi-static (inertial number {:.2g})",
                                                  summary.inertial_number));
  fmt::print("under the plate: {} pebbles at {} % strain, surface {:.1f} +- {:.1f} mm, {}\n",
             summary.plate_pebbles,
             options.validity_plate_pebbles_strain_percent,
             1e3 * sp.surface_mean_under_plate_m,
             1e3 * sp.surface_std_under_plate_m,
             solver::FirstContactText(summary.first_contact_penetration_mm));
  fmt::print("{}\n", solver::BearingCapacityText(summary));
  if (summary.valid) {
    fmt::print("validity: valid\n");
  } else {
    fmt::print("validity: NOT VALID\n");
    for (const auto& reason : summary.invalid_reasons) fmt::print("  - {}\n", reason);
  }
  fmt::print(
      "wrote {}/pressure_strain.csv, contact_forces.csv and the micro-analysis at {} "
      "checkpoints\n",
      run.string(),
      options.checkpoints_percent.size());
  return 0;
}

int RunDemo(const Context& ctx, const DemoOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  // The shipped demo configuration, pointed at the library the chain builds, is read before the
  // chain starts: a samples folder without a good one writes nothing.
  const fs::path shipped = options.samples / "demo.toml";
  ConfigReader early = ConfigReader::FromFile(shipped);
  if (!early.Has("library")) {
    throw Error::BadField(shipped.string(), "library", "missing: expected a path");
  }
  const std::string library = fs::absolute(options.output).lexically_normal().string();
  std::string quoted = "\"";  // a TOML basic string
  for (char c : library)
    quoted += (c == '"' || c == '\\') ? std::string("\\") + c : std::string(1, c);
  early.Override("library", quoted + "\"");
  solver::LoadCompressionTestOptions(early);
  // demo.toml is written into the library's own folder, so it names the library as "."
  // (relative to the TOML file, as every path in a configuration): the folder can be moved.
  early.SetEffective("library", ".");
  // As used, every default filled in (the README's demo.toml), pointed at the library built.
  const std::string config_text = early.EffectiveToml();

  // The vision stage and the clump builder on the shipped photo sets, as `pebbledem process`.
  ProcessOptions vision_options;
  vision_options.photos = options.samples / "photosets";
  vision_options.output = options.output;
  vision_options.force = true;  // a second demo into its folder replaces the first
  const int vision_rc = RunProcess(ctx, vision_options);
  if (vision_rc != 0) return vision_rc;
  const double process_s = SecondsSince(start);

  // The library the chain just built from the photographs, through the solver's reader.
  const clump::Library lib = LoadLibraryReportingFailures(options.output);

  // The demo configuration, written beside the library as used.
  const fs::path config_path = options.output / "demo.toml";
  WriteTextAtomically(config_path, config_text);
  ConfigReader config = ConfigReader::FromFile(config_path);
  const solver::CompressionTestOptions test = solver::LoadCompressionTestOptions(config);
  WriteTextAtomically(options.output / "library_summary.csv",
                      LibrarySummaryCsv(lib, test.density_kg_m3));

  SimulateOptions sim;
  sim.config = config_path;
  sim.run = options.output / "run";
  sim.force = true;  // the demo's own folder: a rerun replaces it
  const auto sim_start = std::chrono::steady_clock::now();
  const int sim_rc = RunSimulate(ctx, sim);
  if (sim_rc != 0) return sim_rc;
  const double simulate_s = SecondsSince(sim_start);
  const auto report_start = std::chrono::steady_clock::now();
  const report::ReportSummary library_report = report::WriteReport(options.output);
  const report::ReportSummary run_report = report::WriteReport(sim.run);
  const double report_s = SecondsSince(report_start);

  RunMetadata meta = solver::SimulateMetadata(
      test,
      {.arguments = ctx.arguments, .threads = ctx.threads, .config_toml = config.EffectiveToml()});
  meta.command = "demo";
  meta.timings_s = {{"process", process_s}, {"simulate", simulate_s}, {"report", report_s}};
  meta.notes = {{"clumps", lib.clumps.size()}, {"run", sim.run.string()}};
  WriteRunMetadata(options.output / "metadata.json", meta);

  fmt::print(
      "pebbledem {} demo: built {} clump templates from the sample photographs in {:.0f} s, ran "
      "the compression test on them in {:.0f} s and wrote the reports in {:.0f} s ({:.0f} s in "
      "all)\n",
      Version(),
      lib.clumps.size(),
      process_s,
      simulate_s,
      report_s,
      SecondsSince(start));
  fmt::print(
      "wrote {0}/contours/ (curves, masks, QA images), the clump library {0}/library.json with "
      "clumps.csv, count_table.csv, validation.csv, figures/ and meshes/ (glTF), and the run "
      "{0}/run/ (pressure_strain.csv, contact_forces.csv, the micro-analysis at each checkpoint, "
      "vtk/ for ParaView)\n",
      options.output.string());
  fmt::print("reports: {} and {}\n", library_report.html.string(), run_report.html.string());
  fmt::print(
      "next: `pebbledem calibrate` and `pebbledem study size` on {0}/demo.toml, or the same "
      "test on LIGGGHTS with `pebbledem simulate CONFIG --engine liggghts -o RUN` on a "
      "configuration levelled by the strike-off (the README's samples/lig.toml)\n",
      options.output.string());
  return 0;
}

Subcommand AddSimulateCommand(CLI::App& app) {
  auto o = std::make_shared<SimulateOptions>();
  auto resume = std::make_shared<std::filesystem::path>();
  auto print_config = std::make_shared<bool>(false);
  auto* cmd = app.add_subcommand(
      "simulate", "Open-top box compression test on a clump library (paper, section 2.2)");
  auto* sim_config = cmd->add_option("CONFIG", o->config, "Run configuration (TOML)");
  auto* sim_output = cmd->add_option("-o,--output", o->run, "Run folder to write");
  auto* sim_resume_opt = cmd->add_option(
      "--resume", *resume, "Continue the run in this folder from its restart files");
  sim_resume_opt->excludes(sim_config)->excludes(sim_output);
  cmd->add_option("--specimen",
                  o->specimen,
                  "Press the specimen this run folder made (its specimen/) instead of making "
                  "one; CONFIG may differ from that run's in the plate, the friction, the "
                  "compression's records and the verdict")
      ->excludes(sim_resume_opt);
  cmd->add_flag("--print-config",
                *print_config,
                "Print the configuration with every key and its default filled in (of CONFIG, "
                "or the defaults alone without it) and stop")
      ->excludes(sim_resume_opt)
      ->excludes(sim_output);
  cmd->add_flag("--force", o->force, "Overwrite a run folder that already holds a run");
  cmd->add_flag("--no-limits",
                o->no_limits,
                "Run even when the estimate passes 5e6 spheres or 1e8 compression steps");
  cmd->add_option("--engine",
                  o->engine,
                  "embedded (pebbledem's solver) or liggghts (LIGGGHTS-PUBLIC under MPI: the "
                  "deck in RUN/liggghts/, its output converted into RUN's files)")
      ->check(CLI::IsMember({"embedded", "liggghts"}))
      ->capture_default_str();
  cmd->add_option("--np", o->processes, "MPI processes for --engine liggghts")
      ->check(NumberFrom(0.0, false))
      ->capture_default_str();
  cmd->add_flag(
      "--deck-only", o->deck_only, "With --engine liggghts: write the deck, do not run it");
  cmd->add_flag("--convert-only",
                o->convert_only,
                "With --engine liggghts: convert the LIGGGHTS output already in "
                "RUN/liggghts (a deck run elsewhere, e.g. on a cluster) into RUN's files");
  return {cmd, [o, resume, print_config](const Context& ctx) {
            if (*print_config) {
              std::fputs(SimulateConfigText(o->config).c_str(), stdout);
              return 0;
            }
            SimulateOptions sim = *o;
            if (!resume->empty()) {
              sim.run = *resume;
              sim.resume = true;
            } else if ((sim.config.empty() && !sim.convert_only) || sim.run.empty()) {
              spdlog::error("simulate: give CONFIG and -o RUN, or --resume RUN");
              return 1;
            }
            return RunSimulate(ctx, sim);
          }};
}

Subcommand AddDemoCommand(CLI::App& app) {
  auto o = std::make_shared<DemoOptions>();
  auto* cmd = app.add_subcommand(
      "demo", "Run the whole chain on the shipped samples and write the results to a folder");
  cmd->add_option("-o,--output", o->output, "Output folder")->capture_default_str();
  cmd->add_option("--samples", o->samples, "The samples folder")->capture_default_str();
  return {cmd, [o](const Context& ctx) { return RunDemo(ctx, *o); }};
}

}  // namespace pebbledem::app
