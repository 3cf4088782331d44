#pragma once
// The configuration of the open-top box compression test (paper, section 2.2), as people write
// it in TOML. Every default is the paper's value (reference/paper.md); units are in the key names.
//
//   library = "path/to/clump-library"   # folder with library.json (relative to this file)
//   seed = 1
//   [container]  length_m = 0.343  width_m = 0.236  height_m = 0.164
//   [specimen]   layer_thickness_m = 0.0885  size_ratio = 1.0  draw = "uniform" | "table"
//                size_diameters_mm = [..]  size_mass_fractions = [..]   (draw = "table")
//                target_porosity = 0 (off) | the bulk porosity to make (e.g. 0.40)
//   [plate]      length_m = 0.1  width_m = 0.1  thickness_m = 0.01
//                speed_mm_per_min = 200  final_strain_percent = 5.65
//                control = "constant" | "quasi_static"  max_speed_mm_per_min = 2000
//                quasi_static_inertial_number = 2.5e-4  quasi_static_max_unbalanced_ratio = 0.05
//   [material]   density_kg_m3 = 2777  kn_N_per_m = 4.8e6  ks_N_per_m = 2.4e7
//                friction = 0.37  wall_friction = 0.37  local_damping = 0.7
//   [deposition] [level] [settle] [compression] [validity] [solver] [output] [run]: how the
//                test is carried out
//                (the paper does not state these; defaults below, each printed in metadata).

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>
#include "pebbledem/core/enum_names.h"

namespace pebbledem {
class ConfigReader;
}

namespace pebbledem::solver {

// uniform: every template equally likely, scaled by size_ratio. table: a size distribution by
// mass (volume-equivalent diameters and the mass fraction of each), each clump a template drawn
// uniformly and scaled to its class's diameter times size_ratio.
enum class DrawMode { kUniform, kTable };
inline constexpr EnumNames<DrawMode, 2> kDrawModeNames{
    "draw mode", {{{DrawMode::kUniform, "uniform"}, {DrawMode::kTable, "table"}}}};
std::string_view ToString(DrawMode mode);
DrawMode DrawModeFromString(std::string_view name);  // throws pebbledem::Error

// How the rained bed is brought to the layer thickness.
//   lid: the clumps whose centroid lies above the layer are removed, then a rigid lid comes
//        down to the layer height at level.lid_speed_m_s (striking off what it cannot press
//        in under level.lid_max_pressure_kPa), is held there while the bed settles under it,
//        and is taken away: a flat surface at the layer height, the plate's zero.
//   top: every clump reaching above the layer is removed (a strike-off that leaves the top
//        of the layer missing where large pebbles stood; kept for comparison).
//   centroid: the clumps whose centroid lies above the layer are removed, no lid (a rough
//        surface, up to half a pebble above the layer).
enum class Levelling { kLid, kTop, kCentroid };
inline constexpr EnumNames<Levelling, 3> kLevellingNames{
    "levelling",
    {{{Levelling::kLid, "lid"}, {Levelling::kTop, "top"}, {Levelling::kCentroid, "centroid"}}}};
std::string_view ToString(Levelling mode);
Levelling LevellingFromString(std::string_view name);  // throws pebbledem::Error

// How the plate moves.
//   constant: at plate.speed_mm_per_min throughout (the laboratory's test).
//   quasi_static: each row of the curve at the highest speed that keeps the inertial number
//        I = (v / layer) d sqrt(density / P) at plate.quasi_static_inertial_number, P the last
//        row's pressure; never slower than plate.speed_mm_per_min nor faster than
//        plate.max_speed_mm_per_min; at most 20 % faster than the row before, and half as fast
//        when the unbalanced-force ratio passed plate.quasi_static_max_unbalanced_ratio. A curve
//        costs what its physics needs: slow where the bed is loose, fast where it is loaded.
enum class PlateControl { kConstant, kQuasiStatic };
inline constexpr EnumNames<PlateControl, 2> kPlateControlNames{
    "plate control",
    {{{PlateControl::kConstant, "constant"}, {PlateControl::kQuasiStatic, "quasi_static"}}}};
std::string_view ToString(PlateControl mode);
PlateControl PlateControlFromString(std::string_view name);  // throws pebbledem::Error

struct CompressionTestOptions {
  std::filesystem::path library;  // clump library folder (required)
  std::uint64_t seed = 1;         // seed of every random choice of the run, recorded in metadata

  double container_length_m = 0.343;  // X, paper 2.2
  double container_width_m = 0.236;   // Y, paper 2.2
  double container_height_m = 0.164;  // Z, paper 2.2

  double layer_thickness_m = 0.0885;      // pebble layer after levelling, paper 2.2
  double size_ratio = 1.0;                // every clump scaled by this (paper: 1.0, 1.1, 1.3, 1.5)
  DrawMode draw = DrawMode::kUniform;     // how templates are drawn from the library
  Levelling levelling = Levelling::kLid;  // see Levelling
  double lid_speed_m_s = 0.02;  // the lid's descent (not stated in the paper: a screed's pace)
  // The most the lid may press, over the container's area; where it would press more, the
  // pebbles it touches that stand above the layer (by their centroid; else the highest) are
  // struck off and it waits a chunk before going on. 0: the overburden at the floor, density
  // x 0.6 x g x the layer thickness (it presses the top no harder than the bed presses its
  // bottom).
  double lid_max_pressure_kPa = 0.0;
  // The bulk porosity to make: 1 - (volume of pebbles) / (container area x layer thickness), as
  // a laboratory sets it by weighing the gravel into the box. The rain brings exactly that
  // volume of pebbles, nothing is struck off by the levelling, and the lid presses it into the
  // layer: where the bed under the lid carries more than level.lid_max_pressure_kPa, the
  // making's friction (pebbles' and walls') is lowered in steps of x 0.8, down to 0, until it
  // yields (the friction found is reported; the test's friction is set before the last settle
  // as always). Needs levelling = "lid". 0: off, the rain fills the layer at the deposition's
  // friction and the lid strikes off what stands above it (the porosity is what the rain
  // makes).
  double target_porosity = 0.0;
  std::vector<double> size_diameters_mm;    // draw = table: volume-equivalent diameters
  std::vector<double> size_mass_fractions;  // draw = table: mass fraction of each (sum 1)

  double plate_length_m = 0.1;            // paper 2.2
  double plate_width_m = 0.1;             // paper 2.2
  double plate_thickness_m = 0.01;        // paper 2.2
  double plate_speed_mm_per_min = 200.0;  // laboratory speed, paper 2.2
  double final_strain_percent = 5.65;     // last checkpoint, paper 3 (5 mm of 88.5 mm)
  PlateControl plate_control = PlateControl::kConstant;  // see PlateControl
  double plate_max_speed_mm_per_min = 2000.0;  // quasi_static: the fastest (10 x the lab's)
  // quasi_static: the inertial number aimed at. Measured on the paper's specimen (seed 2024,
  // friction 0.45): the constant plate at 100 and 200 mm/min (I = 1.2e-4 and 2.3e-4) gives the
  // same curve within the scatter between seeds, the quasi-static plate at 5e-4 one 28 % higher
  // (docs/compression-test.md, "The quasi-static plate, measured"); so a quarter of
  // compression.max_inertial_number's textbook bound (GDR MiDi 2004), not half.
  double quasi_static_inertial_number = 2.5e-4;
  // quasi_static: above this mean unbalanced-force ratio in a row the next goes half as fast.
  double quasi_static_max_unbalanced_ratio = 0.05;

  double density_kg_m3 = 2777.0;  // drainage method, paper 2.2
  double kn_N_per_m = 4.8e6;      // normal stiffness, paper 2.2
  double ks_N_per_m = 2.4e7;      // shear stiffness, paper 2.2 (as printed: ks > kn)
  double friction = 0.37;         // calibrated Coulomb coefficient, paper 2.2
  // Pebble-wall and pebble-plate (steel). Not stated in the paper: its pebble-pebble value, as
  // a fixed default that does not follow material.friction, so that a friction calibration
  // moves one parameter, the pebbles', and keeps the apparatus as it is.
  double wall_friction = 0.37;
  double local_damping = 0.7;  // PFC local damping coefficient, paper 2.2

  // Friction while the specimen is made (rain, settle, level, stiffen); the test's friction and
  // wall friction are set before the last settle. Default: the test's (as the paper). A study of
  // the friction that fixes these compares one specimen under every friction, not a new
  // specimen each time (the deposition otherwise changes with the friction).
  double deposition_friction = 0.37;       // between pebbles (default material.friction)
  double deposition_wall_friction = 0.37;  // pebble-wall (default: deposition.friction if given,
                                           // else material.wall_friction)

  // Rainfall (not stated in the paper beyond "rainfall").
  double deposition_stiffness_factor = 0.01;  // kn, ks times this while raining (then 1)
  double deposition_region_height_m = 0.06;   // clumps appear in a layer this thick (1.25 x
                                              // the largest clump where that is larger)
  double deposition_gap_m = 0.005;            // above the highest sphere already there
  double deposition_porosity_guess = 0.42;    // to size the amount rained
  double deposition_overfill = 1.15;          // rain this much more than the layer holds
  int deposition_max_rounds = 4;              // rain again while the surface is below the layer
  // For lid levelling the settled surface must stand this many mean pebble diameters above the
  // layer before the levelling (so that the lid finds pebbles everywhere); rain again if not.
  double deposition_surface_margin_diameters = 0.5;
  double deposition_max_batch_time_s = 1.0;  // a batch falls for at most this long

  // Settling: both criteria at once, checked every few hundred steps.
  double settle_max_unbalanced_ratio = 0.01;  // mean unbalanced / mean contact force
  // ... in the last settle, at the test's stiffness, before the plate moves: the test's
  // equilibrium (PFC practice: 1e-4 to 1e-5).
  double settle_test_max_unbalanced_ratio = 1e-4;
  double settle_max_kinetic_energy_J_per_kg = 1e-6;  // kinetic energy per kg of pebbles
  double settle_max_time_s = 3.0;                    // then go on, with a warning

  // Compression records and micro-analysis.
  std::vector<double> checkpoints_percent{0.0, 1.13, 2.26, 3.39, 4.52, 5.65};  // paper 3
  double record_every_percent = 0.01;  // one row of pressure_strain.csv per this much strain
  double max_inertial_number = 1e-3;   // above it (second half) the test was not quasi-static
                                       // (GDR MiDi 2004: I < 1e-3 is the quasi-static regime)

  // Validity of the run (design.md, the compression test's protocol): a run is valid when all
  // of these hold, and studies build only on valid runs.
  int validity_min_plate_pebbles = 10;                 // pebbles touching the plate at ...
  double validity_plate_pebbles_strain_percent = 1.0;  // ... this strain
  // A column from plate to floor: one pebble's floor force above this share of the plate force
  // (at a strain checkpoint, or at the pebble count's strain).
  double validity_max_floor_pebble_share = 0.25;
  double validity_max_overlap_fraction = 0.05;  // largest overlap / smaller radius in the test
  // The apparatus's scale (design.md): warned below these many mean pebble diameters.
  double validity_min_layer_diameters = 5.0;
  double validity_min_plate_diameters = 6.0;

  double time_step_fraction = 0.2;  // of the critical step, at each stiffness
  double skin_fraction = 0.4;       // Verlet skin / smallest sphere radius

  bool write_vtk = true;                    // VTK files at each checkpoint
  double checkpoint_interval_s = 600;       // restart files every this many wall-clock seconds
  std::int64_t checkpoint_every_steps = 0;  // and every this many steps (0: off)

  // Throws pebbledem::Error naming `source` and the key for any value out of range or any
  // inconsistency between values (a plate wider than the container, a layer above the rim).
  void Validate(std::string_view source) const;
};

// Reads every key above from `config` (defaults filled in), validates, and rejects unknown keys.
CompressionTestOptions LoadCompressionTestOptions(ConfigReader& config);

// What a field decides, for a run's restart files: the specimen's making (another run's
// specimen is pressed only by a configuration that agrees on these), the test (a checkpoint
// resumes only with these too), or neither (the outputs, the checkpoint cadence, the verdict's
// limits: they may change between a run and its resume).
enum class FieldRole { kSpecimen, kTest, kFree };

// Every field of CompressionTestOptions once, with its name and role: visit(name, field, role).
// The restart files' fingerprints are made from this list, in its order (a field's place in the
// list is its place in the fingerprint: add new ones at the end of their role's run);
// CompressionConfig.EveryOptionIsListedOnceWithItsRole checks that no field is left out.
template <typename Options, typename Visit>
void VisitFields(Options& o, Visit&& visit) {
  using R = FieldRole;
  visit("seed", o.seed, R::kSpecimen);
  visit("container_length_m", o.container_length_m, R::kSpecimen);
  visit("container_width_m", o.container_width_m, R::kSpecimen);
  visit("container_height_m", o.container_height_m, R::kSpecimen);
  visit("layer_thickness_m", o.layer_thickness_m, R::kSpecimen);
  visit("size_ratio", o.size_ratio, R::kSpecimen);
  visit("draw", o.draw, R::kSpecimen);
  visit("levelling", o.levelling, R::kSpecimen);
  visit("lid_speed_m_s", o.lid_speed_m_s, R::kSpecimen);
  visit("lid_max_pressure_kPa", o.lid_max_pressure_kPa, R::kSpecimen);
  visit("deposition_surface_margin_diameters", o.deposition_surface_margin_diameters, R::kSpecimen);
  visit("size_diameters_mm", o.size_diameters_mm, R::kSpecimen);
  visit("size_mass_fractions", o.size_mass_fractions, R::kSpecimen);
  visit("density_kg_m3", o.density_kg_m3, R::kSpecimen);
  visit("kn_N_per_m", o.kn_N_per_m, R::kSpecimen);
  visit("ks_N_per_m", o.ks_N_per_m, R::kSpecimen);
  visit("local_damping", o.local_damping, R::kSpecimen);
  visit("deposition_friction", o.deposition_friction, R::kSpecimen);
  visit("deposition_wall_friction", o.deposition_wall_friction, R::kSpecimen);
  visit("deposition_stiffness_factor", o.deposition_stiffness_factor, R::kSpecimen);
  visit("deposition_region_height_m", o.deposition_region_height_m, R::kSpecimen);
  visit("deposition_gap_m", o.deposition_gap_m, R::kSpecimen);
  visit("deposition_porosity_guess", o.deposition_porosity_guess, R::kSpecimen);
  visit("deposition_overfill", o.deposition_overfill, R::kSpecimen);
  visit("deposition_max_rounds", o.deposition_max_rounds, R::kSpecimen);
  visit("deposition_max_batch_time_s", o.deposition_max_batch_time_s, R::kSpecimen);
  visit("settle_max_unbalanced_ratio", o.settle_max_unbalanced_ratio, R::kSpecimen);
  visit("settle_max_kinetic_energy_J_per_kg", o.settle_max_kinetic_energy_J_per_kg, R::kSpecimen);
  visit("settle_max_time_s", o.settle_max_time_s, R::kSpecimen);
  visit("time_step_fraction", o.time_step_fraction, R::kSpecimen);
  visit("skin_fraction", o.skin_fraction, R::kSpecimen);
  visit("target_porosity", o.target_porosity, R::kSpecimen);

  visit("friction", o.friction, R::kTest);
  visit("wall_friction", o.wall_friction, R::kTest);
  visit("settle_test_max_unbalanced_ratio", o.settle_test_max_unbalanced_ratio, R::kTest);
  // When the plate's pebbles are counted, during the run.
  visit("validity_plate_pebbles_strain_percent", o.validity_plate_pebbles_strain_percent, R::kTest);
  visit("plate_length_m", o.plate_length_m, R::kTest);
  visit("plate_width_m", o.plate_width_m, R::kTest);
  visit("plate_thickness_m", o.plate_thickness_m, R::kTest);
  visit("plate_speed_mm_per_min", o.plate_speed_mm_per_min, R::kTest);
  visit("final_strain_percent", o.final_strain_percent, R::kTest);
  visit("plate_control", o.plate_control, R::kTest);
  visit("plate_max_speed_mm_per_min", o.plate_max_speed_mm_per_min, R::kTest);
  visit("quasi_static_inertial_number", o.quasi_static_inertial_number, R::kTest);
  visit("quasi_static_max_unbalanced_ratio", o.quasi_static_max_unbalanced_ratio, R::kTest);
  visit("checkpoints_percent", o.checkpoints_percent, R::kTest);
  visit("record_every_percent", o.record_every_percent, R::kTest);

  visit("library", o.library, R::kFree);  // the library's own fingerprint is checked instead
  visit("max_inertial_number", o.max_inertial_number, R::kFree);
  visit("validity_min_plate_pebbles", o.validity_min_plate_pebbles, R::kFree);
  visit("validity_max_floor_pebble_share", o.validity_max_floor_pebble_share, R::kFree);
  visit("validity_max_overlap_fraction", o.validity_max_overlap_fraction, R::kFree);
  visit("validity_min_layer_diameters", o.validity_min_layer_diameters, R::kFree);
  visit("validity_min_plate_diameters", o.validity_min_plate_diameters, R::kFree);
  visit("write_vtk", o.write_vtk, R::kFree);
  visit("checkpoint_interval_s", o.checkpoint_interval_s, R::kFree);
  visit("checkpoint_every_steps", o.checkpoint_every_steps, R::kFree);
}

}  // namespace pebbledem::solver
