#pragma once
// The subcommands' entry points. Each returns the process exit code and throws pebbledem::Error
// for a user's mistake (main turns it into one line and exit code 1).

#include <filesystem>
#include <string>
#include <vector>

#include "pebbledem/geometry/clump_builder.h"
#include "pebbledem/geometry/mesh_io.h"
#include "pebbledem/geometry/validation.h"
#include "pebbledem/vision/contour.h"

namespace pebbledem::app {

struct Context {
  std::vector<std::string> arguments;  // the command line as given
  int threads = 0;                     // 0 on the command line: all cores; resolved in main
  bool quiet = false;
};

struct DemoOptions {
  std::filesystem::path output = "demo-out";
  std::filesystem::path samples = PEBBLEDEM_SAMPLES_DIR;
};

struct ProcessOptions {
  std::filesystem::path photos;
  std::filesystem::path output;
  bool force = false;  // replace the library already in `output`
  bool add = false;    // add the photo sets' clumps to the library already in `output`
  vision::ContourOptions contour;
  geometry::ClumpBuilderOptions builder;
  geometry::ValidationOptions validation;
};

int RunProcess(const Context& ctx, const ProcessOptions& options);

// Where `process` and `import` write a library: a new or empty folder, or, with `replace`
// (--force), one that holds an earlier library, replaced whole (no stale clump, mesh or figure
// of it left), or, with `add` (`process --add`), one that holds a library to add to. Throws
// Error naming the folder otherwise, before any work.
void CheckLibraryOutput(const std::filesystem::path& output, bool replace, bool add = false);

// `pebbledem export`: a library's clumps as meshes, each alone and all on a grid, and a bed.
struct ExportOptions {
  std::filesystem::path library;
  std::filesystem::path output;  // empty: LIBRARY/meshes (templates: LIBRARY/templates/FORMAT)
  std::string format = "stl";    // stl, obj, ply, glb; csv, liggghts, yade, pfc: clump templates
  // m or mm; empty: the format's (mm for STL, OBJ and PLY, as scans and CAD come; m for glTF,
  // whose lengths are metres by its specification)
  std::string unit;
  int subdivisions = 2;           // union-of-balls mesh refinements
  std::filesystem::path bed;      // a run folder (its specimen_clumps.csv) or such a CSV
  std::vector<std::string> only;  // these clump ids alone; empty: every clump
  double density_kg_m3 = 2777.0;  // clump templates (csv, liggghts, yade, pfc): masses at it
};
int RunExport(const Context& ctx, const ExportOptions& options);

// `pebbledem import`: closed meshes (3D scans) to a clump library.
struct ImportOptions {
  std::vector<std::filesystem::path> meshes;
  std::filesystem::path output;
  bool force = false;  // replace the library already in `output`
  bool add = false;    // add the photo sets' clumps to the library already in `output`
  // the meshes' length unit, mm or m; empty: the unit the file states (WriteScene's stamp, glTF's
  // metre), else mm
  std::string unit;
  long max_triangles = geometry::kDefaultMaxMeshTriangles;  // a file declaring more is refused
  geometry::ClumpBuilderOptions builder;
  geometry::ValidationOptions validation;
};
int RunImport(const Context& ctx, const ImportOptions& options);
struct SimulateOptions {
  std::filesystem::path config;  // empty with resume: the run folder's own config.toml
  std::filesystem::path run;
  bool resume = false;  // continue the run in `run` from its restart files
  // Press the specimen another run made (that run's folder; its specimen/) instead of making
  // one: the configuration may differ from that run's in the test's keys only.
  std::filesystem::path specimen;
  bool force = false;               // overwrite a run folder that holds a run
  bool no_limits = false;           // run even above solver::kMaxRunSpheres / kMaxCompressionSteps
  std::string engine = "embedded";  // or "liggghts": the deck, run under mpirun, converted
  int processes = 2;                // liggghts: MPI processes
  bool deck_only = false;           // liggghts: write the deck and stop
  bool convert_only = false;        // liggghts: convert the output already in RUN/liggghts
};

int RunSimulate(const Context& ctx, const SimulateOptions& options);
// `simulate [CONFIG] --print-config`: CONFIG's configuration as a run would use it, every key
// and default filled in (without CONFIG, the defaults alone, `library` a placeholder to set).
std::string SimulateConfigText(const std::filesystem::path& config);

// `pebbledem calibrate` (values: the friction sweep) and `pebbledem study` (key and values).
struct StudyCommandOptions {
  std::filesystem::path config;     // the base configuration
  std::filesystem::path output;     // the study folder
  std::string key;                  // study: the varied key ("size": specimen.size_ratio)
  std::string values;               // a list a,b,c or a range FROM:TO:STEP
  std::string seeds;                // empty: the configuration's seed
  std::string reference = "paper";  // calibrate: "paper", a CSV or an eq. (5) TOML
  int refine_steps = 0;             // calibrate: golden-section evaluations after the sweep
  int jobs = 0;                     // runs at once (0: one per core)
  bool force = false;               // rerun runs whose configuration changed
  std::vector<std::string> sets;    // KEY=VALUE set in the base configuration of every run
};
int RunCalibrate(const Context& ctx, const StudyCommandOptions& options);
int RunStudy(const Context& ctx, const StudyCommandOptions& options);
int RunDemo(const Context& ctx, const DemoOptions& options);

}  // namespace pebbledem::app
