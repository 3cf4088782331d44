// A library from contours: the clumps built and validated in parallel, then the library's files
// (library_build.h).
#include "pebbledem/geometry/library_build.h"

#include <chrono>
#include <exception>
#include <fstream>
#include <mutex>
#include <sstream>

#include <fmt/format.h>

#include "pebbledem/core/atomic_file.h"
#include "pebbledem/core/csv.h"
#include "pebbledem/core/error.h"
#include "pebbledem/core/parallel.h"

namespace pebbledem::geometry {
namespace fs = std::filesystem;

namespace {

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

EarlierLibrary ReadLibraryToAddTo(const fs::path& folder) {
  const clump::Library library = clump::ReadLibrary(folder);
  if (!library.failures.empty()) {
    std::string files;
    for (const auto& f : library.failures) files += "; " + f.message;
    throw Error::BadFile((folder / "library.json").string(),
                         fmt::format("lists {} clump(s) that cannot be read, which --add would "
                                     "drop: expected every clump readable{}",
                                     library.failures.size(),
                                     files));
  }
  EarlierLibrary earlier;
  earlier.clumps = library.clumps;
  earlier.source = library.source;
  for (const auto& c : library.clumps) {
    earlier.meshes_m.push_back(ReadMesh(folder / "meshes" / (c.id + ".glb")));
  }
  const fs::path count_table = folder / "count_table.csv";
  if (fs::is_regular_file(count_table)) {
    earlier.count_table_csv = ReadTextFile(count_table);
  }
  return earlier;
}

void ValidateAndWriteLibrary(std::vector<ClumpBuild>& built,
                             const std::vector<std::optional<double>>& truth_volumes_mm3,
                             const fs::path& folder,
                             const LibraryBuildOptions& options,
                             LibraryBuildSummary& summary) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<TriangleMesh> meshes(built.size());
  ParallelForEach(built.size(), options.threads, [&](std::size_t i) {
    const std::optional<double> truth =
        i < truth_volumes_mm3.size() ? truth_volumes_mm3[i] : std::nullopt;
    meshes[i] = ValidateClump(built[i], options.validation, truth);
  });
  summary.validate_s = SecondsSince(start);

  std::vector<clump::ClumpTemplate> clumps;
  std::vector<std::string> ids;
  for (const ClumpBuild& b : built) {
    for (const std::string& flag : b.summary.flags) {
      summary.warnings.push_back(fmt::format("{}: {}", b.clump.id, flag));
    }
    for (const std::string& w : b.clump.validation->warnings) {
      summary.warnings.push_back(fmt::format("{}: {}", b.clump.id, w));
    }
    clumps.push_back(b.clump);
    ids.push_back(b.clump.id);
  }
  // The earlier library's clumps first, as they were, then the new ones.
  std::vector<clump::ClumpTemplate> all;
  std::vector<std::string> all_ids;
  std::vector<TriangleMesh> all_meshes;
  std::string count_table = CountTableCsv(built);
  std::string source = options.source;
  if (options.earlier) {
    const EarlierLibrary& e = *options.earlier;
    all = e.clumps;
    for (const auto& c : e.clumps) all_ids.push_back(c.id);
    all_meshes = e.meshes_m;
    if (!e.count_table_csv.empty()) count_table = AppendCsvRows(e.count_table_csv, count_table);
    source = fmt::format("{}; added: {}", e.source, options.source);
  }
  const std::size_t first_new = all.size();
  all.insert(all.end(), clumps.begin(), clumps.end());
  all_ids.insert(all_ids.end(), ids.begin(), ids.end());
  all_meshes.insert(all_meshes.end(), meshes.begin(), meshes.end());
  summary.clumps_in_library = all.size();

  // Clump files, then library.json last (WriteLibrary), then the tables, meshes and figures.
  clump::WriteLibrary(folder, source, all);
  WriteTextAtomically(folder / "clumps.csv", ClumpsCsv(all));
  WriteValidationTables(folder, all, options.validation);
  WriteLibraryMeshes(folder / "meshes", MeshFormat::kGlb, all_ids, all_meshes, "m", first_new);
  for (std::string& w :
       WritePreviewMeshes(folder / "meshes" / "preview", ids, meshes, options.threads)) {
    summary.warnings.push_back(std::move(w));
  }
  WriteTextAtomically(folder / "count_table.csv", count_table);
  for (const ClumpBuild& b : built) {
    WriteTextAtomically(folder / "figures" / fmt::format("{}.svg", b.clump.id), ClumpFigureSvg(b));
  }
}

LibraryBuildSummary BuildLibrary(const std::vector<PebbleToBuild>& pebbles,
                                 const fs::path& folder,
                                 const LibraryBuildOptions& options) {
  options.builder.Validate();
  options.validation.Validate();
  if (options.earlier && options.earlier->meshes_m.size() != options.earlier->clumps.size()) {
    throw Error(fmt::format("BuildLibrary: the earlier library has {} clumps and {} meshes",
                            options.earlier->clumps.size(),
                            options.earlier->meshes_m.size()));
  }
  LibraryBuildSummary summary;
  const auto start = std::chrono::steady_clock::now();
  std::vector<std::optional<ClumpBuild>> builds(pebbles.size());
  std::vector<std::string> errors(pebbles.size());
  if (!pebbles.empty()) {
    Progress progress("clumps", "clumps", pebbles.size(), options.progress);
    std::mutex mutex;
    ParallelForEach(pebbles.size(), options.threads, [&](std::size_t i) {
      try {
        builds[i] = BuildClump(pebbles[i].contours, options.builder);
      } catch (const Error& e) {
        errors[i] = fmt::format("{}: {}", pebbles[i].source.string(), e.what());
      } catch (const std::exception& e) {  // out of memory on absurd contours: still one item
        errors[i] =
            fmt::format("{}: the clump could not be built ({}): check its contours' scale and size",
                        pebbles[i].source.string(),
                        e.what());
      }
      std::lock_guard lock(mutex);
      progress.Advance();
    });
    progress.Finish();
  }
  summary.build_s = SecondsSince(start);
  std::vector<std::optional<double>> truth_volumes;
  for (std::size_t i = 0; i < pebbles.size(); ++i) {
    if (!errors[i].empty()) summary.failures.push_back({pebbles[i].source, errors[i]});
    if (!builds[i]) continue;
    summary.built.push_back(std::move(*builds[i]));
    truth_volumes.push_back(pebbles[i].truth_volume_mm3);
  }
  if (!summary.built.empty()) {
    ValidateAndWriteLibrary(summary.built, truth_volumes, folder, options, summary);
  }
  return summary;
}

}  // namespace pebbledem::geometry
