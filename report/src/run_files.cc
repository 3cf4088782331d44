// A run folder's files as the page reads them: its checkpoints (by the files' names) and the
// arrays of its VTK files (page.h).
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <map>
#include <optional>
#include <string_view>

#include <fmt/format.h>

#include "page.h"
#include "pebbledem/core/csv.h"
#include "pebbledem/core/error.h"
#include "pebbledem/core/names.h"

namespace pebbledem::report {

namespace {

// Digits, a point, digits ("1.13"). (Not std::regex: GCC 12 warns inside it under the sanitizers'
// -O1, and the warnings are errors.)
bool IsStrainLabel(std::string_view label) {
  const std::size_t point = label.find('.');
  const auto digits = [](std::string_view part) {
    return !part.empty() && std::all_of(part.begin(), part.end(), [](char c) {
      return std::isdigit(static_cast<unsigned char>(c)) != 0;
    });
  };
  return point != std::string_view::npos && digits(label.substr(0, point)) &&
         digits(label.substr(point + 1));
}

}  // namespace

std::vector<Checkpoint> RunCheckpoints(const fs::path& dir) {
  std::map<double, std::string> found;
  const auto scan =
      [&](const fs::path& folder,
          std::initializer_list<std::pair<std::string_view, std::string_view>> names) {
        std::error_code ec;
        if (!fs::is_directory(folder, ec)) return;
        for (const auto& e : fs::directory_iterator(folder, ec)) {
          const std::string name = e.path().filename().string();
          for (const auto& [prefix, suffix] : names) {
            if (name.size() <= prefix.size() + suffix.size() || !name.starts_with(prefix) ||
                !name.ends_with(suffix)) {
              continue;
            }
            const std::string label =
                name.substr(prefix.size(), name.size() - prefix.size() - suffix.size());
            if (!IsStrainLabel(label)) continue;
            found.emplace(std::stod(label), label);
          }
        }
      };
  scan(dir, {{"force_pdf_", ".csv"}, {"directions_", ".csv"}});
  scan(dir / "vtk", {{"force_chains_", ".vtp"}, {"velocity_", ".vtp"}});
  std::vector<Checkpoint> out;
  for (const auto& [strain, label] : found) out.push_back({strain, label});
  return out;
}

fs::path CheckpointVtkFile(const fs::path& dir, const std::string& series, const Checkpoint& c) {
  const fs::path vtk = dir / "vtk";
  const fs::path pvd = vtk / (series + ".pvd");
  std::error_code ec;
  if (fs::is_regular_file(pvd, ec)) {
    const std::string text = ReadTextFile(pvd);
    const std::string open = "<DataSet ";
    for (std::size_t at = text.find(open); at != std::string::npos; at = text.find(open, at + 1)) {
      const std::size_t end = text.find("/>", at);
      if (end == std::string::npos) break;
      const std::string tag = text.substr(at, end - at);
      // `k` is the attribute's name with its space and '="' (' file="').
      const auto attribute = [&](std::string_view k) -> std::optional<std::string> {
        const std::size_t from = tag.find(k);
        if (from == std::string::npos) return std::nullopt;
        const std::size_t to = tag.find('"', from + k.size());
        if (to == std::string::npos) return std::nullopt;
        return tag.substr(from + k.size(), to - from - k.size());
      };
      const auto timestep = attribute(" timestep=\"");
      const auto file = attribute(" file=\"");
      if (!timestep || !file) continue;
      const std::optional<double> strain = ParseFiniteNumber(*timestep);
      if (!strain || std::abs(*strain - c.strain_percent) > 0.005) continue;
      CheckInsidePath(pvd.string(), "file", *file);
      return vtk / *file;
    }
  }
  return vtk / fmt::format("{}_{}.vtp", series, c.label);
}

std::map<std::string, std::vector<double>> ReadVtkArrays(const fs::path& file) {
  const std::string text = ReadTextFile(file);
  std::map<std::string, std::vector<double>> arrays;
  const std::string open = "<DataArray", close = "</DataArray>";
  for (std::size_t at = text.find(open); at != std::string::npos; at = text.find(open, at + 1)) {
    const std::size_t tag_end = text.find('>', at);
    const std::size_t end = text.find(close, at);
    if (tag_end == std::string::npos || end == std::string::npos) {
      throw Error::BadFile(file.string(), "ends inside a DataArray");
    }
    const std::string tag = text.substr(at, tag_end - at);
    std::string name = "Points";
    if (const std::size_t n = tag.find("Name=\""); n != std::string::npos) {
      name = tag.substr(n + 6, tag.find('"', n + 6) - n - 6);
    }
    if (tag.find("format=\"ascii\"") == std::string::npos) {
      throw Error::BadField(file.string(), name, "not an ASCII array (format=\"ascii\")");
    }
    std::vector<double>& values = arrays[name];
    const char* p = text.c_str() + tag_end + 1;
    const char* const stop = text.c_str() + end;
    while (true) {
      while (p < stop && std::isspace(static_cast<unsigned char>(*p))) ++p;
      if (p >= stop) break;
      char* next = nullptr;
      values.push_back(std::strtod(p, &next));
      if (next == p || next > stop) throw Error::BadField(file.string(), name, "a number");
      p = next;
    }
    at = end;
  }
  return arrays;
}

const std::vector<double>& ArrayOrEmpty(const std::map<std::string, std::vector<double>>& arrays,
                                        const std::string& name) {
  static const std::vector<double> kEmpty;
  const auto it = arrays.find(name);
  return it == arrays.end() ? kEmpty : it->second;
}

const std::vector<double>& Array(const std::map<std::string, std::vector<double>>& arrays,
                                 const std::string& name,
                                 std::size_t size,
                                 const fs::path& file) {
  const auto it = arrays.find(name);
  if (it == arrays.end()) throw Error::BadField(file.string(), name, "no such DataArray");
  if (it->second.size() != size) {
    throw Error::BadField(
        file.string(), name, fmt::format("{} values, found {}", size, it->second.size()));
  }
  return it->second;
}

}  // namespace pebbledem::report
