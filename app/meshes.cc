// `pebbledem export` and `pebbledem import`, and the validation and mesh helpers that `process`
// shares with them.
#include "meshes.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "cli.h"
#include "commands.h"
#include "pebbledem/clump/peer_templates.h"
#include "pebbledem/core/atomic_file.h"
#include "pebbledem/core/config.h"
#include "pebbledem/core/error.h"
#include "pebbledem/core/metadata.h"
#include "pebbledem/core/names.h"
#include "pebbledem/core/parallel.h"
#include "pebbledem/core/progress.h"
#include "pebbledem/geometry/library_build.h"
#include "pebbledem/liggghts/liggghts.h"
#include "pebbledem/solver/compression_config.h"
#include "pebbledem/solver/micro_analysis.h"
#include "pebbledem/study/curve.h"

namespace pebbledem::app {
namespace fs = std::filesystem;

void CheckPebbleSize(const fs::path& file, double length_mm, const std::string& unit) {
  if (length_mm >= kMinPebbleLengthMm && length_mm <= kMaxPebbleLengthMm) return;
  const std::string other = unit == "mm" ? "m" : "mm";
  throw Error::BadValue(file.string(),
                        "size",
                        fmt::format("{:.4g} mm long, reading its lengths in {}", length_mm, unit),
                        fmt::format("a pebble {} to {} mm long: is its unit {} (--unit {})?",
                                    kMinPebbleLengthMm,
                                    kMaxPebbleLengthMm,
                                    other,
                                    other));
}

namespace {

// The metadata's sentence on the units the meshes were read in.
std::string MeshUnitsAssumption(const std::vector<fs::path>& meshes,
                                const std::vector<std::string>& units,
                                bool from_files) {
  std::map<std::string, std::vector<std::string>> by_unit;
  for (std::size_t i = 0; i < meshes.size(); ++i) {
    if (!units[i].empty()) by_unit[units[i]].push_back(meshes[i].filename().string());
  }
  std::vector<std::string> parts;
  for (const auto& [unit, files] : by_unit) {
    parts.push_back(fmt::format("in {}: {}", unit, fmt::join(files, ", ")));
  }
  return fmt::format("Mesh coordinates {} ({}).",
                     fmt::join(parts, "; "),
                     from_files ? "the unit each file states (pebbledem's own meshes, glTF's "
                                  "metre), mm where it states none"
                                : "as --unit says");
}

}  // namespace

namespace {

ProgressOptions QuietProgress(bool quiet) {
  ProgressOptions p;
  p.quiet = quiet;
  return p;
}

// The apparatus of a run folder as the plate finds the bed (its config.toml and specimen.json):
// the container [0, L] x [0, W] x [0, H], its floor and four side walls (open top) facing out,
// and the plate's closed box, centred, its underside at the plate's zero; metres. Empty shapes
// where the bed is a CSV alone.
std::vector<geometry::SceneShape> BedApparatus(const fs::path& bed) {
  if (!fs::is_directory(bed) || !fs::exists(bed / "config.toml") ||
      !fs::exists(bed / "specimen.json")) {
    return {};
  }
  ConfigReader config = ConfigReader::FromFile(bed / "config.toml");
  const solver::CompressionTestOptions o = solver::LoadCompressionTestOptions(config);
  std::ifstream in(bed / "specimen.json");
  double zero = 0.0;  // the plate's
  try {
    nlohmann::json j;
    in >> j;
    zero = solver::SpecimenFromJson(j).plate_zero_m;
  } catch (const nlohmann::json::exception& e) {
    throw Error::BadFile((bed / "specimen.json").string(), e.what());
  }
  // A box's faces as quads (counter-clockwise seen from outside), two triangles each.
  auto box = [](const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, bool with_top) {
    geometry::TriangleMesh m;
    for (int k = 0; k < 8; ++k) {
      m.vertices.emplace_back(
          (k & 1) ? hi.x() : lo.x(), (k & 2) ? hi.y() : lo.y(), (k & 4) ? hi.z() : lo.z());
    }
    std::vector<std::array<int, 4>> quads = {
        {0, 2, 3, 1}, {0, 1, 5, 4}, {1, 3, 7, 5}, {3, 2, 6, 7}, {2, 0, 4, 6}};
    if (with_top) quads.push_back({4, 5, 7, 6});
    for (const auto& q : quads) {
      m.triangles.push_back({q[0], q[1], q[2]});
      m.triangles.push_back({q[0], q[2], q[3]});
    }
    return m;
  };
  const Eigen::Vector3d size(o.container_length_m, o.container_width_m, o.container_height_m);
  const Eigen::Vector3d centre(0.5 * size.x(), 0.5 * size.y(), zero + 0.5 * o.plate_thickness_m);
  const Eigen::Vector3d half(
      0.5 * o.plate_length_m, 0.5 * o.plate_width_m, 0.5 * o.plate_thickness_m);
  return {{"container", box(Eigen::Vector3d::Zero(), size, false), {Eigen::Affine3d::Identity()}},
          {"plate", box(centre - half, centre + half, true), {Eigen::Affine3d::Identity()}}};
}

// The placements of a bed: a run folder's specimen_clumps.csv (or that file itself). Each clump
// is placed by its template's id (`template_id`), or by its index where the file has no ids.
std::vector<std::vector<Eigen::Affine3d>> ReadBed(const fs::path& bed,
                                                  const std::vector<std::string>& library_ids) {
  const std::size_t templates = library_ids.size();
  const fs::path csv = fs::is_directory(bed) ? bed / "specimen_clumps.csv" : bed;
  const study::NumericTable table = study::ReadNumericCsv(csv, {"template_id"});
  const std::vector<std::string> ids = table.Words("template_id");  // empty: placed by index
  const std::size_t t = table.Column("template"), s = table.Column("scale");
  const std::size_t x = table.Column("x_m"), y = table.Column("y_m"), z = table.Column("z_m");
  const std::size_t qw = table.Column("qw"), qx = table.Column("qx"), qy = table.Column("qy"),
                    qz = table.Column("qz");
  std::vector<std::vector<Eigen::Affine3d>> placements(templates);
  for (std::size_t r = 0; r < table.rows.size(); ++r) {
    const auto& row = table.rows[r];
    double index = row[t];
    if (r < ids.size()) {
      const auto found = std::find(library_ids.begin(), library_ids.end(), ids[r]);
      if (found == library_ids.end()) {
        throw Error::BadValue(csv.string(),
                              fmt::format("template_id (line {})", r + 2),
                              fmt::format("\"{}\"", ids[r]),
                              "the id of one of the library's clumps");
      }
      index = static_cast<double>(found - library_ids.begin());
    }
    if (!(index >= 0.0) || index >= static_cast<double>(templates) || index != std::floor(index)) {
      throw Error::BadValue(csv.string(),
                            fmt::format("template (line {})", r + 2),
                            fmt::format("{}", index),
                            fmt::format("an index into the library's {} clumps", templates));
    }
    const Eigen::Quaterniond q(row[qw], row[qx], row[qy], row[qz]);
    Eigen::Affine3d a =
        Eigen::Translation3d(row[x], row[y], row[z]) * q.normalized() * Eigen::Scaling(row[s]);
    placements[static_cast<std::size_t>(index)].push_back(a);
  }
  return placements;
}

}  // namespace

namespace {

// The clumps `--only` names, in the library's order; every clump without it. An id the library
// does not hold is refused, naming the ids it holds.
clump::Library SelectClumps(clump::Library library, std::vector<std::string> only) {
  if (only.empty()) return library;
  for (std::string& id : only) {  // "a, b" as "a,b"
    id.erase(0, id.find_first_not_of(' '));
    id.erase(id.find_last_not_of(' ') + 1);
  }
  for (const std::string& id : only) {
    const bool held = std::any_of(library.clumps.begin(),
                                  library.clumps.end(),
                                  [&](const clump::ClumpTemplate& c) { return c.id == id; });
    if (!held) {
      std::vector<std::string> ids;
      for (const auto& c : library.clumps) ids.push_back(c.id);
      throw Error::BadValue("--only",
                            "clump id",
                            fmt::format("\"{}\"", id.substr(0, 80)),
                            fmt::format("one of the library's: {}", fmt::join(ids, ", ")));
    }
  }
  std::vector<clump::ClumpTemplate> kept;
  for (const auto& c : library.clumps) {
    if (std::find(only.begin(), only.end(), c.id) != only.end()) kept.push_back(c);
  }
  library.clumps = std::move(kept);
  return library;
}

bool IsTemplateFormat(const std::string& format) {
  return format == "csv" || format == "liggghts" || format == "yade" || format == "pfc";
}

clump::PeerFormat PeerFormatOf(const std::string& format) {
  if (format == "csv") return clump::PeerFormat::kCsv;
  if (format == "pfc") return clump::PeerFormat::kPfc;
  return clump::PeerFormat::kYade;
}

// `export --format csv|liggghts|yade|pfc`: the clump templates for other DEM codes, in SI units.
int ExportTemplates(const ExportOptions& options, const clump::Library& library) {
  if (!options.unit.empty() && options.unit != "m") {
    throw Error(fmt::format(
        "--unit {} with --format {}: clump templates are in SI units (metres, kg); expected "
        "--unit m or no --unit",
        options.unit,
        options.format));
  }
  if (!options.bed.empty()) {
    throw Error(
        fmt::format("--bed with --format {}: a bed is written as a mesh (stl, obj, ply, "
                    "glb); templates are the clumps alone",
                    options.format));
  }
  const fs::path out =
      options.output.empty() ? options.library / "templates" / options.format : options.output;
  StagedFolder staged(out);
  const std::vector<fs::path> files =
      options.format == "liggghts"
          ? liggghts::WriteTemplates(library.clumps, options.density_kg_m3, staged.path())
          : clump::WritePeerTemplates(
                library.clumps, PeerFormatOf(options.format), options.density_kg_m3, staged.path());
  staged.Commit(StagedFolder::Mode::kMerge);
  fmt::print("{} clump templates for {} (density {} kg/m3, SI units): {} file{} in {}\n",
             library.clumps.size(),
             options.format,
             options.density_kg_m3,
             files.size(),
             files.size() == 1 ? "" : "s",
             out.string());
  return library.failures.empty() ? 0 : 1;
}

}  // namespace

int RunExport(const Context& ctx, const ExportOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  if (!options.only.empty() && !options.bed.empty()) {
    throw Error(
        "--only with --bed: a bed is written with every clump its run placed; export the "
        "bed without --only");
  }
  const clump::Library library = SelectClumps(clump::ReadLibrary(options.library), options.only);
  for (const auto& f : library.failures) spdlog::error("{}: {}", f.file.string(), f.message);
  if (IsTemplateFormat(options.format)) {
    return ExportTemplates(options, library);
  }
  const geometry::MeshFormat format = geometry::MeshFormatFromString(options.format);

  // One default unit for meshes, export's and import's alike: mm (scans and CAD files come in
  // it); glTF's lengths are metres by its specification.
  const bool gltf = format == geometry::MeshFormat::kGlb;
  if (gltf && !options.unit.empty() && options.unit != "m") {
    throw Error(fmt::format(
        "--unit {} with --format glb: glTF's lengths are metres (glTF 2.0, section 3.5.1); "
        "expected --unit m or no --unit",
        options.unit));
  }
  const std::string unit = !options.unit.empty() ? options.unit : gltf ? "m" : "mm";
  const double scale = geometry::UnitScale(unit);
  const fs::path out = options.output.empty() ? options.library / "meshes" : options.output;
  std::vector<std::string> ids;
  for (const auto& c : library.clumps) ids.push_back(c.id);
  // The bed is read before any mesh is made: a bad bed file costs no meshing.
  std::vector<std::vector<Eigen::Affine3d>> placements;
  if (!options.bed.empty()) {
    placements = ReadBed(options.bed, ids);
    if (std::all_of(
            placements.begin(), placements.end(), [](const auto& p) { return p.empty(); })) {
      throw Error::BadFile(options.bed.string(), "places no clump");
    }
  }
  std::vector<geometry::TriangleMesh> meshes(library.clumps.size());
  {
    Progress progress("meshes", "clumps", library.clumps.size(), QuietProgress(ctx.quiet));
    std::mutex mutex;
    ParallelForEach(library.clumps.size(), ctx.threads, [&](std::size_t i) {
      std::vector<Eigen::Vector4d> spheres;
      for (const clump::Sphere& s : library.clumps[i].spheres) {
        spheres.emplace_back(s.center.x(), s.center.y(), s.center.z(), s.radius);
      }
      meshes[i] = geometry::MeshUnionOfSpheres(spheres, options.subdivisions);
      std::lock_guard lock(mutex);
      progress.Advance();
    });
    progress.Finish();
  }
  // Every file into a staging folder beside `out`, moved into it once all are written: an error
  // on the way leaves `out` as it was (its other files are kept either way).
  StagedFolder staged(out);
  WriteLibraryMeshes(staged.path(), format, ids, meshes, unit);
  std::size_t placed = 0;
  if (!options.bed.empty()) {
    std::vector<geometry::SceneShape> shapes;
    for (std::size_t i = 0; i < meshes.size(); ++i) {
      if (placements[i].empty()) continue;
      geometry::SceneShape shape{ids[i], meshes[i], placements[i]};
      for (Eigen::Affine3d& a : shape.placements) a = Eigen::Scaling(scale) * a;
      placed += placements[i].size();
      shapes.push_back(std::move(shape));
    }
    // The container and the plate, from a run folder: the bed in its apparatus.
    for (geometry::SceneShape& shape : BedApparatus(options.bed)) {
      for (Eigen::Affine3d& a : shape.placements) a = Eigen::Scaling(scale) * a;
      shapes.push_back(std::move(shape));
    }
    geometry::WriteScene(
        staged.path() / ("bed" + std::string(geometry::Extension(format))), format, shapes, unit);
  }
  staged.Commit(StagedFolder::Mode::kMerge);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  fmt::print("{} clump meshes{} as {} ({}) in {:.2f} s ({} threads): {}\n",
             meshes.size(),
             placed > 0 ? fmt::format(" and a bed of {} clumps", placed) : "",
             options.format,
             unit,
             seconds,
             ctx.threads,
             out.string());
  return library.failures.empty() ? 0 : 1;
}

int RunImport(const Context& ctx, const ImportOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  CheckLibraryOutput(options.output, options.force);
  options.builder.Validate();
  options.validation.Validate();
  if (!options.unit.empty())
    geometry::UnitScale(options.unit);  // refuses another unit before any work
  std::vector<std::optional<geometry::ClumpBuild>> builds(options.meshes.size());
  std::vector<std::string> units(options.meshes.size());  // each mesh's, as read
  std::vector<std::string> errors(options.meshes.size());
  // A mesh's file name becomes its clump's id and file names: one that is not a safe name, that
  // is one of the library's own (library.json, metadata.json), or that an earlier mesh has, is
  // refused before any work, in the order given.
  std::map<std::string, fs::path> owner;
  for (std::size_t i = 0; i < options.meshes.size(); ++i) {
    const fs::path& file = options.meshes[i];
    const std::string id = file.stem().string();
    try {
      CheckSafeId(file.string(), "file name", id);
      CheckIdNotReserved(file.string(), "file name", id, {"library", "metadata"});
      const auto [it, fresh] = owner.emplace(id, file);
      if (!fresh) {
        throw Error::BadValue(
            file.string(),
            "file name",
            fmt::format("\"{}\"", id),
            fmt::format("a name no other mesh has ({} has it: the clump id)", it->second.string()));
      }
    } catch (const Error& e) {
      errors[i] = e.what();
    }
  }
  {
    Progress progress("meshes", "meshes", options.meshes.size(), QuietProgress(ctx.quiet));
    std::mutex mutex;
    ParallelForEach(options.meshes.size(), ctx.threads, [&](std::size_t i) {
      const fs::path& file = options.meshes[i];
      if (!errors[i].empty()) {
        std::lock_guard lock(mutex);
        progress.Advance();
        return;
      }
      try {
        // The unit the file states (pebbledem's own meshes, glTF) unless --unit says it; one
        // that contradicts the file is refused rather than guessed between.
        const std::string stated = geometry::StatedLengthUnit(file);
        if (!options.unit.empty() && !stated.empty() && stated != options.unit) {
          throw Error::BadValue(file.string(),
                                "length unit",
                                fmt::format("--unit {}", options.unit),
                                fmt::format("{}, as the file states (leave --unit out)", stated));
        }
        units[i] = !options.unit.empty() ? options.unit : !stated.empty() ? stated : "mm";
        geometry::TriangleMesh mesh = geometry::ReadMesh(file, options.max_triangles);
        const double to_mm = 1000.0 / geometry::UnitScale(units[i]);
        for (Eigen::Vector3d& v : mesh.vertices) v *= to_mm;
        CheckPebbleSize(file, geometry::BoundingBox(mesh).sizes().maxCoeff(), units[i]);
        builds[i] = geometry::BuildClumpFromMesh(
            mesh, file.stem().string(), file.string(), options.builder);
      } catch (const Error& e) {
        errors[i] = e.what();
      }
      std::lock_guard lock(mutex);
      progress.Advance();
    });
    progress.Finish();
  }
  std::vector<geometry::ClumpBuild> built;
  for (auto& b : builds) {
    if (b) built.push_back(std::move(*b));
  }
  std::size_t failures = 0;
  for (const std::string& e : errors) {
    if (!e.empty()) ++failures;
  }
  if (!built.empty()) {
    // Written in a staging folder and moved into place whole (see RunProcess).
    StagedFolder staged(options.output);
    const fs::path out = staged.path();
    geometry::LibraryBuildOptions write;
    write.validation = options.validation;
    write.threads = ctx.threads;
    write.source = "meshes";
    geometry::LibraryBuildSummary written;
    geometry::ValidateAndWriteLibrary(built, {}, out, write, written);
    for (const std::string& w : written.warnings) spdlog::warn("{}", w);
    RunMetadata meta;
    meta.command = "import";
    meta.arguments = ctx.arguments;
    meta.threads = ctx.threads;
    meta.timings_s = {
        {"import",
         std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()}};
    meta.assumptions = {
        MeshUnitsAssumption(options.meshes, units, options.unit.empty()),
        fmt::format("Each mesh is moved to its centroid and principal axes (X the longest), "
                    "voxelised at length / {}, and filled with {} inscribed spheres, placed "
                    "greedily.",
                    options.builder.voxels_along_length,
                    options.builder.target_spheres)};
    meta.notes = {{"clumps", built.size()}, {"failures", failures}};
    WriteRunMetadata(out / "metadata.json", meta);
    staged.Commit(StagedFolder::Mode::kReplace);
    fmt::print("{} clump{} from meshes: {}\n",
               built.size(),
               built.size() == 1 ? "" : "s",
               (options.output / "library.json").string());
  }
  if (failures > 0) {
    spdlog::error("{} of {} meshes failed:", failures, options.meshes.size());
    for (const std::string& e : errors) {
      if (!e.empty()) spdlog::error("  {}", e);
    }
    return 1;
  }
  return 0;
}

Subcommand AddExportCommand(CLI::App& app) {
  auto o = std::make_shared<ExportOptions>();
  auto* cmd = app.add_subcommand(
      "export",
      "Clump library to meshes (STL, OBJ, PLY, glTF: each clump, all on a grid, a bed) or to "
      "clump templates for other DEM codes (CSV, LIGGGHTS, Yade, PFC)");
  cmd->add_option("LIBRARY", o->library, "Clump library folder")->required();
  cmd->add_option("--format",
                  o->format,
                  "Mesh format (stl, obj, ply, glb), or clump templates for other DEM codes "
                  "(csv, liggghts, yade, pfc)")
      ->check(CLI::IsMember({"stl", "obj", "ply", "glb", "csv", "liggghts", "yade", "pfc"}))
      ->capture_default_str();
  cmd->add_option("--only", o->only, "These clump ids alone (comma-separated)")->delimiter(',');
  cmd->add_option("--density",
                  o->density_kg_m3,
                  "Clump templates: the density of their masses and inertia, kg/m3")
      ->check(NumberFrom(0.0, false))
      ->capture_default_str();
  cmd->add_option("-o,--output",
                  o->output,
                  "Folder to write (default: LIBRARY/meshes; templates: LIBRARY/templates/FORMAT)");
  cmd->add_option("--unit", o->unit, "Length unit of the meshes")
      ->check(CLI::IsMember({"m", "mm"}))
      ->capture_default_str();
  cmd->add_option("--subdivisions",
                  o->subdivisions,
                  "Refinements of the union-of-spheres mesh (each about x4 triangles)")
      ->check(CLI::Range(0, 4))
      ->capture_default_str();
  cmd->add_option(
      "--bed",
      o->bed,
      "Also the placed bed: a run folder (its specimen_clumps.csv) or such a CSV, as one scene");
  return {cmd, [o](const Context& ctx) { return RunExport(ctx, *o); }};
}

Subcommand AddImportCommand(CLI::App& app) {
  auto o = std::make_shared<ImportOptions>();
  auto* cmd = app.add_subcommand(
      "import", "Closed meshes (STL, OBJ, PLY, glTF: 3D scans of pebbles) to a clump library");
  cmd->add_option("MESHES", o->meshes, "Mesh files, one pebble each")->required();
  cmd->add_option("-o,--output", o->output, "Library folder to write (a new one)")->required();
  cmd->add_flag("--force", o->force, "Replace the library already in the output folder, whole");
  cmd->add_option("--unit", o->unit, "Length unit of the meshes")
      ->check(CLI::IsMember({"m", "mm"}))
      ->capture_default_str();
  cmd->add_option("--max-triangles",
                  o->max_triangles,
                  "Refuse a mesh file that declares more triangles (a PLY header, a binary "
                  "STL's count), before reading it")
      ->check(NumberFrom(0.0, false))
      ->capture_default_str();
  cmd->add_option("--spheres", o->builder.target_spheres, "Spheres per clump")
      ->capture_default_str();
  cmd->add_option("--voxels",
                  o->builder.voxels_along_length,
                  "Voxels along the length for the sphere placement")
      ->capture_default_str();
  return {cmd, [o](const Context& ctx) { return RunImport(ctx, *o); }};
}

}  // namespace pebbledem::app
