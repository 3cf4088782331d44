#include "pebbledem/study/study.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <fstream>
#include <limits>
#include <mutex>
#include <sstream>
#include <thread>
#include <tuple>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "pebbledem/core/atomic_file.h"
#include "pebbledem/core/config.h"
#include "pebbledem/core/error.h"
#include "pebbledem/solver/compression_config.h"
#include "pebbledem/solver/compression_test.h"
#include "study_tables.h"

namespace pebbledem::study {
namespace fs = std::filesystem;

namespace {

// The verdict in a run folder's metadata.json: (valid, reasons). A file without one (written
// by an older version, or damaged) is not valid, and says so.
std::pair<bool, std::vector<std::string>> ReadValidity(const fs::path& metadata) {
  std::ifstream in(metadata);
  nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.is_object()) {
    return {false, {metadata.string() + ": not valid JSON"}};
  }
  const auto v = j.find("validity");
  if (v == j.end() || !v->is_object() || !v->contains("valid") || !v->at("valid").is_boolean()) {
    return {false, {metadata.string() + ": holds no validity verdict"}};
  }
  std::vector<std::string> reasons;
  if (v->contains("reasons") && v->at("reasons").is_array()) {
    for (const auto& r : v->at("reasons")) {
      if (r.is_string()) reasons.push_back(r.get<std::string>());
    }
  }
  return {v->at("valid").get<bool>(), reasons};
}

// The specimen's figures from metadata.json's notes, where they are numbers.
void ReadSpecimenFigures(const fs::path& metadata, RunOutcome& out) {
  std::ifstream in(metadata);
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.is_object() || !j.contains("notes") || !j["notes"].is_object()) {
    return;
  }
  const nlohmann::json& notes = j["notes"];
  const auto number = [&notes](const char* key, double& to) {
    if (notes.contains(key) && notes[key].is_number()) to = notes[key].get<double>();
  };
  number("porosity_bulk", out.porosity_bulk);
  number("porosity", out.porosity_interior);
  number("making_friction", out.making_friction);
  number("peak_friction_angle_deg", out.peak_friction_angle_deg);
}

std::string JoinReasons(const std::vector<std::string>& reasons) {
  std::string out;
  for (const auto& r : reasons) out += (out.empty() ? "" : "; ") + r;
  return out;
}

std::string SafeForFileName(std::string_view text) {
  std::string out;
  for (char c : text) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '.' || c == '-' || c == '+';
    out += ok ? c : '_';
  }
  return out;
}

}  // namespace

std::string ShortKey(std::string_view key) {
  const std::size_t dot = key.rfind('.');
  return std::string(dot == std::string_view::npos ? key : key.substr(dot + 1));
}

double ParseNumber(std::string_view text) {
  const std::string s = Trim(text);
  std::size_t used = 0;
  double v = std::numeric_limits<double>::quiet_NaN();
  try {
    v = std::stod(s, &used);
  } catch (const std::exception&) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  return used == s.size() ? v : std::numeric_limits<double>::quiet_NaN();
}

std::vector<std::string> ParseValues(std::string_view option, std::string_view text) {
  std::vector<std::string> values;
  if (text.find(':') != std::string_view::npos) {
    std::vector<double> parts;
    std::stringstream s{std::string(text)};
    for (std::string p; std::getline(s, p, ':');) parts.push_back(ParseNumber(p));
    const bool ok = parts.size() == 3 && std::isfinite(parts[0]) && std::isfinite(parts[1]) &&
                    std::isfinite(parts[2]) && parts[2] > 0.0 && parts[1] >= parts[0];
    if (!ok) {
      throw Error::BadValue(
          option, "range", std::string(text), "FROM:TO:STEP with FROM <= TO and STEP > 0");
    }
    const auto n = static_cast<long>(std::floor((parts[1] - parts[0]) / parts[2] + 1e-9));
    if (n > 1000) throw Error::BadValue(option, "range", std::string(text), "at most 1000 values");
    for (long i = 0; i <= n; ++i) {
      values.push_back(fmt::format("{:.10g}", parts[0] + static_cast<double>(i) * parts[2]));
    }
  } else {
    std::stringstream s{std::string(text)};
    for (std::string p; std::getline(s, p, ',');) {
      p = Trim(p);
      if (!p.empty()) values.push_back(p);
    }
  }
  if (values.empty()) {
    throw Error::BadValue(
        option, "values", std::string(text), "a list a,b,c or a range FROM:TO:STEP");
  }
  for (std::size_t i = 0; i < values.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (values[i] == values[j]) {
        throw Error::BadValue(option, "values", std::string(text), "each value once");
      }
    }
  }
  return values;
}

std::pair<std::string, std::string> ParseSetting(std::string_view option, std::string_view text) {
  const std::size_t eq = text.find('=');
  std::pair<std::string, std::string> kv;
  if (eq != std::string_view::npos) kv = {Trim(text.substr(0, eq)), Trim(text.substr(eq + 1))};
  if (kv.first.empty()) {
    throw Error::BadValue(option, "KEY=VALUE", std::string(text), "a config key, '=' and a value");
  }
  return kv;
}

std::vector<std::uint64_t> ParseSeeds(std::string_view option, std::string_view text) {
  std::vector<std::uint64_t> seeds;
  for (const std::string& v : ParseValues(option, text)) {
    const double x = ParseNumber(v);
    if (!(x >= 0.0) || x != std::floor(x) || x > 9.0e15) {
      throw Error::BadValue(option, "seed", v, "a non-negative integer");
    }
    seeds.push_back(static_cast<std::uint64_t>(x));
  }
  return seeds;
}

Study::Study(fs::path base_config,
             fs::path folder,
             QueueOptions queue,
             RunExecutor executor,
             RunObserver observer)
    : base_config_(std::move(base_config)),
      folder_(std::move(folder)),
      queue_(queue),
      executor_(std::move(executor)),
      observer_(std::move(observer)) {
  ConfigReader config = ConfigReader::FromFile(base_config_);
  base_seed_ = solver::LoadCompressionTestOptions(config).seed;
  queue_.cores = std::max(queue_.cores, 1);
}

void Study::SetBase(const std::string& key, const std::string& value) {
  auto overrides = base_overrides_;
  overrides.emplace_back(key, value);
  ConfigReader config = ConfigReader::FromFile(base_config_);
  for (const auto& [k, v] : overrides) config.Override(k, v);
  base_seed_ = solver::LoadCompressionTestOptions(config).seed;  // throws: nothing changed
  base_overrides_ = std::move(overrides);
}

RunSpec Study::Spec(const std::string& key, const std::string& value, std::uint64_t seed) const {
  RunSpec spec;
  spec.key = key;
  spec.value = value;
  // A study of the seed itself: the value is the seed.
  spec.seed = key == "seed" ? ParseSeeds("seed", value).front() : seed;
  spec.number = ParseNumber(value);
  spec.name = key == "seed"
                  ? fmt::format("seed{}", spec.seed)
                  : fmt::format("{}={}_seed{}", ShortKey(key), SafeForFileName(value), seed);
  (void)ConfigText(spec);  // a bad key or value is refused now, before any run starts
  return spec;
}

void Study::FixSpecimenFriction() {
  ConfigReader config = ConfigReader::FromFile(base_config_);
  for (const auto& [k, v] : base_overrides_) config.Override(k, v);
  const bool friction = config.Has("deposition.friction");
  const bool wall = config.Has("deposition.wall_friction");
  const solver::CompressionTestOptions base = solver::LoadCompressionTestOptions(config);
  if (!friction) SetBase("deposition.friction", fmt::format("{}", base.deposition_friction));
  if (!wall) {
    SetBase("deposition.wall_friction", fmt::format("{}", base.deposition_wall_friction));
  }
}

ConfigReader Study::Config(const RunSpec& spec) const {
  ConfigReader config = ConfigReader::FromFile(base_config_);
  for (const auto& [k, v] : base_overrides_) config.Override(k, v);
  config.Override("seed", std::to_string(spec.seed));
  if (spec.key != "seed") config.Override(spec.key, spec.value);
  return config;
}

std::string Study::ConfigText(const RunSpec& spec) const {
  ConfigReader config = Config(spec);
  (void)solver::LoadCompressionTestOptions(config);
  return ConfigText(spec, config);
}

std::string Study::ConfigText(const RunSpec& spec, const ConfigReader& config) const {
  std::string set;
  for (const auto& [k, v] : base_overrides_) set += fmt::format("{} = {}, ", k, v);
  return fmt::format("# {} of the study in {}: {} with {}{} = {}, seed {}\n{}",
                     spec.name,
                     fs::absolute(folder_).lexically_normal().string(),
                     fs::absolute(base_config_).lexically_normal().string(),
                     set,
                     spec.key,
                     spec.value,
                     spec.seed,
                     config.EffectiveToml());
}

std::vector<RunOutcome> Study::Execute(const std::vector<RunSpec>& specs) {
  std::vector<RunOutcome> outcomes(specs.size());
  std::vector<RunRequest> requests(specs.size());
  std::vector<std::size_t> pending;
  std::vector<solver::CompressionTestOptions> options;
  // Every run's configuration is read, and checked against the folder, before the first file is
  // written: a bad value of the fifth run leaves the study folder as it was.
  std::vector<std::string> texts(specs.size());
  std::vector<bool> replace(specs.size(), false);
  for (std::size_t i = 0; i < specs.size(); ++i) {
    const RunSpec& spec = specs[i];
    for (std::size_t j = 0; j < i; ++j) {
      if (specs[j].name == spec.name) {  // two workers must never share a run folder
        throw Error(fmt::format("the study lists the run {} twice", spec.name));
      }
    }
    ConfigReader config = Config(spec);
    options.push_back(solver::LoadCompressionTestOptions(config));
    texts[i] = ConfigText(spec, config);
    const std::string& text = texts[i];
    RunRequest& req = requests[i];
    req.config = folder_ / "configs" / (spec.name + ".toml");
    req.folder = folder_ / "runs" / spec.name;
    req.log = folder_ / "logs" / (spec.name + ".log");
    const bool finished = fs::exists(req.folder / "metadata.json");
    const bool started = solver::CompressionTest::HasCheckpoint(req.folder);
    if (fs::exists(req.config) && ReadTextFile(req.config) != text && (finished || started)) {
      if (!queue_.force) {
        throw Error::BadFile(req.config.string(),
                             "holds another configuration than this study gives the run " +
                                 spec.name +
                                 " (another study's folder?): choose another output folder or "
                                 "pass --force to run it again");
      }
      replace[i] = true;
    }
  }
  fs::create_directories(folder_ / "configs");
  fs::create_directories(folder_ / "runs");
  fs::create_directories(folder_ / "logs");
  for (std::size_t i = 0; i < specs.size(); ++i) {
    const RunSpec& spec = specs[i];
    RunRequest& req = requests[i];
    if (replace[i]) fs::remove_all(req.folder);
    WriteTextAtomically(req.config, texts[i]);
    outcomes[i].spec = spec;
    outcomes[i].folder = req.folder;
    if (fs::exists(req.folder / "metadata.json")) {
      outcomes[i].skipped = true;
    } else {
      req.resume = solver::CompressionTest::HasCheckpoint(req.folder);
      pending.push_back(i);
    }
  }

  const int total = static_cast<int>(specs.size());
  int done = 0;
  std::mutex mutex;
  auto collect = [&](std::size_t i, int exit_code) {
    RunOutcome& out = outcomes[i];
    if (exit_code != 0) {
      if (out.error.empty()) {  // else the executor itself failed and said why
        out.error = fmt::format("exit code {}; see {}", exit_code, requests[i].log.string());
      }
    } else {
      try {
        out.curve = ReadPressureStrain(out.folder);
        out.peak_kPa = out.curve.Peak();
        out.finished = fs::exists(out.folder / "metadata.json");
        if (!out.finished) {
          out.error = "no metadata.json: the run did not finish";
        } else {
          std::tie(out.valid, out.invalid_reasons) = ReadValidity(out.folder / "metadata.json");
          ReadSpecimenFigures(out.folder / "metadata.json", out);
        }
      } catch (const Error& e) {
        out.error = e.what();
      }
    }
    const std::lock_guard<std::mutex> lock(mutex);
    ++done;
    if (observer_) observer_(out, done, total);
  };
  for (std::size_t i = 0; i < specs.size(); ++i) {
    if (outcomes[i].skipped) collect(i, 0);
  }

  // One specimen per group of runs that make the same one: the first run of the group makes
  // it (or a finished run's saved one serves); the others wait for it and press it.
  std::vector<int> maker(specs.size(), -1);
  std::vector<std::size_t> first, second;
  for (std::size_t i : pending) {
    if (!requests[i].resume) {
      for (std::size_t m = 0; m < specs.size(); ++m) {
        if (m == i) break;
        if (solver::CompressionTest::SameSpecimen(options[m], options[i])) {
          maker[i] = static_cast<int>(m);
          break;
        }
      }
    }
    (maker[i] >= 0 ? second : first).push_back(i);
  }
  auto run_all = [&](const std::vector<std::size_t>& batch) {
    const int jobs = std::max(
        1, std::min(queue_.jobs > 0 ? queue_.jobs : queue_.cores, static_cast<int>(batch.size())));
    const int threads = std::max(1, queue_.cores / jobs);
    std::atomic<std::size_t> next{0};
    auto worker = [&]() {
      for (std::size_t k = next++; k < batch.size(); k = next++) {
        const std::size_t i = batch[k];
        requests[i].threads = threads;
        int rc = 1;
        try {
          rc = executor_(requests[i]);
        } catch (const std::exception& e) {
          outcomes[i].error = e.what();
        }
        collect(i, rc);
      }
    };
    std::vector<std::thread> pool;
    for (int j = 0; j < jobs && !batch.empty(); ++j) pool.emplace_back(worker);
    for (auto& t : pool) t.join();
  };
  run_all(first);
  for (std::size_t i : second) {
    const fs::path from = requests[static_cast<std::size_t>(maker[i])].folder;
    if (fs::exists(solver::CompressionTest::SpecimenFolder(from) / "driver.json")) {
      requests[i].specimen = from;  // else its maker failed: it makes its own
      outcomes[i].specimen_from = from;
    }
  }
  run_all(second);
  return outcomes;
}

// --- sweeps ---

std::vector<RunOutcome> RunSweep(Study& study, const SweepOptions& options) {
  const std::vector<std::uint64_t> seeds =
      options.seeds.empty() ? std::vector<std::uint64_t>{study.base_seed()} : options.seeds;
  if (options.key == "seed" && seeds.size() > 1) {
    throw Error::BadValue("--seeds",
                          "seeds",
                          fmt::format("{} seeds", seeds.size()),
                          "no --seeds in a study of the seed (its values are the seeds)");
  }
  std::vector<RunSpec> specs;
  for (const std::string& value : options.values) {
    for (std::uint64_t seed : seeds) specs.push_back(study.Spec(options.key, value, seed));
  }
  return study.Execute(specs);
}

void WriteSweep(const Study& study,
                const SweepOptions& options,
                const std::vector<RunOutcome>& outcomes) {
  const fs::path& dir = study.folder();
  const std::string key = options.key;
  std::string table = fmt::format("{},seed,peak_kPa,final_kPa,run,status\n", key);
  for (const RunOutcome& o : outcomes) {
    table += fmt::format("{},{},{},{},{},{}\n",
                         CsvCell(o.spec.value),
                         o.spec.seed,
                         o.finished ? fmt::format("{:.6g}", o.peak_kPa) : "",
                         o.finished ? fmt::format("{:.6g}", o.curve.pressure_kPa.back()) : "",
                         CsvCell(fs::relative(o.folder, dir).string()),
                         CsvCell(!o.finished ? "failed: " + o.error
                                 : o.valid   ? std::string("finished")
                                             : "invalid: " + JoinReasons(o.invalid_reasons)));
  }
  WriteTextAtomically(dir / "study.csv", table);
  WriteTextAtomically(dir / "study_summary.csv", SummaryTable(key, outcomes));
  WriteTextAtomically(dir / "study_curves.csv", CurvesTable(key, outcomes));
  WriteTextAtomically(dir / "study_contact_forces.csv",
                      ConcatenatedRunTables(key, outcomes, {"contact_forces.csv"}, {}));
  std::vector<std::string> pdfs;
  std::vector<std::string> directions;
  for (double s : options.strains_percent) {
    pdfs.push_back("force_pdf_" + solver::StrainLabel(s) + ".csv");
    directions.push_back("directions_" + solver::StrainLabel(s) + ".csv");
  }
  WriteTextAtomically(dir / "study_force_pdf.csv",
                      ConcatenatedRunTables(key, outcomes, pdfs, options.strains_percent));
  WriteTextAtomically(dir / "study_directions.csv",
                      ConcatenatedRunTables(key, outcomes, directions, options.strains_percent));
  if (key == "specimen.size_ratio") WriteSizeComparison(dir, outcomes);
}

}  // namespace pebbledem::study
