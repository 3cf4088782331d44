#pragma once
// Reading the TOML files that people write (run configs, photo-set descriptions).
//
// Every value is read through one typed accessor that checks type and range and, on a mistake,
// throws pebbledem::Error naming the file, the dotted key, the value found and what was expected:
//   "run.toml: contact.kn = -4800000: expected a number > 0"
// Every key read (with the default filled in where the file had none) is remembered, so a run can
// write the configuration exactly as used, and keys never read can be rejected as typos.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace pebbledem {

// A closed or open interval a number must lie in. Default: any finite number.
struct Range {
  std::optional<double> min;
  std::optional<double> max;
  bool min_inclusive = true;
  bool max_inclusive = true;

  static Range Any() { return {}; }
  static Range Positive() { return {0.0, std::nullopt, false, true}; }
  static Range NonNegative() { return {0.0, std::nullopt, true, true}; }
  static Range AtLeast(double lo) { return {lo, std::nullopt, true, true}; }
  static Range Closed(double lo, double hi) { return {lo, hi, true, true}; }
  // [lo, hi)
  static Range HalfOpen(double lo, double hi) { return {lo, hi, true, false}; }

  bool Contains(double value) const;
  // "a number > 0", "a number in [0, 1]", ...
  std::string Describe() const;
};

class ConfigReader {
 public:
  // Throws Error if the file is missing, unreadable or not valid TOML (with line and column).
  static ConfigReader FromFile(const std::filesystem::path& file);
  // `source` is the name used in messages (a file name, "command line", ...).
  static ConfigReader FromString(std::string_view text, std::string source);

  ConfigReader(ConfigReader&&) noexcept;
  ConfigReader& operator=(ConfigReader&&) noexcept;
  ~ConfigReader();

  const std::string& source() const;
  // The folder of the file, for resolving relative paths in it ("." for a string source).
  const std::filesystem::path& base_dir() const;

  // Sets the dotted `key` (tables created as needed) to `value`, written as a TOML value
  // ("0.3", "[1, 2]", "\"top\""); text that is not a TOML value is taken as a string (so
  // `top` works unquoted). For studies: one file, many runs each with a key changed. The source
  // named in messages becomes "<file> (with <key> = <value>, ...)".
  void Override(std::string_view key, std::string_view value);

  // True if the dotted key is present (whatever its type).
  bool Has(std::string_view key) const;

  // Typed accessors. The `default_value` overloads accept an absent key; the Required ones throw.
  double Number(std::string_view key, double default_value, const Range& range = Range::Any());
  double RequiredNumber(std::string_view key, const Range& range = Range::Any());
  std::int64_t Integer(std::string_view key,
                       std::int64_t default_value,
                       std::int64_t min = INT64_MIN,
                       std::int64_t max = INT64_MAX);
  bool Boolean(std::string_view key, bool default_value);
  // `choices`, if not empty, lists the accepted strings.
  std::string String(std::string_view key,
                     std::string_view default_value,
                     const std::vector<std::string>& choices = {});
  std::string RequiredString(std::string_view key, const std::vector<std::string>& choices = {});
  std::vector<double> NumberList(std::string_view key,
                                 const std::vector<double>& default_value,
                                 const Range& range = Range::Any());
  // A path value, resolved against base_dir() when relative.
  std::filesystem::path Path(std::string_view key, const std::filesystem::path& default_value);
  std::filesystem::path RequiredPath(std::string_view key);

  // Throws Error naming the first key of the file that no accessor read (a typo, usually).
  void RejectUnknownKeys() const;
  // Every key read so far, with defaults filled in, as TOML text.
  std::string EffectiveToml() const;
  // Writes `value` for `key` (one already read) in EffectiveToml in place of what was read: a
  // path put relative to the folder the text will be saved in, which a read path is not (it is
  // written absolute).
  void SetEffective(std::string_view key, std::string value);

 private:
  struct Impl;
  explicit ConfigReader(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace pebbledem
