// The `pebbledem` command: argument parsing, logging, progress and the wiring of stages.
// No physics and no image processing live here (design.md, "app/").

#include <omp.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "commands.h"
#include "pebbledem/core/error.h"
#include "pebbledem/core/metadata.h"
#include "pebbledem/report/report.h"

namespace {

using pebbledem::app::Context;

// A number at or above `low` (`inclusive`), or above it, with a one-clause message: CLI11's
// PositiveNumber and NonNegativeNumber print the end of their range, 1.8e308, in 300 digits.
CLI::Validator NumberFrom(double low, bool inclusive) {
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        double v = 0.0;
        std::size_t used = 0;
        try {
          v = std::stod(text, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        if (used == 0 || used != text.size() || !std::isfinite(v)) {
          return fmt::format("{} is not a number", text);
        }
        if (inclusive ? v < low : v <= low) {
          return fmt::format(
              "{} is not a number {} {}", text, inclusive ? "of at least" : "above", low);
        }
        return std::string();
      },
      inclusive ? "NUMBER >= 0" : "NUMBER > 0");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "pebbledem: photographs of pebbles to multi-sphere clump libraries and DEM compression "
      "tests (Liu, Liu & Bai 2024, and beyond)",
      "pebbledem"};
  app.require_subcommand(0, 1);
  app.fallthrough();  // global options may also follow the subcommand
  app.set_version_flag(
      "--version",
      fmt::format("pebbledem {} ({})", pebbledem::Version(), pebbledem::GitRevision()));

  Context ctx;
  ctx.arguments.assign(argv, argv + argc);
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "Logging detail")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}))
      ->capture_default_str();
  app.add_option("--threads", ctx.threads, "Worker threads for parallel stages (0: all cores)")
      ->check(CLI::Range(0, 1024))
      ->capture_default_str();
  app.add_flag("-q,--quiet", ctx.quiet, "No progress display and only warnings and errors");

  // process
  pebbledem::app::ProcessOptions process_options;
  auto& edge = process_options.contour.edge;
  auto* process = app.add_subcommand(
      "process",
      "Photo sets (front/left/top + pebble.toml), or their contours, to a clump library");
  process
      ->add_option("PHOTOS",
                   process_options.photos,
                   "A photo-set folder, a folder of them, or a library's contours/ folder")
      ->required();
  process->add_option("-o,--output", process_options.output, "Library folder to write (a new one)")
      ->required();
  auto* process_force = process->add_flag(
      "--force", process_options.force, "Replace the library already in the output folder, whole");
  process
      ->add_flag("--add",
                 process_options.add,
                 "Add the photo sets' clumps to the library already in the output folder (its "
                 "clumps kept; an id it holds is refused)")
      ->excludes(process_force);
  process
      ->add_option("--sigma",
                   edge.sigma_px,
                   "LoG sigma in pixels (0: min(width, height) / 450, at least 1.2)")
      ->capture_default_str();
  process
      ->add_option("--high-threshold",
                   edge.high_threshold,
                   "Edge hysteresis, start (x the gradient's robust spread)")
      ->capture_default_str();
  process
      ->add_option("--low-threshold",
                   edge.low_threshold,
                   "Edge hysteresis, continue (x the gradient's robust spread)")
      ->capture_default_str();
  process
      ->add_option("--max-megapixels",
                   process_options.contour.max_megapixels,
                   "Refuse photographs above this many million pixels, before decoding them")
      ->capture_default_str();
  process->add_flag(
      "!--no-region-step",
      edge.region_fallback,
      "Where the LoG outline does not close, fail the view (default: find the pebble by its "
      "colour, a chromaticity seed refined by GrabCut)");
  process->add_flag("!--no-colour-check",
                    edge.colour_check,
                    "Keep a closed LoG outline as it is (default: on a colour photograph, keep it "
                    "where the region step agrees; a grey stone's outline on grey card takes in "
                    "the halo where it meets the sheet)");
  process
      ->add_option("--max-edge-blur",
                   edge.max_edge_blur_px,
                   "Edges softer than this (px) are shadow, not pebble (0: max(3, 1.5 sigma))")
      ->capture_default_str();
  process
      ->add_option(
          "--samples", process_options.contour.samples, "Points per sampled curve, x = 0..100")
      ->capture_default_str();
  std::string builder_name = "three-view";
  process
      ->add_option(
          "--builder", builder_name, "Clump builder: three-view (the paper's) or visual-hull")
      ->check(CLI::IsMember(pebbledem::geometry::kBuilderNames.Names()))
      ->capture_default_str();
  auto& builder = process_options.builder;
  process->add_option("--spheres", builder.target_spheres, "Target sphere count per clump")
      ->capture_default_str();
  process
      ->add_option("--circles-front",
                   builder.circles_front,
                   "Circles of eq. (2) in the front view (slices along X)")
      ->capture_default_str();
  process
      ->add_option("--circles-left",
                   builder.circles_left,
                   "Circles of eq. (2) in the left view (spheres per slice)")
      ->capture_default_str();
  process
      ->add_option("--volume-tolerance",
                   builder.volume_tolerance,
                   "Streamlining keeps at least 1 - this of the union's volume")
      ->capture_default_str();

  process
      ->add_option("--mesh-subdivisions",
                   process_options.validation.mesh_subdivisions,
                   "Refinements of the CGAL union-of-spheres mesh used for validation")
      ->check(CLI::Range(0, 4))
      ->capture_default_str();

  // export
  pebbledem::app::ExportOptions export_options;
  auto* exporter = app.add_subcommand(
      "export",
      "Clump library to meshes (STL, OBJ, PLY, glTF: each clump, all on a grid, a bed) or to "
      "clump templates for other DEM codes (CSV, LIGGGHTS, Yade)");
  exporter->add_option("LIBRARY", export_options.library, "Clump library folder")->required();
  exporter
      ->add_option("--format",
                   export_options.format,
                   "Mesh format (stl, obj, ply, glb), or clump templates for other DEM codes "
                   "(csv, liggghts, yade)")
      ->check(CLI::IsMember({"stl", "obj", "ply", "glb", "csv", "liggghts", "yade"}))
      ->capture_default_str();
  exporter->add_option("--only", export_options.only, "These clump ids alone (comma-separated)")
      ->delimiter(',');
  exporter
      ->add_option("--density",
                   export_options.density_kg_m3,
                   "Clump templates: the density of their masses and inertia, kg/m3")
      ->check(NumberFrom(0.0, false))
      ->capture_default_str();
  exporter->add_option(
      "-o,--output",
      export_options.output,
      "Folder to write (default: LIBRARY/meshes; templates: LIBRARY/templates/FORMAT)");
  exporter->add_option("--unit", export_options.unit, "Length unit of the meshes")
      ->check(CLI::IsMember({"m", "mm"}))
      ->capture_default_str();
  exporter
      ->add_option("--subdivisions",
                   export_options.subdivisions,
                   "Refinements of the union-of-spheres mesh (each about x4 triangles)")
      ->check(CLI::Range(0, 4))
      ->capture_default_str();
  exporter->add_option(
      "--bed",
      export_options.bed,
      "Also the placed bed: a run folder (its specimen_clumps.csv) or such a CSV, as one scene");

  // import
  pebbledem::app::ImportOptions import_options;
  auto* importer = app.add_subcommand(
      "import", "Closed meshes (STL, OBJ, PLY, glTF: 3D scans of pebbles) to a clump library");
  importer->add_option("MESHES", import_options.meshes, "Mesh files, one pebble each")->required();
  importer->add_option("-o,--output", import_options.output, "Library folder to write (a new one)")
      ->required();
  importer->add_flag(
      "--force", import_options.force, "Replace the library already in the output folder, whole");
  importer->add_option("--unit", import_options.unit, "Length unit of the meshes")
      ->check(CLI::IsMember({"m", "mm"}))
      ->capture_default_str();
  importer
      ->add_option("--max-triangles",
                   import_options.max_triangles,
                   "Refuse a mesh file that declares more triangles (a PLY header, a binary "
                   "STL's count), before reading it")
      ->check(NumberFrom(0.0, false))
      ->capture_default_str();
  importer->add_option("--spheres", import_options.builder.target_spheres, "Spheres per clump")
      ->capture_default_str();
  importer
      ->add_option("--voxels",
                   import_options.builder.voxels_along_length,
                   "Voxels along the length for the sphere placement")
      ->capture_default_str();

  // simulate
  pebbledem::app::SimulateOptions sim;
  std::filesystem::path sim_resume;
  auto* simulate = app.add_subcommand(
      "simulate", "Open-top box compression test on a clump library (paper, section 2.2)");
  auto* sim_config = simulate->add_option("CONFIG", sim.config, "Run configuration (TOML)");
  auto* sim_output = simulate->add_option("-o,--output", sim.run, "Run folder to write");
  auto* sim_resume_opt = simulate->add_option(
      "--resume", sim_resume, "Continue the run in this folder from its restart files");
  sim_resume_opt->excludes(sim_config)->excludes(sim_output);
  simulate
      ->add_option("--specimen",
                   sim.specimen,
                   "Press the specimen this run folder made (its specimen/) instead of making "
                   "one; CONFIG may differ from that run's in the plate, the friction, the "
                   "compression's records and the verdict")
      ->excludes(sim_resume_opt);
  bool print_config = false;
  simulate
      ->add_flag("--print-config",
                 print_config,
                 "Print the configuration with every key and its default filled in (of CONFIG, "
                 "or the defaults alone without it) and stop")
      ->excludes(sim_resume_opt)
      ->excludes(sim_output);
  simulate->add_flag("--force", sim.force, "Overwrite a run folder that already holds a run");
  simulate->add_flag("--no-limits",
                     sim.no_limits,
                     "Run even when the estimate passes 5e6 spheres or 1e8 compression steps");
  simulate
      ->add_option("--engine",
                   sim.engine,
                   "embedded (pebbledem's solver) or liggghts (LIGGGHTS-PUBLIC under MPI: the "
                   "deck in RUN/liggghts/, its output converted into RUN's files)")
      ->check(CLI::IsMember({"embedded", "liggghts"}))
      ->capture_default_str();
  simulate->add_option("--np", sim.processes, "MPI processes for --engine liggghts")
      ->check(NumberFrom(0.0, false))
      ->capture_default_str();
  simulate->add_flag(
      "--deck-only", sim.deck_only, "With --engine liggghts: write the deck, do not run it");
  simulate->add_flag("--convert-only",
                     sim.convert_only,
                     "With --engine liggghts: convert the LIGGGHTS output already in "
                     "RUN/liggghts (a deck run elsewhere, e.g. on a cluster) into RUN's files");

  // calibrate
  pebbledem::app::StudyCommandOptions cal;
  cal.values = "0.1:0.7:0.15";
  auto* calibrate = app.add_subcommand(
      "calibrate", "Sweep the friction coefficient against a laboratory pressure-strain curve");
  calibrate->add_option("CONFIG", cal.config, "Run configuration (TOML)")->required();
  calibrate->add_option("-o,--output", cal.output, "Study folder to write")->required();
  calibrate
      ->add_option("--reference",
                   cal.reference,
                   "Reference curve: paper (Table 1, laboratory), a CSV of strain_percent and "
                   "pressure_kPa, or a TOML with eq. (5) coefficients")
      ->capture_default_str();
  calibrate->add_option("--friction", cal.values, "Friction values: a list a,b,c or FROM:TO:STEP")
      ->capture_default_str();
  calibrate->add_option(
      "--seeds", cal.seeds, "Seeds, each value run with each (default: CONFIG's)");
  calibrate
      ->add_option("--refine",
                   cal.refine_steps,
                   "Golden-section evaluations on the mean RMSE after the sweep (0: none)")
      ->check(NumberFrom(0.0, true))
      ->capture_default_str();
  calibrate->add_option("--jobs", cal.jobs, "Runs at once (0: one per core)")
      ->check(NumberFrom(0.0, true))
      ->capture_default_str();
  calibrate->add_flag("--force", cal.force, "Run again runs whose configuration changed");
  calibrate->add_option(
      "--set", cal.sets, "KEY=VALUE in CONFIG for every run (e.g. deposition.friction=0.37)");

  // study
  pebbledem::app::StudyCommandOptions stu;
  std::string study_ratios;
  auto* study = app.add_subcommand(
      "study", "Runs of the compression test over one varied key (size: the paper's size study)");
  study
      ->add_option("KEY",
                   stu.key,
                   "The varied config key, e.g. material.friction, or size (specimen.size_ratio)")
      ->required();
  study->add_option("CONFIG", stu.config, "Run configuration (TOML)")->required();
  study->add_option("-o,--output", stu.output, "Study folder to write")->required();
  auto* study_values =
      study->add_option("--values", stu.values, "The key's values: a list a,b,c or FROM:TO:STEP");
  study->add_option("--ratios", study_ratios, "study size: the size ratios (as --values)")
      ->excludes(study_values);
  study->add_option("--seeds", stu.seeds, "Seeds, each value run with each (default: CONFIG's)");
  study->add_option("--jobs", stu.jobs, "Runs at once (0: one per core)")
      ->check(NumberFrom(0.0, true))
      ->capture_default_str();
  study->add_flag("--force", stu.force, "Run again runs whose configuration changed");
  study->add_option("--set", stu.sets, "KEY=VALUE in CONFIG for every run");

  // report
  std::filesystem::path report_dir;
  auto* report =
      app.add_subcommand("report", "Figures and report.html for a library, run or study");
  report->add_option("DIR", report_dir, "A clump library, run or study folder")->required();
  pebbledem::report::ReportOptions report_options;
  report->add_flag("!--no-titles",
                   report_options.figure_titles,
                   "Figures without their titles (for a paper, whose captions carry them)");

  // demo
  pebbledem::app::DemoOptions demo_options;
  auto* demo = app.add_subcommand(
      "demo", "Run the whole chain on the shipped samples and write the results to a folder");
  demo->add_option("-o,--output", demo_options.output, "Output folder")->capture_default_str();
  demo->add_option("--samples", demo_options.samples, "The samples folder")->capture_default_str();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 1;
  }

  auto logger = spdlog::stderr_color_mt("pebbledem");
  spdlog::set_default_logger(logger);
  spdlog::set_pattern("%^%l%$: %v");
  spdlog::set_level(ctx.quiet ? spdlog::level::warn : spdlog::level::from_str(log_level));
  if (log_level == "off") spdlog::set_level(spdlog::level::off);
  if (ctx.threads > 0) omp_set_num_threads(ctx.threads);
  ctx.threads = omp_get_max_threads();

  try {
    if (*simulate) {
      if (print_config) {
        std::fputs(pebbledem::app::SimulateConfigText(sim.config).c_str(), stdout);
        return 0;
      }
      if (!sim_resume.empty()) {
        sim.run = sim_resume;
        sim.resume = true;
      } else if ((sim.config.empty() && !sim.convert_only) || sim.run.empty()) {
        spdlog::error("simulate: give CONFIG and -o RUN, or --resume RUN");
        return 1;
      }
      return pebbledem::app::RunSimulate(ctx, sim);
    }
    if (*demo) return pebbledem::app::RunDemo(ctx, demo_options);
    if (*process) {
      process_options.builder.builder = pebbledem::geometry::BuilderFromString(builder_name);
      return pebbledem::app::RunProcess(ctx, process_options);
    }
    if (*exporter) return pebbledem::app::RunExport(ctx, export_options);
    if (*importer) return pebbledem::app::RunImport(ctx, import_options);
    if (*calibrate) return pebbledem::app::RunCalibrate(ctx, cal);
    if (*study) {
      if (!study_ratios.empty()) stu.values = study_ratios;
      if (stu.values.empty()) {
        spdlog::error("study: give the values with --values (or --ratios for study size)");
        return 1;
      }
      return pebbledem::app::RunStudy(ctx, stu);
    }
    if (*report) {
      const auto summary = pebbledem::report::WriteReport(report_dir, report_options);
      fmt::print("{} report: {} figures, {}\n",
                 pebbledem::report::ToString(summary.kind),
                 summary.figures.size(),
                 summary.html.string());
      return 0;
    }
    // No subcommand: the usage, and a failure (a script that forgot its subcommand did nothing).
    std::fputs(app.help().c_str(), stderr);
    spdlog::error(
        "no subcommand: expected one of process, export, import, simulate, calibrate, "
        "study, report, demo (pebbledem --help)");
    return 1;
  } catch (const pebbledem::Error& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
