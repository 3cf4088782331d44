#pragma once
// metadata.json of a run folder: what made it (version, git revision), with what (config, seed,
// threads), how long each phase took, and every assumption the paper does not state.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace pebbledem {

std::string_view Version();      // "0.1.0"
std::string_view GitRevision();  // from `git describe` at configure time, or "unknown"

struct RunMetadata {
  std::string command;                 // the subcommand, e.g. "simulate"
  std::vector<std::string> arguments;  // the command line as given
  std::optional<std::uint64_t> seed;   // the seed used, if the run is random
  int threads = 1;                     // worker threads used
  std::string config_toml;             // the configuration as used, defaults filled in
  // (phase, seconds), in the order the phases ran.
  std::vector<std::pair<std::string, double>> timings_s;
  // One sentence each: values and choices the paper does not state.
  std::vector<std::string> assumptions;
  // Free-form results worth keeping with the run (key, value as text).
  std::vector<std::pair<std::string, std::string>> notes;
  // What the run warned of, one sentence each (written as the array "warnings").
  std::vector<std::string> warnings;
  // A run's verdict, where the command gives one (design.md, the compression test's protocol):
  // written as "validity": {"valid": true|false, "reasons": [...]}.
  struct Validity {
    bool valid = false;
    std::vector<std::string> reasons;  // why not, one sentence each
  };
  std::optional<Validity> validity;
};

constexpr int kRunMetadataFormatVersion = 1;

// Writes `metadata` as JSON (with format_version, version, git revision and UTC start time),
// atomically.
void WriteRunMetadata(const std::filesystem::path& path, const RunMetadata& metadata);

}  // namespace pebbledem
