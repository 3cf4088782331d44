#include "pebbledem/core/metadata.h"

#include <chrono>
#include <cmath>
#include <ctime>

#include <sys/resource.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "pebbledem/core/atomic_file.h"
#include "pebbledem_build_info.h"

namespace pebbledem {

std::string_view Version() {
  return kPebbledemVersion;
}
std::string_view GitRevision() {
  return kPebbledemGitRevision;
}

namespace {
std::string UtcNow() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&now, &tm);
  return fmt::format("{:04}-{:02}-{:02}T{:02}:{:02}:{:02}Z",
                     tm.tm_year + 1900,
                     tm.tm_mon + 1,
                     tm.tm_mday,
                     tm.tm_hour,
                     tm.tm_min,
                     tm.tm_sec);
}
}  // namespace

double PeakResidentMegabytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;
}

void WriteRunMetadata(const std::filesystem::path& path, const RunMetadata& metadata) {
  nlohmann::ordered_json j;
  j["format_version"] = kRunMetadataFormatVersion;
  j["program"] = "pebbledem";
  j["version"] = std::string(Version());
  j["git_revision"] = std::string(GitRevision());
  j["written_utc"] = UtcNow();
  j["command"] = metadata.command;
  j["arguments"] = metadata.arguments;
  j["seed"] = metadata.seed ? nlohmann::ordered_json(*metadata.seed) : nlohmann::ordered_json();
  j["threads"] = metadata.threads;
  j["config_toml"] = metadata.config_toml;
  auto& timings = j["timings_s"] = nlohmann::ordered_json::object();
  for (const auto& [phase, seconds] : metadata.timings_s) timings[phase] = seconds;
  j["assumptions"] = metadata.assumptions;
  auto& notes = j["notes"] = nlohmann::ordered_json::object();
  // By entry, not a structured binding: clang 14 (the fuzz preset) cannot capture one in a
  // lambda.
  for (const auto& entry : metadata.notes) {
    const auto& key = entry.first;
    std::visit(
        [&](const auto& v) {
          using T = std::decay_t<decltype(v)>;
          if constexpr (std::is_same_v<T, double>) {
            notes[key] = std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json();
          } else {
            notes[key] = v;
          }
        },
        entry.second.value());
  }
  j["warnings"] = metadata.warnings;
  if (metadata.validity) {
    j["validity"] = {{"valid", metadata.validity->valid}, {"reasons", metadata.validity->reasons}};
  }
  WriteTextAtomically(path, j.dump(2) + "\n");
}

}  // namespace pebbledem
