#pragma once
// A clump library from the vision stage's contours (or from built clumps): every pebble built,
// validated with each check's flag, and the library's files written: the clump files and
// library.json (clump::WriteLibrary), clumps.csv, validation.csv with validation_thresholds.csv,
// count_table.csv, the meshes (meshes/<id>.glb, meshes/library.glb, meshes/preview/) and the
// clump figures (figures/<id>.svg). `pebbledem process` and `pebbledem import` wire it; a program
// linking geometry gets the same library folder.

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "pebbledem/clump/clump.h"
#include "pebbledem/core/progress.h"
#include "pebbledem/geometry/clump_builder.h"
#include "pebbledem/geometry/mesh.h"
#include "pebbledem/geometry/mesh_io.h"
#include "pebbledem/geometry/validation.h"
#include "pebbledem/vision/contour_types.h"

namespace pebbledem::geometry {

// One pebble to build: its contours, where they came from (a photo set's folder, for messages),
// and its true volume where known (a rendered sample's truth.json).
struct PebbleToBuild {
  vision::PebbleContours contours;
  std::filesystem::path source;
  std::optional<double> truth_volume_mm3;
};

// The library being added to (`process --add`): its clumps as they are, first in the new
// library, with their meshes in metres (read back from its meshes/<id>.glb) and its
// count_table.csv's text; `source` is its library.json's source line.
struct EarlierLibrary {
  std::vector<clump::ClumpTemplate> clumps;
  std::vector<TriangleMesh> meshes_m;
  std::string count_table_csv;
  std::string source;
};

// The library in `folder` to add to: every clump of it read (a library with a clump that cannot
// be read is refused, naming each: rewriting its index would drop that clump), its meshes
// (meshes/<id>.glb) and its count_table.csv (empty where it has none). Throws pebbledem::Error.
EarlierLibrary ReadLibraryToAddTo(const std::filesystem::path& folder);

struct LibraryBuildOptions {
  ClumpBuilderOptions builder;
  ValidationOptions validation;
  int threads = 1;
  ProgressOptions progress;
  std::string source;  // library.json's source line for the new clumps ("photos: <folder>")
  std::optional<EarlierLibrary> earlier;
};

struct LibraryBuildFailure {
  std::filesystem::path source;
  std::string message;  // "<source>: <reason>"
};

struct LibraryBuildSummary {
  std::vector<ClumpBuild> built;  // the new clumps, validated, in the pebbles' order
  std::vector<LibraryBuildFailure> failures;
  // What a person should read: each build's flags and each clump's validation warnings as
  // "<id>: <line>", and each preview mesh the decimation refused.
  std::vector<std::string> warnings;
  std::size_t clumps_in_library = 0;  // with the earlier library's
  double build_s = 0.0;
  double validate_s = 0.0;
};

// Builds each pebble (BuildClump, in parallel; one that fails is listed and the others go on),
// validates the clumps (ValidateClump, in parallel) and, where at least one was built, writes
// the library's files into `folder` (see the top of this file). Writes nothing when none was.
LibraryBuildSummary BuildLibrary(const std::vector<PebbleToBuild>& pebbles,
                                 const std::filesystem::path& folder,
                                 const LibraryBuildOptions& options);

// Validates `built` (each with its true volume, where `truth_volumes_mm3` gives one) and writes
// the library's files for them into `folder`, after `options.earlier`'s clumps where given: what
// BuildLibrary does once the clumps are built, and `pebbledem import` with clumps from meshes.
// Fills the summary's warnings, clump count and validation time.
void ValidateAndWriteLibrary(std::vector<ClumpBuild>& built,
                             const std::vector<std::optional<double>>& truth_volumes_mm3,
                             const std::filesystem::path& folder,
                             const LibraryBuildOptions& options,
                             LibraryBuildSummary& summary);

// The library's tables, as text. clumps.csv: one row per clump (spheres, dimensions, volume,
// IoU per view, volume against the visual hull). count_table.csv: each build's sphere count
// table (the volume and IoU as the streamlining went).
std::string ClumpsCsv(const std::vector<clump::ClumpTemplate>& clumps);
std::string CountTableCsv(const std::vector<ClumpBuild>& builds);

// validation.csv (one row per clump: the figures, a pass/warn flag per check from
// JudgeValidation, the status and the warnings) and validation_thresholds.csv (each check's
// limit), atomically.
void WriteValidationTables(const std::filesystem::path& folder,
                           const std::vector<clump::ClumpTemplate>& clumps,
                           const ValidationOptions& options);

// `<id><ext>` per clump (from the `first_each`-th on: the earlier ones are there already, as
// `process --add` finds them) and `library<ext>` with all of them on a grid, in `folder`;
// coordinates in `unit` ("m" or "mm"), which each file states where its format allows
// (WriteScene).
void WriteLibraryMeshes(const std::filesystem::path& folder,
                        MeshFormat format,
                        const std::vector<std::string>& ids,
                        const std::vector<TriangleMesh>& meshes_m,
                        const std::string& unit,
                        std::size_t first_each = 0);

// The library page's meshes, `folder`/<id>.glb in metres: each clump's mesh decimated to
// kPreviewTriangles (DecimateMesh: its volume kept, at most 0.13 mm from the full mesh on the
// sample pebbles), so that the page of a 100-clump library stays under 30 MB; the full meshes
// stay beside them. A mesh the decimation refuses goes in whole, and a line saying so is
// returned. On `threads` threads.
inline constexpr int kPreviewTriangles = 4000;
std::vector<std::string> WritePreviewMeshes(const std::filesystem::path& folder,
                                            const std::vector<std::string>& ids,
                                            const std::vector<TriangleMesh>& meshes_m,
                                            int threads);

// 1 for "m", 1000 for "mm"; throws pebbledem::Error naming `--unit` for anything else.
double UnitScale(const std::string& unit);

}  // namespace pebbledem::geometry
