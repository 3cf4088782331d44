#include "pebbledem/core/config.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <utility>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <toml++/toml.h>

#include "pebbledem/core/atomic_file.h"
#include "pebbledem/core/error.h"

namespace pebbledem {
namespace fs = std::filesystem;

bool Range::Contains(double value) const {
  if (!std::isfinite(value)) return false;
  if (min && (min_inclusive ? value < *min : value <= *min)) return false;
  if (max && (max_inclusive ? value > *max : value >= *max)) return false;
  return true;
}

std::string Range::Describe() const {
  if (min && max) {
    return fmt::format(
        "a number in {}{}, {}{}", min_inclusive ? "[" : "(", *min, *max, max_inclusive ? "]" : ")");
  }
  if (min) return fmt::format("a number {} {}", min_inclusive ? ">=" : ">", *min);
  if (max) return fmt::format("a number {} {}", max_inclusive ? "<=" : "<", *max);
  return "a finite number";
}

namespace {

// The table that holds the last part of the dotted `key` under `root`, tables created as
// needed; nullptr if a value stands where a table should, with that part in `blocked_by`.
toml::table* ParentTable(toml::table& root, std::string_view key, std::string& blocked_by) {
  toml::table* table = &root;
  std::string_view rest = key;
  for (std::size_t dot = rest.find('.'); dot != std::string_view::npos; dot = rest.find('.')) {
    const std::string part(rest.substr(0, dot));
    table = table->emplace<toml::table>(part).first->second.as_table();
    if (table == nullptr) {
      blocked_by = part;
      return nullptr;
    }
    rest = rest.substr(dot + 1);
  }
  return table;
}

// The last part of a dotted key.
std::string LeafKey(std::string_view key) {
  const std::size_t dot = key.rfind('.');
  return std::string(dot == std::string_view::npos ? key : key.substr(dot + 1));
}

}  // namespace

namespace {

// Levenshtein distance: the fewest one-character insertions, deletions and substitutions from
// `a` to `b`.
std::size_t EditDistance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

}  // namespace

struct ConfigReader::Impl {
  std::string source;
  std::string file_source;             // the source before any Override
  std::vector<std::string> overrides;  // "key = value", in the order given
  fs::path base_dir;
  toml::table root;
  toml::table used;
  std::set<std::string> read_keys;

  toml::node_view<const toml::node> Find(std::string_view key) const { return root.at_path(key); }

  std::string Shown(toml::node_view<const toml::node> node) const {
    // A float as its shortest round trip (-0.3, not toml++'s -0.29999999999999999), still
    // written as a float (-4800000.0).
    if (const auto* f = node.as_floating_point()) {
      std::string text = fmt::format("{}", f->get());
      if (text.find_first_of(".eEn") == std::string::npos) text += ".0";
      return text;
    }
    std::ostringstream s;
    s << node;
    std::string text = s.str();
    if (text.size() > 60) text = text.substr(0, 57) + "...";
    return text;
  }

  [[noreturn]] void Bad(std::string_view key,
                        toml::node_view<const toml::node> node,
                        std::string_view expected) const {
    throw Error::BadValue(source, key, Shown(node), expected);
  }

  // Records `value` under the dotted `key` in the table of values used.
  template <typename T>
  void Remember(std::string_view key, T&& value) {
    read_keys.insert(std::string(key));
    std::string blocked_by;
    toml::table* table = ParentTable(used, key, blocked_by);
    if (table == nullptr) return;  // a scalar already stands there; keep the first
    table->insert_or_assign(LeafKey(key), std::forward<T>(value));
  }

  std::optional<double> ReadNumber(std::string_view key, const Range& range) const {
    auto node = Find(key);
    if (!node) return std::nullopt;
    double value = 0.0;
    if (auto i = node.value_exact<std::int64_t>()) {
      value = static_cast<double>(*i);
    } else if (auto d = node.value_exact<double>()) {
      value = *d;
    } else {
      Bad(key, node, range.Describe());
    }
    if (!range.Contains(value)) Bad(key, node, range.Describe());
    return value;
  }

  std::optional<std::string> ReadString(std::string_view key,
                                        const std::vector<std::string>& choices) const {
    auto node = Find(key);
    if (!node) return std::nullopt;
    auto s = node.value_exact<std::string>();
    std::string expected = "a string";
    if (!choices.empty()) {
      expected = "one of";
      for (std::size_t i = 0; i < choices.size(); ++i) {
        expected += fmt::format("{}\"{}\"", i == 0 ? " " : ", ", choices[i]);
      }
    }
    if (!s) Bad(key, node, expected);
    if (!choices.empty()) {
      bool ok = false;
      for (const auto& c : choices) ok = ok || c == *s;
      if (!ok) Bad(key, node, expected);
    }
    return s;
  }

  void CollectUnread(const toml::table& table,
                     const std::string& prefix,
                     std::vector<std::string>& out) const {
    for (const auto& [k, v] : table) {
      const std::string path =
          prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
      if (read_keys.count(path) != 0) continue;
      if (const auto* sub = v.as_table()) {
        CollectUnread(*sub, path, out);
      } else {
        out.push_back(path);
      }
    }
  }
};

ConfigReader::ConfigReader(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
ConfigReader::ConfigReader(ConfigReader&&) noexcept = default;
ConfigReader& ConfigReader::operator=(ConfigReader&&) noexcept = default;
ConfigReader::~ConfigReader() = default;

ConfigReader ConfigReader::FromString(std::string_view text, std::string source) {
  auto impl = std::make_unique<Impl>();
  impl->source = std::move(source);
  impl->base_dir = ".";
  try {
    impl->root = toml::parse(text, impl->source);
  } catch (const toml::parse_error& e) {
    throw Error::BadFile(impl->source,
                         fmt::format("line {}, column {}: not valid TOML: {}",
                                     e.source().begin.line,
                                     e.source().begin.column,
                                     e.description()));
  }
  return ConfigReader(std::move(impl));
}

ConfigReader ConfigReader::FromFile(const fs::path& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) {
    throw Error::BadFile(file.string(), "no such file (expected a TOML file)");
  }
  ConfigReader reader = FromString(ReadTextFile(file), file.string());
  reader.impl_->base_dir = file.parent_path().empty() ? fs::path(".") : file.parent_path();
  return reader;
}

const std::string& ConfigReader::source() const {
  return impl_->source;
}
const fs::path& ConfigReader::base_dir() const {
  return impl_->base_dir;
}

void ConfigReader::Override(std::string_view key, std::string_view value) {
  if (key.empty() || key.front() == '.' || key.back() == '.') {
    throw Error::BadValue(
        "command line", "key", std::string(key), "a dotted key, e.g. material.friction");
  }
  toml::table parsed;
  bool is_value = true;
  try {
    parsed = toml::parse("v = " + std::string(value));
  } catch (const toml::parse_error&) {
    is_value = false;
  }
  std::string blocked_by;
  toml::table* table = ParentTable(impl_->root, key, blocked_by);
  if (table == nullptr) {
    throw Error::BadValue(impl_->source,
                          key,
                          std::string(value),
                          fmt::format("a key under a table, but {} is a value", blocked_by));
  }
  if (is_value) {
    table->insert_or_assign(LeafKey(key), *parsed.get("v"));
  } else {
    table->insert_or_assign(LeafKey(key), std::string(value));
  }
  if (impl_->overrides.empty()) impl_->file_source = impl_->source;
  impl_->overrides.push_back(fmt::format("{} = {}", key, value));
  impl_->source =
      fmt::format("{} (with {})", impl_->file_source, fmt::join(impl_->overrides, ", "));
}

bool ConfigReader::Has(std::string_view key) const {
  return static_cast<bool>(impl_->Find(key));
}

double ConfigReader::Number(std::string_view key, double default_value, const Range& range) {
  const double value = impl_->ReadNumber(key, range).value_or(default_value);
  impl_->Remember(key, value);
  return value;
}

double ConfigReader::RequiredNumber(std::string_view key, const Range& range) {
  auto value = impl_->ReadNumber(key, range);
  if (!value) throw Error::BadField(impl_->source, key, "missing: expected " + range.Describe());
  impl_->Remember(key, *value);
  return *value;
}

std::int64_t ConfigReader::Integer(std::string_view key,
                                   std::int64_t default_value,
                                   std::int64_t min,
                                   std::int64_t max) {
  auto node = impl_->Find(key);
  std::int64_t value = default_value;
  if (node) {
    const std::string expected = fmt::format("an integer in [{}, {}]", min, max);
    auto i = node.value_exact<std::int64_t>();
    if (!i || *i < min || *i > max) impl_->Bad(key, node, expected);
    value = *i;
  }
  impl_->Remember(key, value);
  return value;
}

bool ConfigReader::Boolean(std::string_view key, bool default_value) {
  auto node = impl_->Find(key);
  bool value = default_value;
  if (node) {
    auto b = node.value_exact<bool>();
    if (!b) impl_->Bad(key, node, "true or false");
    value = *b;
  }
  impl_->Remember(key, value);
  return value;
}

std::string ConfigReader::String(std::string_view key,
                                 std::string_view default_value,
                                 const std::vector<std::string>& choices) {
  std::string value = impl_->ReadString(key, choices).value_or(std::string(default_value));
  impl_->Remember(key, value);
  return value;
}

std::string ConfigReader::RequiredString(std::string_view key,
                                         const std::vector<std::string>& choices) {
  auto value = impl_->ReadString(key, choices);
  if (!value) throw Error::BadField(impl_->source, key, "missing: expected a string");
  impl_->Remember(key, *value);
  return *value;
}

std::vector<double> ConfigReader::NumberList(std::string_view key,
                                             const std::vector<double>& default_value,
                                             const Range& range) {
  auto node = impl_->Find(key);
  std::vector<double> values = default_value;
  if (node) {
    const std::string expected = "an array of numbers, each " + range.Describe();
    const toml::array* array = node.as_array();
    if (array == nullptr) impl_->Bad(key, node, expected);
    values.clear();
    for (const auto& element : *array) {
      double v = 0.0;
      if (auto i = element.value_exact<std::int64_t>()) {
        v = static_cast<double>(*i);
      } else if (auto d = element.value_exact<double>()) {
        v = *d;
      } else {
        impl_->Bad(key, node, expected);
      }
      if (!range.Contains(v)) impl_->Bad(key, node, expected);
      values.push_back(v);
    }
  }
  toml::array remembered;
  for (double v : values) remembered.push_back(v);
  impl_->Remember(key, std::move(remembered));
  return values;
}

fs::path ConfigReader::Path(std::string_view key, const fs::path& default_value) {
  auto text = impl_->ReadString(key, {});
  fs::path value = text ? fs::path(*text) : default_value;
  if (value.is_relative() && text) value = (impl_->base_dir / value).lexically_normal();
  // Recorded absolute, so the configuration as used stays valid wherever it is written.
  impl_->Remember(key, fs::absolute(value).lexically_normal().string());
  return value;
}

fs::path ConfigReader::RequiredPath(std::string_view key) {
  auto text = impl_->ReadString(key, {});
  if (!text) {
    // A misspelt required key is missing and unknown at once: name the one the file has.
    std::vector<std::string> unread;
    impl_->CollectUnread(impl_->root, "", unread);
    for (const std::string& k : unread) {
      if (EditDistance(k, key) <= 2) {
        throw Error::BadField(
            impl_->source,
            key,
            fmt::format("missing: expected a path (the file has {}: is it {}?)", k, key));
      }
    }
    throw Error::BadField(impl_->source, key, "missing: expected a path");
  }
  fs::path value(*text);
  if (value.is_relative()) value = (impl_->base_dir / value).lexically_normal();
  // "." or "lib/" names the folder itself, not "folder/" with an empty last component.
  if (value.filename().empty() && value.has_parent_path() && value != value.root_path()) {
    value = value.parent_path();
  }
  impl_->Remember(key, fs::absolute(value).lexically_normal().string());
  return value;
}

void ConfigReader::RejectUnknownKeys() const {
  std::vector<std::string> unread;
  impl_->CollectUnread(impl_->root, "", unread);
  if (!unread.empty()) {
    std::string others;
    if (unread.size() > 1) others = fmt::format(" (and {} more)", unread.size() - 1);
    // The known key nearest in spelling, where one is near: a typo, a key in the wrong table.
    const std::string& key = unread.front();
    std::string nearest;
    // In half-edits: the same name in another table (friction under [plate]) counts one and a
    // half, so a one-letter typo of the whole key (materal.friction) is nearer still.
    std::size_t best = 2 * (std::max<std::size_t>(2, key.size() / 4) + 1);
    const auto leaf = [](std::string_view k) { return k.substr(k.rfind('.') + 1); };
    for (const std::string& known : impl_->read_keys) {
      const std::size_t typo = 2 * EditDistance(key, known);
      const std::size_t d = leaf(key) == leaf(known) ? std::min<std::size_t>(typo, 3) : typo;
      if (d < best) {
        best = d;
        nearest = known;
      }
    }
    throw Error::BadField(
        impl_->source,
        key,
        "unknown key" + others +
            (nearest.empty()
                 ? std::string(": check the spelling against the README")
                 : fmt::format(": did you mean {}? (the README lists every key)", nearest)));
  }
}

void ConfigReader::SetEffective(std::string_view key, std::string value) {
  impl_->Remember(key, std::move(value));
}

std::string ConfigReader::EffectiveToml() const {
  std::ostringstream s;
  // 15 significant digits: 0.164 stays 0.164 rather than 0.16400000000000001.
  s << toml::toml_formatter(
           impl_->used,
           toml::toml_formatter::default_flags | toml::format_flags::relaxed_float_precision)
    << "\n";
  return s.str();
}

}  // namespace pebbledem
