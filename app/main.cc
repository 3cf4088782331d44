// The `pebbledem` command: the global options, logging, and the subcommand given, each
// registered by its own file (cli.h). No physics and no image processing live here (design.md,
// "app/").

#include <omp.h>

#include <cstdio>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "cli.h"
#include "pebbledem/core/error.h"
#include "pebbledem/core/metadata.h"

int main(int argc, char** argv) {
  // Results on stdout a line at a time even when redirected, so that a log of stdout and stderr
  // together keeps their order (a user's trial saw the results arrive after the progress).
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  CLI::App app{
      "pebbledem: photographs of pebbles to multi-sphere clump libraries and DEM compression "
      "tests (Liu, Liu & Bai 2024, and beyond)",
      "pebbledem"};
  app.require_subcommand(0, 1);
  app.fallthrough();  // global options may also follow the subcommand
  app.set_version_flag(
      "--version",
      fmt::format("pebbledem {} ({})", pebbledem::Version(), pebbledem::GitRevision()));

  pebbledem::app::Context ctx;
  ctx.arguments.assign(argv, argv + argc);
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "Logging detail")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}))
      ->capture_default_str();
  app.add_option("--threads", ctx.threads, "Worker threads for parallel stages (0: all cores)")
      ->check(CLI::Range(0, 1024))
      ->capture_default_str();
  app.add_flag("-q,--quiet", ctx.quiet, "No progress display and only warnings and errors");

  // The subcommands, each registered by its own file (cli.h), in the order --help lists them.
  const std::vector<pebbledem::app::Subcommand> subcommands = {
      pebbledem::app::AddProcessCommand(app),
      pebbledem::app::AddExportCommand(app),
      pebbledem::app::AddImportCommand(app),
      pebbledem::app::AddSimulateCommand(app),
      pebbledem::app::AddCalibrateCommand(app),
      pebbledem::app::AddStudyCommand(app),
      pebbledem::app::AddReportCommand(app),
      pebbledem::app::AddDemoCommand(app)};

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
    for (const auto& sub : subcommands) {
      if (*sub.cli) return sub.run(ctx);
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
