#include "commands.h"

#include <chrono>
#include <sstream>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "pebbledem/clump/clump.h"
#include "pebbledem/core/atomic_file.h"
#include "pebbledem/core/config.h"
#include "pebbledem/core/metadata.h"
#include "pebbledem/solver/compression_config.h"

namespace pebbledem::app {
namespace fs = std::filesystem;

namespace {

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// Reads a library and logs each template that could not be read; the others go on.
clump::Library LoadLibraryReportingFailures(const fs::path& folder) {
  clump::Library lib = clump::ReadLibrary(folder);
  for (const auto& failure : lib.failures) spdlog::warn("skipped: {}", failure.message);
  spdlog::info("library {}: {} clump templates", folder.string(), lib.clumps.size());
  return lib;
}

std::string LibrarySummaryCsv(const clump::Library& lib, double density_kg_m3) {
  std::ostringstream csv;
  csv << "id,builder,spheres,volume_mm3,mass_g,bounding_radius_mm,length_mm,width_mm,height_mm\n";
  for (const auto& c : lib.clumps) {
    csv << fmt::format("{},{},{},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g}\n",
                       c.id,
                       c.builder,
                       c.spheres.size(),
                       c.volume_m3 * 1e9,
                       c.volume_m3 * density_kg_m3 * 1e3,
                       c.BoundingRadius() * 1e3,
                       c.dimensions_mm.length,
                       c.dimensions_mm.width,
                       c.dimensions_mm.height);
  }
  return csv.str();
}

}  // namespace

int RunSimulate(const Context& /*ctx*/, const fs::path& config_path, const fs::path& /*run*/) {
  ConfigReader config = ConfigReader::FromFile(config_path);
  const solver::CompressionTestOptions options = solver::LoadCompressionTestOptions(config);
  LoadLibraryReportingFailures(options.library);
  spdlog::info("{}: configuration valid", config_path.string());
  spdlog::error(
      "`pebbledem simulate` is not available in version {}: the compression test is "
      "not built yet; nothing was written",
      Version());
  return 2;
}

int RunDemo(const Context& ctx, const DemoOptions& options) {
  // The vision stage on the shipped photo sets, as `pebbledem process` runs it.
  ProcessOptions vision_options;
  vision_options.photos = options.samples / "photosets";
  vision_options.output = options.output;
  const int vision_rc = RunProcess(ctx, vision_options);
  if (vision_rc != 0) return vision_rc;

  const auto start = std::chrono::steady_clock::now();
  const fs::path config_path = options.samples / "demo" / "compression.toml";
  ConfigReader config = ConfigReader::FromFile(config_path);
  const solver::CompressionTestOptions test = solver::LoadCompressionTestOptions(config);
  const double load_config_s = SecondsSince(start);

  const auto lib_start = std::chrono::steady_clock::now();
  // The library the chain just built from the photographs, through the solver's reader.
  const clump::Library lib = LoadLibraryReportingFailures(options.output);
  const double load_library_s = SecondsSince(lib_start);

  WriteTextAtomically(options.output / "config.toml", config.EffectiveToml());
  WriteTextAtomically(options.output / "library_summary.csv",
                      LibrarySummaryCsv(lib, test.density_kg_m3));

  RunMetadata meta;
  meta.command = "demo";
  meta.arguments = ctx.arguments;
  meta.seed = test.seed;
  meta.threads = ctx.threads;
  meta.config_toml = config.EffectiveToml();
  meta.timings_s = {{"load_config", load_config_s}, {"load_library", load_library_s}};
  meta.notes = {
      {"clumps", std::to_string(lib.clumps.size())},
      {"stages_not_built", "CGAL validation and meshes, compression test, studies, report"}};
  WriteRunMetadata(options.output / "metadata.json", meta);

  fmt::print(
      "pebbledem {} demo: built {} clump templates from the sample photographs and read the "
      "compression-test configuration\n",
      Version(),
      lib.clumps.size());
  fmt::print(
      "wrote {0}/contours/ (curves, masks, QA images of the sample photo sets), the clump "
      "library {0}/library.json with clumps.csv and count_table.csv, {0}/config.toml, "
      "library_summary.csv, metadata.json\n",
      options.output.string());
  fmt::print(
      "not built yet in this version: CGAL validation and meshes, compression test, studies, "
      "report\n");
  return 0;
}

}  // namespace pebbledem::app
