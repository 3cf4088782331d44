#pragma once
// The compression test on LIGGGHTS-PUBLIC (Debian's `liggghts`, run under MPI), from the same
// configuration and clump library as the embedded solver, into the same run folder files:
//
//   const DeckSummary deck = WriteDeck(options, library, run / "liggghts");
//   RunDeck(run / "liggghts", {.processes = 2});
//   const LiggghtsRun result = ConvertOutput(run / "liggghts", options, run);
//
// The deck: every template as a `fix particletemplate/multisphere` with its spheres and its exact
// mass and principal inertia (not LIGGGHTS's Monte Carlo estimate), drawn uniformly
// (`particledistribution/discrete/numberbased`); the container's floor and walls as planes; the
// linear law (`hooke/stiffness`, kn and kt in N/m, Coulomb friction, no viscous damping); rainfall
// (`insert/rate/region`) of the configured overfill times the mass the layer holds at the
// porosity guess, in batches, with the deposition's softer springs; settling until the kinetic
// energy per kg is below the configured limit; levelling (every clump reaching above the layer
// deleted whole) and settling; the test's springs and friction, settling again; the plate as a
// moving mesh (`mesh/surface/stress`, `move/mesh`) from the surface under it at the configured
// speed; the plate force averaged over each row's steps; the contacts at each strain checkpoint
// (`compute pair/gran/local`). Every place the two engines differ is in `differences` and in the
// deck's own comments.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "pebbledem/clump/clump.h"
#include "pebbledem/solver/compression_config.h"
#include "pebbledem/solver/compression_test.h"

namespace pebbledem::liggghts {

struct DeckSummary {
  std::filesystem::path deck;  // the input script, in.pebbledem
  int clumps = 0;              // to insert
  double planned_mass_kg = 0.0;
  int templates = 0;
  double time_step_deposition_s = 0.0;
  double time_step_test_s = 0.0;
  std::int64_t steps_per_row = 0;              // plate steps per pressure_strain.csv row
  std::int64_t plate_steps = 0;                // plate steps to the final strain
  std::vector<std::int64_t> checkpoint_steps;  // plate steps of each strain checkpoint
  std::vector<std::string> differences;        // from the embedded solver, one sentence each
};

// Writes the deck into `folder` (created): in.pebbledem, templates/<id>.txt, plate.stl and
// deck.json (this summary). Throws pebbledem::Error naming the configuration key for what the
// export does not carry over (draw = "table").
DeckSummary WriteDeck(const solver::CompressionTestOptions& options,
                      const clump::Library& library,
                      const std::filesystem::path& folder);

// A library's templates for a LIGGGHTS-PUBLIC script of one's own (`pebbledem export --format
// liggghts`), into `folder` (created): templates.liggghts, a `fix particletemplate/multisphere`
// per clump (read from <id>.txt, its spheres in metres in the body frame) with the union's exact
// mass and principal inertia at `density_kg_m3`, the fixes the deck writes, and a
// `fix particledistribution/discrete/numberbased` drawing them equally. Returns the files.
std::vector<std::filesystem::path> WriteTemplates(const std::vector<clump::ClumpTemplate>& clumps,
                                                  double density_kg_m3,
                                                  const std::filesystem::path& folder);

struct RunOptions {
  int processes = 2;  // MPI ranks (1: no mpirun)
  // The programs: $PEBBLEDEM_LIGGGHTS or `liggghts`, $PEBBLEDEM_MPIRUN or `mpirun`, if empty.
  std::string liggghts = {};
  std::string mpirun = {};
};

// Runs folder/in.pebbledem with LIGGGHTS (output in folder/liggghts.out, log.liggghts). Throws
// pebbledem::Error if LIGGGHTS or mpirun is not installed (naming the Debian packages) or if
// LIGGGHTS stops with an error (its ERROR line, the deck and the log named).
void RunDeck(const std::filesystem::path& folder, const RunOptions& options);

struct LiggghtsRun {
  int rained_clumps = 0;  // inserted, as LIGGGHTS reported
  double rained_mass_kg = 0.0;
  int clumps = 0;                 // in the specimen, after levelling
  double mass_kg = 0.0;           // as LIGGGHTS integrates them
  double template_mass_kg = 0.0;  // the same clumps' exact masses, from their templates
  int spheres = 0;
  double surface_mean_m = 0.0;  // of the settled bed, as the embedded solver measures it
  double surface_max_m = 0.0;
  double plate_start_m = 0.0;
  double peak_pressure_kPa = 0.0;
  double final_pressure_kPa = 0.0;
};

// Turns LIGGGHTS's output in `folder` into the run folder's files: pressure_strain.csv,
// contacts_/force_pdf_/directions_<strain>.csv, contact_forces.csv, specimen.json. Throws
// pebbledem::Error naming the file for output that is missing or malformed.
LiggghtsRun ConvertOutput(const std::filesystem::path& folder,
                          const solver::CompressionTestOptions& options,
                          const std::filesystem::path& run);

// The run folder's metadata.json for a test LIGGGHTS ran (after ConvertOutput): who ran it
// (`invocation`, its threads the MPI processes), the deck's differences from the embedded solver
// as assumptions, the specimen and the peak in numbers, LIGGGHTS's and the whole run's seconds.
void WriteRunMetadata(const std::filesystem::path& run,
                      const solver::CompressionTestOptions& options,
                      const DeckSummary& deck,
                      const LiggghtsRun& result,
                      const solver::RunInvocation& invocation,
                      double engine_s,
                      double total_s);

// The smallest prime above `n` (LIGGGHTS wants its seeds prime and above 10000).
std::uint64_t NextPrime(std::uint64_t n);

}  // namespace pebbledem::liggghts
