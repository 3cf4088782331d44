#pragma once
// metadata.json of a run folder: what made it (version, git revision), with what (config, seed,
// threads), how long each phase took, and every assumption the paper does not state.

#include <concepts>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace pebbledem {

std::string_view Version();      // "0.1.0"
std::string_view GitRevision();  // from `git describe` at configure time, or "unknown"

// A result kept in metadata.json's "notes": written as a JSON string, integer, number or
// boolean, so that a reader (Python's json, pandas) gets numbers as numbers. A number that is not
// finite (an inertial number with no load) is written as null.
class NoteValue {
 public:
  using Value = std::variant<std::string, std::int64_t, double, bool>;
  NoteValue(std::string text) : value_(std::move(text)) {}
  NoteValue(const char* text) : value_(std::string(text)) {}
  NoteValue(double number) : value_(number) {}
  NoteValue(bool flag) : value_(flag) {}
  template <std::integral T>
  requires(!std::same_as<T, bool>) NoteValue(T number)
      : value_(static_cast<std::int64_t>(number)) {}
  const Value& value() const { return value_; }

 private:
  Value value_;
};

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
  // Results worth keeping with the run (key, value), in SI-prefixed units the key names.
  std::vector<std::pair<std::string, NoteValue>> notes;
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

// 2: notes hold numbers and booleans as JSON numbers and booleans (1: every note was text).
// The readers (a run's verdict, whether a folder holds a finished run) read either.
constexpr int kRunMetadataFormatVersion = 2;

// The process's peak resident memory so far, MB (getrusage; Linux reports kilobytes).
double PeakResidentMegabytes();

// Writes `metadata` as JSON (with format_version, version, git revision and UTC start time),
// atomically.
void WriteRunMetadata(const std::filesystem::path& path, const RunMetadata& metadata);

}  // namespace pebbledem
