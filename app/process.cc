// `pebbledem process`: photo sets to scaled contours (the vision stage), with progress, in
// parallel over pebbles, or a `contours/` folder written earlier read back; then the library
// (geometry::BuildLibrary). A bad photo set is listed at the end and the others go on.
#include <algorithm>
#include <chrono>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "cli.h"
#include "commands.h"
#include "pebbledem/clump/clump.h"
#include "pebbledem/core/atomic_file.h"
#include "pebbledem/core/csv.h"
#include "pebbledem/core/error.h"
#include "pebbledem/core/metadata.h"
#include "pebbledem/core/names.h"
#include "pebbledem/core/progress.h"
#include "pebbledem/geometry/library_build.h"
#include "pebbledem/vision/batch.h"
#include "pebbledem/vision/contour_read.h"

namespace pebbledem::app {
namespace fs = std::filesystem;

namespace {

std::string SummaryCsv(const vision::BatchSummary& summary) {
  std::ostringstream out;
  out << "id,length_mm,width_mm,height_mm,front_area_mm2,left_area_mm2,top_area_mm2,"
         "front_sigma_px,left_sigma_px,top_sigma_px,warnings,photo_set\n";
  for (const auto& p : summary.pebbles) {
    const auto& c = p.contours;
    out << fmt::format(
        "{},{:.4f},{:.4f},{:.4f},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f},{},\"{}\"\n",
        c.id,
        c.length_mm,
        c.width_mm,
        c.height_mm,
        c.view(vision::View::kFront).area_mm2(),
        c.view(vision::View::kLeft).area_mm2(),
        c.view(vision::View::kTop).area_mm2(),
        c.view(vision::View::kFront).sigma_px,
        c.view(vision::View::kLeft).sigma_px,
        c.view(vision::View::kTop).sigma_px,
        c.warnings.size(),
        p.photo_set.string());
  }
  return out.str();
}

// A photo set's true volume, where it ships one (truth.json's volume_mm3, as the rendered
// samples do); a malformed file is said and skipped.
std::optional<double> TruthVolume(const fs::path& photo_set) {
  const fs::path file = photo_set / "truth.json";
  if (!fs::is_regular_file(file)) return std::nullopt;
  try {
    std::ifstream in(file);
    const nlohmann::json j = nlohmann::json::parse(in);
    if (j.contains("volume_mm3") && j["volume_mm3"].is_number() && j["volume_mm3"] > 0) {
      return j["volume_mm3"].get<double>();
    }
    spdlog::warn("{}: volume_mm3: expected a number > 0; no true volume for this pebble",
                 file.string());
  } catch (const nlohmann::json::exception& e) {
    spdlog::warn(
        "{}: not valid JSON ({}); no true volume for this pebble", file.string(), e.what());
  }
  return std::nullopt;
}

// `message` with the staging folder's path put back to the output's (the vision stage names the
// QA images it wrote where they will be).
std::string Unstaged(std::string message, const StagedFolder& staged) {
  const std::string from = staged.path().string(), to = staged.final_path().string();
  for (std::size_t at = message.find(from); at != std::string::npos;
       at = message.find(from, at + to.size())) {
    message.replace(at, from.size(), to);
  }
  return message;
}

}  // namespace

void CheckLibraryOutput(const fs::path& output, bool replace, bool add) {
  std::error_code ec;
  if (add) {
    if (!fs::is_regular_file(output / "library.json", ec)) {
      throw Error::BadField(output.string(),
                            "--output",
                            "holds no library (no library.json): --add adds to a library; "
                            "expected the folder of one (or drop --add to make a new library)");
    }
    return;
  }
  if (!fs::exists(output, ec)) return;
  if (!fs::is_directory(output, ec)) {
    throw Error::BadField(output.string(), "--output", "is a file: expected a library folder");
  }
  if (fs::is_empty(output, ec)) return;
  const bool library = fs::exists(output / "library.json", ec) ||
                       fs::exists(output / "contours" / "summary.csv", ec);
  if (!replace) {
    throw Error::BadField(
        output.string(),
        "--output",
        library ? "holds a library already: expected a new folder (--force replaces this "
                  "library whole)"
                : "is a folder that is not empty: expected a new or empty folder");
  }
  if (!library) {
    throw Error::BadField(output.string(),
                          "--output",
                          "holds no library (no library.json) and is not empty: --force replaces "
                          "only a library; expected a new or empty folder");
  }
}

namespace {

// The vision stage over the photo sets into `contours_dir`, with its progress, summary.csv (after
// the earlier library's rows, with --add) and metadata.json; the pebbles it finished, to build.
std::vector<geometry::PebbleToBuild> RunVisionStage(const Context& ctx,
                                                    const ProcessOptions& options,
                                                    bool adding,
                                                    const std::vector<std::string>& taken_ids,
                                                    const fs::path& contours_dir,
                                                    RunMetadata& meta,
                                                    std::vector<vision::BatchFailure>& failures) {
  vision::BatchOptions batch;
  batch.contour = options.contour;
  batch.threads = ctx.threads;
  // contours/summary.csv and metadata.json; the library's library.json (and
  // meshes/library.glb) and metadata.json, which a clump's <id>.json would overwrite.
  batch.reserved_ids = {"summary.csv", "metadata.json", "library", "metadata"};
  if (adding) {
    batch.taken_ids = taken_ids;
    batch.taken_by = options.output.string();
  }
  std::unique_ptr<Progress> progress;
  ProgressOptions progress_options;
  progress_options.quiet = ctx.quiet;
  batch.progress = [&](std::size_t done, std::size_t total) {
    if (!progress)
      progress = std::make_unique<Progress>("photo sets", "sets", total, progress_options);
    progress->Set(done);
  };
  const vision::BatchSummary summary =
      vision::ProcessPhotoSets(options.photos, contours_dir, batch);
  if (progress) progress->Finish();

  for (const auto& p : summary.pebbles) {
    for (const std::string& w : p.contours.warnings) {
      spdlog::warn("{}: {}", p.photo_set.string(), w);
    }
  }
  // With --add, the library's earlier rows first (its summary.csv, copied), then the new.
  std::string summary_csv = SummaryCsv(summary);
  if (adding && fs::is_regular_file(contours_dir / "summary.csv")) {
    const std::string before = ReadTextFile(contours_dir / "summary.csv");
    summary_csv = AppendCsvRows(before, summary_csv);
  }
  WriteTextAtomically(contours_dir / "summary.csv", summary_csv);
  meta.timings_s = {{"vision", summary.seconds}};
  meta.assumptions = {
      "Views are orthographic (a telecentric lens or a distant camera): one scale per view.",
      "A view's long axis is the principal axis of its silhouette; length and height are the "
      "silhouette's extents along and across it.",
      fmt::format("Edge stage: LoG sigma {} px (0: min(width, height) / 450, at least 1.2), "
                  "hysteresis {} / {} x the gradient's robust spread, edges blurred more than {} "
                  "px (0: max(3, 1.5 sigma)) rejected as shadow; where the LoG outline does not "
                  "close, the rim's dark line {} and the region step (colour) {}; where it "
                  "closes on a colour photograph, the colour check {}.",
                  options.contour.edge.sigma_px,
                  options.contour.edge.high_threshold,
                  options.contour.edge.low_threshold,
                  options.contour.edge.max_edge_blur_px,
                  options.contour.edge.dark_line ? "is tried" : "is off",
                  options.contour.edge.region_fallback ? "is tried" : "is off",
                  options.contour.edge.colour_check
                      ? "keeps the outline where the region step agrees"
                      : "is off")};
  meta.notes = {{"pebbles", summary.pebbles.size()}, {"failures", summary.failures.size()}};
  WriteRunMetadata(contours_dir / "metadata.json", meta);

  // The command's results on stdout, as simulate's; progress and warnings on stderr.
  fmt::print("{} pebbles in {:.2f} s ({} threads): contours, masks and QA images in {}\n",
             summary.pebbles.size(),
             summary.seconds,
             batch.threads,
             (options.output / "contours").string());
  failures = summary.failures;
  std::vector<geometry::PebbleToBuild> pebbles;
  for (const auto& p : summary.pebbles) {
    pebbles.push_back({p.contours, p.photo_set, TruthVolume(p.photo_set)});
  }
  return pebbles;
}

// `contours_dir`/summary.csv (copied from the folder read) with the rows of the clumps built
// alone, so that it lists what the library holds.
void KeepSummaryRows(const fs::path& contours_dir, const std::vector<geometry::ClumpBuild>& built) {
  const fs::path file = contours_dir / "summary.csv";
  if (!fs::is_regular_file(file)) return;
  std::string kept;
  std::istringstream rows(ReadTextFile(file));
  bool header = true;
  for (std::string line; std::getline(rows, line); header = false) {
    const std::vector<std::string> cells = SplitCsvLine(line);
    const bool built_here =
        !cells.empty() && std::any_of(built.begin(), built.end(), [&](const auto& b) {
          return b.clump.id == cells[0];
        });
    if (header || built_here) kept += line + "\n";
  }
  WriteTextAtomically(file, kept);
}

// True where a vision stage option differs from its default (given on the command line).
bool VisionOptionsGiven(const vision::ContourOptions& o) {
  const vision::ContourOptions d;
  return o.edge.sigma_px != d.edge.sigma_px || o.edge.high_threshold != d.edge.high_threshold ||
         o.edge.low_threshold != d.edge.low_threshold ||
         o.edge.max_edge_blur_px != d.edge.max_edge_blur_px ||
         o.edge.region_fallback != d.edge.region_fallback || o.edge.dark_line != d.edge.dark_line ||
         o.edge.colour_check != d.edge.colour_check || o.samples != d.samples ||
         o.max_megapixels != d.max_megapixels;
}

// `process CONTOURS`: a vision stage's `contours/` folder, written earlier, read back instead of
// the photographs, and copied whole into the new library's `contours/` (its QA images, masks and
// summary.csv). An id that is one of the library's own file names is a failure.
std::vector<geometry::PebbleToBuild> ReadContoursStage(
    const ProcessOptions& options,
    const fs::path& contours_dir,
    RunMetadata& meta,
    std::vector<vision::BatchFailure>& failures) {
  const auto start = std::chrono::steady_clock::now();
  const vision::ContoursFolder read = vision::ReadContoursFolder(options.photos);
  for (const auto& f : read.failures) failures.push_back({f.folder, f.message});
  std::vector<geometry::PebbleToBuild> pebbles;
  for (const auto& p : read.pebbles) {
    // The id is its folder's name (ReadContours), so no two are alike; the library's own file
    // names are refused.
    try {
      CheckIdNotReserved((p.folder / "contours.json").string(),
                         "id",
                         p.contours.id,
                         {"library", "metadata", "summary.csv", "metadata.json"});
    } catch (const Error& e) {
      failures.push_back({p.folder, e.what()});
      continue;
    }
    // The photo set the contours were measured in, where it is still there, for its truth.json.
    const fs::path photo_set = p.contours.view(vision::View::kFront).image.parent_path();
    pebbles.push_back({p.contours, p.folder, TruthVolume(photo_set)});
  }
  // The folder copied whole (its QA images, masks and the stage's metadata.json); its
  // summary.csv is cut to the pebbles built once they are (KeepSummaryRows).
  fs::copy(options.photos, contours_dir, fs::copy_options::recursive);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  meta.timings_s = {{"contours read", seconds}};
  meta.assumptions = {fmt::format(
      "Contours read from {} (written earlier by the vision stage, whose own metadata.json is "
      "copied with them into contours/): the photographs were not processed again, and the "
      "vision stage's options do not apply.",
      options.photos.string())};
  meta.notes = {{"pebbles", pebbles.size()}, {"failures", failures.size()}};
  if (VisionOptionsGiven(options.contour)) {
    spdlog::warn(
        "{}: contours written earlier are read as they are: the vision stage's options given "
        "(--sigma, thresholds, --max-edge-blur, --samples, --no-region-step, --no-colour-check, "
        "--max-megapixels) do not apply; process the photo sets to use them",
        options.photos.string());
  }
  fmt::print("{} pebbles' contours read in {:.2f} s from {}\n",
             pebbles.size(),
             seconds,
             options.photos.string());
  return pebbles;
}

}  // namespace

int RunProcess(const Context& ctx, const ProcessOptions& options) {
  CheckLibraryOutput(options.output, options.force, options.add);
  options.builder.Validate();
  options.validation.Validate();
  const bool from_contours = vision::IsContoursFolder(options.photos);
  if (!from_contours && fs::is_regular_file(options.photos / "contours.json")) {
    throw Error::BadField(options.photos.string(),
                          "PHOTOS",
                          fmt::format("is one pebble's contours: expected photo sets, or the "
                                      "contours folder that holds it ({})",
                                      options.photos.parent_path().string()));
  }
  if (!from_contours && fs::is_regular_file(options.photos / "library.json") &&
      fs::is_directory(options.photos / "contours")) {
    throw Error::BadField(options.photos.string(),
                          "PHOTOS",
                          fmt::format("is a clump library: expected photo sets, or its contours "
                                      "folder ({}) to build it again from its contours",
                                      (options.photos / "contours").string()));
  }
  if (from_contours && options.add) {
    throw Error::BadField(options.photos.string(),
                          "PHOTOS",
                          "is a contours folder written earlier: --add takes photo sets; "
                          "expected photo sets (or drop --add to build a new library from "
                          "these contours)");
  }
  // --add: the library's clumps, every one of them read, with their meshes.
  std::optional<geometry::EarlierLibrary> earlier;
  if (options.add) earlier = geometry::ReadLibraryToAddTo(options.output);
  // Everything is written in a staging folder beside the output and moved into place at the
  // end: an error on the way leaves the output as it was, and a replaced library leaves no file
  // of its own behind.
  StagedFolder staged(options.output);
  const fs::path out = staged.path();
  if (earlier) {
    // The library as it is, then the new pebbles written over the copy; its report page is
    // left out (it would show the library without them: `pebbledem report` draws the new one).
    for (const auto& entry : fs::directory_iterator(options.output)) {
      const std::string name = entry.path().filename().string();
      if (name == "report.html") continue;
      fs::copy(entry.path(), out / name, fs::copy_options::recursive);
    }
    std::error_code ec;
    fs::remove_all(out / "figures" / "report", ec);
  }
  RunMetadata meta;
  meta.command = "process";
  meta.arguments = ctx.arguments;
  meta.threads = ctx.threads;
  std::vector<vision::BatchFailure> failures;
  std::vector<std::string> taken_ids;
  if (earlier) {
    for (const auto& c : earlier->clumps) taken_ids.push_back(c.id);
  }
  const fs::path contours_dir = out / "contours";
  const std::vector<geometry::PebbleToBuild> pebbles =
      from_contours
          ? ReadContoursStage(options, contours_dir, meta, failures)
          : RunVisionStage(
                ctx, options, earlier.has_value(), taken_ids, contours_dir, meta, failures);
  const std::size_t sets = pebbles.size() + failures.size();

  geometry::LibraryBuildOptions build;
  build.builder = options.builder;
  build.validation = options.validation;
  build.threads = ctx.threads;
  build.progress.quiet = ctx.quiet;
  build.source =
      fmt::format("{}: {}", from_contours ? "contours" : "photos", options.photos.string());
  build.earlier = earlier;
  const geometry::LibraryBuildSummary built = geometry::BuildLibrary(pebbles, out, build);
  for (const auto& f : built.failures) failures.push_back({f.source, f.message});
  if (from_contours) KeepSummaryRows(contours_dir, built.built);
  for (const std::string& w : built.warnings) spdlog::warn("{}", w);
  if (!built.built.empty()) {
    meta.timings_s.emplace_back("clump builder", built.build_s);
    meta.timings_s.emplace_back("validation", built.validate_s);
    meta.notes.emplace_back("clumps", built.clumps_in_library);
    if (earlier) meta.notes.emplace_back("clumps_added", built.built.size());
    meta.assumptions.push_back(fmt::format(
        "Clump builder {}: {} x {} circles, {} spheres at most, streamlining stops before the "
        "union loses {:.0f} % of its volume; IoU and volume figures on a voxel grid of "
        "length / {}; mass properties of the union exact (slices, stated error estimate).",
        ToString(options.builder.builder),
        options.builder.circles_front,
        options.builder.circles_left,
        options.builder.target_spheres,
        100.0 * options.builder.volume_tolerance,
        options.builder.voxels_along_length));
    meta.assumptions.push_back(fmt::format(
        "Validation: CGAL union-of-balls mesh refined {} times; Hausdorff distances sampled at "
        "mesh vertices and triangle centroids against the visual hull's voxel surface; a photo "
        "set's truth.json volume_mm3, where present, is the true volume; thresholds in "
        "validation_thresholds.csv.",
        options.validation.mesh_subdivisions));
    WriteRunMetadata(out / "metadata.json", meta);
    double mean_spheres = 0.0;
    for (const auto& b : built.built) mean_spheres += static_cast<double>(b.clump.spheres.size());
    fmt::print("{} clumps ({}, {:.1f} spheres on average) in {:.2f} s: {}\n",
               built.built.size(),
               ToString(options.builder.builder),
               mean_spheres / static_cast<double>(built.built.size()),
               built.build_s,
               (options.output / "library.json").string());
  }
  // Every photo set failed: an earlier library replaced (--force) or added to (--add) is kept
  // as it was rather than lost; a new folder keeps the failed sets' QA images to look at (from
  // contours read back there is nothing new to look at, and nothing is written).
  if (!built.built.empty() || (!from_contours && !fs::exists(options.output / "library.json"))) {
    const bool replacing = fs::exists(options.output / "library.json");
    staged.Commit(StagedFolder::Mode::kReplace);
    if (earlier) {
      fmt::print(
          "added {} clumps to the library in {} ({} in all; `pebbledem report {}` draws its page "
          "again)\n",
          built.built.size(),
          options.output.string(),
          built.clumps_in_library,
          options.output.string());
    } else if (replacing) {
      fmt::print(
          "replaced the earlier library in {} whole (its report.html too: `pebbledem "
          "report {}` writes the new one)\n",
          options.output.string(),
          options.output.string());
    }
  } else if (fs::exists(options.output / "library.json")) {
    spdlog::error("no clump was built: the library in {} is kept as it was",
                  options.output.string());
  } else {
    spdlog::error("no clump was built: nothing written to {}", options.output.string());
  }
  if (!failures.empty()) {
    spdlog::error("{} of {} {} failed:",
                  failures.size(),
                  sets,
                  from_contours ? "pebbles' contours" : "photo sets");
    for (const auto& f : failures) spdlog::error("  {}", Unstaged(f.message, staged));
    return 1;
  }
  return 0;
}

Subcommand AddProcessCommand(CLI::App& app) {
  auto o = std::make_shared<ProcessOptions>();
  auto& edge = o->contour.edge;
  auto* cmd = app.add_subcommand(
      "process",
      "Photo sets (front/left/top + pebble.toml), or their contours, to a clump library");
  cmd->add_option("PHOTOS",
                  o->photos,
                  "A photo-set folder, a folder of them, or a library's contours/ folder")
      ->required();
  cmd->add_option("-o,--output", o->output, "Library folder to write (a new one)")->required();
  auto* cmd_force =
      cmd->add_flag("--force", o->force, "Replace the library already in the output folder, whole");
  cmd->add_flag("--add",
                o->add,
                "Add the photo sets' clumps to the library already in the output folder (its "
                "clumps kept; an id it holds is refused)")
      ->excludes(cmd_force);
  cmd->add_option("--sigma",
                  edge.sigma_px,
                  "LoG sigma in pixels (0: min(width, height) / 450, at least 1.2)")
      ->capture_default_str();
  cmd->add_option("--high-threshold",
                  edge.high_threshold,
                  "Edge hysteresis, start (x the gradient's robust spread)")
      ->capture_default_str();
  cmd->add_option("--low-threshold",
                  edge.low_threshold,
                  "Edge hysteresis, continue (x the gradient's robust spread)")
      ->capture_default_str();
  cmd->add_option("--max-megapixels",
                  o->contour.max_megapixels,
                  "Refuse photographs above this many million pixels, before decoding them")
      ->capture_default_str();
  cmd->add_flag(
      "!--no-region-step",
      edge.region_fallback,
      "Where the LoG outline does not close, do not look for the pebble by its colour (default: "
      "a chromaticity seed refined by GrabCut); the view fails unless the rim's dark line "
      "closes it");
  cmd->add_flag("!--no-dark-line",
                edge.dark_line,
                "Where the LoG outline does not close, do not close it along the rim's dark line "
                "(default: tried, and weighed against the region step: a neutral stone's shaded "
                "side meeting its shadow)");
  cmd->add_flag("!--no-colour-check",
                edge.colour_check,
                "Keep a closed LoG outline as it is (default: on a colour photograph, keep it "
                "where the region step agrees; a grey stone's outline on grey card takes in "
                "the halo where it meets the sheet)");
  cmd->add_option("--max-edge-blur",
                  edge.max_edge_blur_px,
                  "Edges softer than this (px) are shadow, not pebble (0: max(3, 1.5 sigma))")
      ->capture_default_str();
  cmd->add_option("--samples", o->contour.samples, "Points per sampled curve, x = 0..100")
      ->capture_default_str();
  auto builder_name = std::make_shared<std::string>("three-view");
  cmd->add_option(
         "--builder", *builder_name, "Clump builder: three-view (the paper's) or visual-hull")
      ->check(CLI::IsMember(geometry::kBuilderNames.Names()))
      ->capture_default_str();
  auto& builder = o->builder;
  cmd->add_option("--spheres", builder.target_spheres, "Target sphere count per clump")
      ->capture_default_str();
  cmd->add_option("--circles-front",
                  builder.circles_front,
                  "Circles of eq. (2) in the front view (slices along X)")
      ->capture_default_str();
  cmd->add_option("--circles-left",
                  builder.circles_left,
                  "Circles of eq. (2) in the left view (spheres per slice)")
      ->capture_default_str();
  cmd->add_option("--volume-tolerance",
                  builder.volume_tolerance,
                  "Streamlining keeps at least 1 - this of the union's volume")
      ->capture_default_str();

  cmd->add_option("--mesh-subdivisions",
                  o->validation.mesh_subdivisions,
                  "Refinements of the CGAL union-of-spheres mesh used for validation")
      ->check(CLI::Range(0, 4))
      ->capture_default_str();
  return {cmd, [o, builder_name](const Context& ctx) {
            o->builder.builder = geometry::BuilderFromString(*builder_name);
            return RunProcess(ctx, *o);
          }};
}

}  // namespace pebbledem::app
