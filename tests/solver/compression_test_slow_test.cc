// The compression test end to end on a small bed of simple clumps: statics before the plate
// moves, the pressure's trend, restart files that give the same bits as an uninterrupted run,
// and the softened deposition against one at the test's stiffness.

#include "pebbledem/solver/compression_test.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <initializer_list>
#include <iostream>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../test_support.h"
#include "pebbledem/solver/micro_analysis.h"
#include "scene_fixtures.h"

namespace pebbledem::solver {
namespace {

namespace fs = std::filesystem;
using pebbledem::testing::ReadFile;
using pebbledem::testing::TempDir;

std::vector<std::vector<double>> ReadCsv(const fs::path& file) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);  // header
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::stringstream cells(line);
    std::string cell;
    while (std::getline(cells, cell, ',')) {
      // Empty fields (an undefined inertial number) read as -1, words (a plane's name) as NaN.
      char* end = nullptr;
      const double v = std::strtod(cell.c_str(), &end);
      row.push_back(cell.empty() ? -1.0 : (end == cell.c_str() ? std::nan("") : v));
    }
    rows.push_back(row);
  }
  return rows;
}

std::string Slurp(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(CompressionTest, AtRestTheFloorCarriesTheWeightAndPressureRisesWithStrain) {
  TempDir dir;
  const clump::Library lib = SmallLibrary();
  CompressionTestOptions o = SmallBed();
  o.wall_friction = 0.0;  // smooth side walls: all of the weight goes to the floor
  CompressionTest test(o, lib, dir.path());
  const CompressionTestSummary s = test.Run();
  EXPECT_GT(s.specimen.clumps, 100);
  // The run folder is whole without the command (issue 23): metadata.json written by the test,
  // its figures the summary's, no command line (a program that gave none).
  {
    const nlohmann::json meta = nlohmann::json::parse(ReadFile(dir / "metadata.json"));
    EXPECT_EQ(meta["command"], "simulate");
    EXPECT_TRUE(meta["arguments"].empty());
    EXPECT_EQ(meta["seed"], o.seed);
    EXPECT_EQ(meta["notes"]["clumps"], s.specimen.clumps);
    EXPECT_EQ(meta["notes"]["plate_pebbles"], s.plate_pebbles);
    EXPECT_EQ(meta["notes"]["resumed"], false);
    EXPECT_EQ(meta["validity"]["valid"], s.valid);
    EXPECT_EQ(meta["validity"]["reasons"].size(), s.invalid_reasons.size());
  }
  // Statics (the 1 %): the bed at rest presses the floor with its weight.
  EXPECT_NEAR(s.specimen.floor_force_over_weight, 1.0, 0.01);
  // Rained, levelled: the surface within a pebble of the layer, a random loose packing.
  EXPECT_NEAR(s.specimen.surface_mean_m, o.layer_thickness_m, 0.008);
  EXPECT_GT(s.specimen.porosity, 0.3);
  EXPECT_LT(s.specimen.porosity, 0.6);
  EXPECT_GT(s.specimen.coordination_number, 2.0);
  // Levelled by the lid: the surface (the mean over cells of a diameter of the highest sphere
  // top, lower than the lid by the grains' own roughness) near the layer on this bed of 3.3
  // diameters in a box of 8 (the quarter-diameter target is measured on the demo, README); the
  // plate's zero on the highest sphere under it, near the layer height (the lid's), and its
  // first contact at once. The bounds are from draws: with a refill round after each levelling
  // while the surface stood low, 22 draws (seeds 1 to 10 on two builds whose forces differ in
  // the last bits, and 11, 12) had the surface 0.28 to 0.51 d below the layer; with a refill
  // round only while the last one gained a tenth of a pebble, seeds 1 to 10 had it 0.32 to 0.60
  // d below, the plate's zero 0.064 d below to 0.080 d above the layer (a quarter diameter, the
  // flatness the protocol asks, bounds it), the first contact within 3e-5 d of the zero (a step
  // or two of the plate).
  const double d = s.specimen.mean_diameter_m;
  EXPECT_NEAR(s.specimen.surface_mean_m, o.layer_thickness_m, 0.75 * d);
  EXPECT_NEAR(s.specimen.surface_mean_under_plate_m, o.layer_thickness_m, 0.75 * d);
  EXPECT_NEAR(s.specimen.plate_zero_m, o.layer_thickness_m, 0.25 * d);
  EXPECT_NEAR(s.specimen.plate_gap_m, o.layer_thickness_m - s.specimen.plate_zero_m, 1e-12);
  EXPECT_GE(s.first_contact_penetration_mm, 0.0);
  EXPECT_LT(s.first_contact_penetration_mm, 1e3 * 0.01 * d);

  const auto rows = ReadCsv(dir / "pressure_strain.csv");
  ASSERT_GT(rows.size(), 100u);
  EXPECT_NEAR(rows.back()[0], o.final_strain_percent, 0.01);
  // strain = penetration / layer, pressure = force / area, in the files' units.
  for (const auto& r : rows) {
    EXPECT_NEAR(r[0], 100.0 * r[1] * 1e-3 / o.layer_thickness_m, 1e-5);
    EXPECT_NEAR(r[2], r[3] / (o.plate_length_m * o.plate_width_m) / 1e3, 1e-6 * (1 + r[2]));
  }
  // The trend: least-squares slope of pressure on strain positive, and the last quarter's mean
  // above twice the first quarter's.
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (const auto& r : rows) {
    sx += r[0];
    sy += r[2];
    sxx += r[0] * r[0];
    sxy += r[0] * r[2];
  }
  const double n = static_cast<double>(rows.size());
  const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  EXPECT_GT(slope, 0.0);
  const std::size_t q = rows.size() / 4;
  double first = 0, last = 0;
  for (std::size_t i = 0; i < q; ++i) {
    first += rows[i][2];
    last += rows[rows.size() - 1 - i][2];
  }
  EXPECT_GT(last, 2.0 * first);
  EXPECT_GT(s.peak_pressure_kPa, 0.0);

  // Every checkpoint's micro-analysis, and Table 2's shares adding up to one.
  const auto table = ReadCsv(dir / "contact_forces.csv");
  ASSERT_EQ(table.size(), o.checkpoints_percent.size());
  for (std::size_t i = 0; i < table.size(); ++i) {
    EXPECT_NEAR(table[i][0], o.checkpoints_percent[i], 0.005);
    EXPECT_NEAR(table[i][4] + table[i][5], 1.0, 1e-5);
    // The mean resultant lies between the mean normal force and the sum of the two means.
    EXPECT_GE(table[i][3], table[i][2] - 1e-9);
    EXPECT_LE(table[i][3], table[i][1] + table[i][2] + 1e-9);
    const std::string label = StrainLabel(o.checkpoints_percent[i]);
    const auto pdf = ReadCsv(dir / ("force_pdf_" + label + ".csv"));
    double total = 0.0;
    for (const auto& b : pdf) total += b[3];
    EXPECT_NEAR(total, 1.0, 1e-4) << label;
    const auto dirs = ReadCsv(dir / ("directions_" + label + ".csv"));
    EXPECT_EQ(dirs.size(), 3u * 36u);
  }
}

// Kills the run after step `kill_a` (while the bed forms, or at any step), resumes it and kills
// it again after `kill_b` (during the compression), resumes it to the end, and compares every
// result file with the uninterrupted run's.
void ExpectKilledTwiceGivesTheSameBits(const CompressionTestOptions& o,
                                       const clump::Library& lib,
                                       const fs::path& whole,
                                       std::int64_t total_steps,
                                       std::int64_t kill_a,
                                       std::int64_t kill_b) {
  SCOPED_TRACE(::testing::Message() << "kills after steps " << kill_a << " and " << kill_b);
  struct Killed {};
  auto kill_at = [](std::int64_t step) {
    CompressionTestHooks hooks;
    hooks.on_chunk = [step](std::string_view, double, std::int64_t now) {
      if (now >= step) throw Killed{};
    };
    return hooks;
  };
  TempDir killed;
  EXPECT_THROW(CompressionTest(o, lib, killed.path(), kill_at(kill_a)).Run(), Killed);
  // Restart files exist from the first step on, whenever the kill came.
  ASSERT_TRUE(CompressionTest::HasCheckpoint(killed.path()));
  EXPECT_THROW(CompressionTest::Resume(o, lib, killed.path(), kill_at(kill_b)).Run(), Killed);
  const CompressionTestSummary r = CompressionTest::Resume(o, lib, killed.path()).Run();
  EXPECT_EQ(r.steps, total_steps);
  EXPECT_EQ(Slurp(killed / "pressure_strain.csv"), Slurp(whole / "pressure_strain.csv"));
  EXPECT_EQ(Slurp(killed / "contact_forces.csv"), Slurp(whole / "contact_forces.csv"));
  EXPECT_EQ(Slurp(killed / "specimen.json"), Slurp(whole / "specimen.json"));
  for (double c : o.checkpoints_percent) {
    const std::string name = "contacts_" + StrainLabel(c) + ".csv";
    EXPECT_EQ(Slurp(killed / name), Slurp(whole / name)) << name;
  }
}

TEST(CompressionTest, AResumeAfterAKillAtARandomStepGivesTheSameBits) {
  omp_set_num_threads(2);
  const clump::Library lib = SmallLibrary();
  CompressionTestOptions o = SmallBed();
  o.checkpoint_every_steps = 4000;
  TempDir whole;
  const CompressionTestSummary s = CompressionTest(o, lib, whole.path()).Run();

  // The compression's first step is known from the rows: the last row's step count is the
  // compression's length.
  const auto rows = ReadCsv(whole / "pressure_strain.csv");
  const auto compression_steps = static_cast<std::int64_t>(rows.back()[11]);
  const std::int64_t deposition_steps = s.steps - compression_steps;
  ASSERT_GT(deposition_steps, 4000);
  ASSERT_GT(compression_steps, 1);

  // The draw that failed a clean clone's CI: a kill before the first checkpoint (every 4000
  // steps, and the rain's end) left no restart files. Replayed at its steps, where they fall
  // in this bed's stages (the second one inside the compression).
  {
    SCOPED_TRACE("replay of the failing draw");
    ExpectKilledTwiceGivesTheSameBits(
        o, lib, whole.path(), s.steps, 1538, std::min<std::int64_t>(205609, s.steps - 1));
  }
  // A kill after the very first chunk of steps, long before any stage ends.
  {
    SCOPED_TRACE("kill after the first chunk of steps");
    ExpectKilledTwiceGivesTheSameBits(o, lib, whole.path(), s.steps, 1, deposition_steps + 1);
  }
  // And a fresh draw, its seed printed (PEBBLEDEM_TEST_SEED replays it).
  std::mt19937_64 rng(pebbledem::testing::TestSeed());
  const std::int64_t kill_a = std::uniform_int_distribution<std::int64_t>(1, deposition_steps)(rng);
  const std::int64_t kill_b =
      std::uniform_int_distribution<std::int64_t>(deposition_steps + 1, s.steps - 1)(rng);
  ExpectKilledTwiceGivesTheSameBits(o, lib, whole.path(), s.steps, kill_a, kill_b);
  omp_set_num_threads(omp_get_num_procs());
}

// The mean pressure over the second half of a run's strain, kPa.
double SecondHalfPressure(const fs::path& run, double final_strain_percent) {
  double sum = 0.0;
  int n = 0;
  for (const auto& r : ReadCsv(run / "pressure_strain.csv")) {
    if (r[0] >= 0.5 * final_strain_percent) {
      sum += r[2];
      ++n;
    }
  }
  return n > 0 ? sum / n : 0.0;
}

// One specimen, many tests: a specimen pressed again with the configuration that made it gives
// that run's bits; pressed by the quasi-static plate (faster where the bed carries load) its
// curve is the constant-speed one within the scatter between specimens of three seeds; a
// configuration that makes another specimen is refused.
TEST(CompressionTest, APressedSpecimenGivesTheSameBitsAndTheQuasiStaticPlateTheSameCurve) {
  const clump::Library lib = SmallLibrary();
  CompressionTestOptions o = SmallBed();
  o.final_strain_percent = 3.0;
  o.checkpoints_percent = {0.0, 1.5, 3.0};
  o.record_every_percent = 0.05;
  // Quasi-static on this soft bed: inertial number 3e-4 to 7e-4 over the seeds, the lower
  // where the specimen carries more (at 300 mm/min, 7.5e-4 on one specimen, the second half's
  // mean pressure is 1.3 to 1.6 times higher: the curve depends on the speed).
  o.plate_speed_mm_per_min = 100.0;
  std::vector<double> constant, constant_inertial;
  std::vector<TempDir> runs(3);
  for (int k = 0; k < 3; ++k) {
    CompressionTestOptions seeded = o;
    seeded.seed = o.seed + static_cast<std::uint64_t>(k);
    const CompressionTestSummary s = CompressionTest(seeded, lib, runs[k].path()).Run();
    constant.push_back(SecondHalfPressure(runs[k].path(), o.final_strain_percent));
    constant_inertial.push_back(s.inertial_number);
    std::cout << "[ seed " << seeded.seed << " ] constant: second-half pressure " << constant.back()
              << " kPa, inertial number " << s.inertial_number << ", " << s.steps << " steps\n";
  }
  const fs::path specimen = CompressionTest::SpecimenFolder(runs[0].path());
  {
    SCOPED_TRACE("pressed again with the same configuration");
    TempDir again;
    CompressionTest::FromSpecimen(o, lib, specimen, again.path()).Run();
    EXPECT_EQ(Slurp(again / "pressure_strain.csv"), Slurp(runs[0] / "pressure_strain.csv"));
    EXPECT_EQ(Slurp(again / "contact_forces.csv"), Slurp(runs[0] / "contact_forces.csv"));
    EXPECT_EQ(Slurp(again / "specimen_clumps.csv"), Slurp(runs[0] / "specimen_clumps.csv"));
  }
  {
    SCOPED_TRACE("the quasi-static plate");
    // The specimen that carries the most (the lowest inertial number at the constant speed):
    // which seed that is changes with the last bits of the engine's arithmetic (seed 11 gave
    // 5.2 kPa until 2026-12-25 and 1.4 after the rotation's series), and the plate can go
    // faster than the constant speed only where the bed is under its target.
    const std::size_t k = static_cast<std::size_t>(
        std::min_element(constant_inertial.begin(), constant_inertial.end()) -
        constant_inertial.begin());
    CompressionTestOptions qs = o;
    qs.seed = o.seed + k;
    qs.plate_control = PlateControl::kQuasiStatic;
    qs.plate_max_speed_mm_per_min = 20.0 * o.plate_speed_mm_per_min;
    // 1.5 times that specimen's own inertial number at the constant speed (the default,
    // 2.5e-4, is below it: the plate would keep the constant speed), under the verdict's 1e-3.
    qs.quasi_static_inertial_number = std::min(1.5 * constant_inertial[k], 8e-4);
    TempDir fast;
    const CompressionTestSummary s =
        CompressionTest::FromSpecimen(
            qs, lib, CompressionTest::SpecimenFolder(runs[k].path()), fast.path())
            .Run();
    const double p = SecondHalfPressure(fast.path(), o.final_strain_percent);
    const auto rows = ReadCsv(fast / "pressure_strain.csv");
    const double steps = rows.back()[11];
    const double constant_steps = ReadCsv(runs[k] / "pressure_strain.csv").back()[11];
    std::cout << "[ quasi-static ] second-half pressure " << p << " kPa, inertial number "
              << s.inertial_number << ", " << steps << " compression steps against "
              << constant_steps << "\n";
    const double scatter = *std::max_element(constant.begin(), constant.end()) -
                           *std::min_element(constant.begin(), constant.end());
    EXPECT_LE(std::abs(p - constant[k]), scatter);
    // Faster: fewer steps for the same strain, never slower than asked nor above the cap.
    EXPECT_LT(steps, 0.95 * constant_steps);
    for (const auto& r : rows) {
      EXPECT_GE(r[12], o.plate_speed_mm_per_min * (1.0 - 1e-9));
      EXPECT_LE(r[12], qs.plate_max_speed_mm_per_min * (1.0 + 1e-9));
    }
    EXPECT_LT(s.inertial_number, 1.2 * qs.quasi_static_inertial_number);
    // The strain grid of the constant plate's rows, and its checkpoints.
    EXPECT_NEAR(rows.back()[0], o.final_strain_percent, 1e-9);
    EXPECT_EQ(ReadCsv(fast / "contact_forces.csv").size(), o.checkpoints_percent.size());
  }
  {
    SCOPED_TRACE("another specimen's configuration");
    CompressionTestOptions other = o;
    other.layer_thickness_m = 0.03;
    TempDir refused;
    const std::string message = pebbledem::testing::ErrorOf(
        [&] { CompressionTest::FromSpecimen(other, lib, specimen, refused.path()); });
    EXPECT_NE(message.find("driver.json: specimen_options"), std::string::npos) << message;
    EXPECT_NE(message.find("fields that differ: layer_thickness_m;"), std::string::npos) << message;
  }
}

TEST(CompressionTest, FrictionlessEqualSpheresRainToRandomClosePacking) {
  // Frictionless equal spheres poured under gravity pack at random close packing, solid fraction
  // 0.64 (Silbert et al. 2002, Phys. Rev. E 65, 031304: 0.634-0.64 at zero friction; Scott and
  // Kilgour 1969: 0.637): porosity 0.36 in the interior, away from walls and the top. Stated
  // tolerance 0.02 (a small bed: about 500 spheres in the interior).
  clump::Library lib;
  lib.folder = "in-memory";
  lib.clumps.push_back(clump::MakeSingleSphere("ball", 0.003));
  CompressionTestOptions o = SmallBed();
  o.friction = o.wall_friction = o.deposition_friction = o.deposition_wall_friction = 0.0;
  o.final_strain_percent = 1.0;  // the specimen is the point, and the plate's first contact
  o.checkpoints_percent = {0.0, 1.0};
  o.validity_plate_pebbles_strain_percent = 0.5;
  // Frictionless packings settle slowly (soft modes): half a second of settling, to 1e-2.
  o.settle_max_time_s = 0.5;
  o.settle_test_max_unbalanced_ratio = 1e-2;
  TempDir dir;
  const CompressionTestSummary s = CompressionTest(o, lib, dir.path()).Run();
  const double d = 0.006;
  EXPECT_NEAR(s.specimen.mean_diameter_m, d, 1e-12);
  EXPECT_NEAR(s.specimen.porosity, 0.36, 0.02);
  // The whole layer is looser (the walls, the floor and the top loosen the packing by them).
  EXPECT_GT(s.specimen.porosity_layer, s.specimen.porosity + 0.01);
  // The profile by height, written beside: slices of half a diameter from the floor, the first
  // one loosened by the floor (a sphere touches it at one point).
  const auto profile = ReadCsv(dir / "porosity_profile.csv");
  ASSERT_GE(profile.size(), 10u);
  EXPECT_NEAR(profile.front()[0], 0.0, 1e-9);
  EXPECT_NEAR(profile[1][0], 1e3 * 0.5 * d, 1e-6);
  EXPECT_GT(profile.front()[2], s.specimen.porosity + 0.05);
}

// Whether one of the run's warnings holds every one of `parts`.
bool AWarningSays(const std::vector<std::string>& warnings,
                  std::initializer_list<std::string_view> parts) {
  return std::any_of(warnings.begin(), warnings.end(), [&parts](const std::string& w) {
    return std::all_of(parts.begin(), parts.end(), [&w](std::string_view p) {
      return w.find(p) != std::string::npos;
    });
  });
}

// Equal spheres of radius 3 mm: a library of one.
clump::Library BallLibrary() {
  clump::Library lib;
  lib.folder = "in-memory";
  lib.clumps.push_back(clump::MakeSingleSphere("ball", 0.003));
  return lib;
}

// A bed of about 300 balls for the specimen alone: a box of 8 diameters, a layer of 4 (an
// interior two diameters deep), the plate pressed to 1 %, the settles short.
CompressionTestOptions BallBed() {
  CompressionTestOptions o = SmallBed();
  o.container_length_m = o.container_width_m = o.container_height_m = 0.05;
  o.layer_thickness_m = 0.025;
  o.plate_length_m = o.plate_width_m = 0.03;
  o.final_strain_percent = 1.0;
  o.checkpoints_percent = {0.0, 1.0};
  o.validity_plate_pebbles_strain_percent = 0.5;
  o.settle_max_time_s = 0.5;
  o.settle_test_max_unbalanced_ratio = 1e-2;
  return o;
}

// The porosity of the whole layer [0, L] x [0, W] x [0, layer] by voxels, from the bed as the
// plate found it (specimen_clumps.csv: each ball's centre and scale): a second measure of the
// bulk porosity, which the run takes from the pebbles' mass.
double LayerPorosityByVoxels(const fs::path& run, const CompressionTestOptions& o) {
  std::vector<Eigen::Vector4d> spheres;
  for (const auto& r : ReadCsv(run / "specimen_clumps.csv")) {
    spheres.emplace_back(r[3], r[4], r[5], 0.003 * r[2]);
  }
  const BedVoxels voxels(spheres, o.container_length_m, o.container_width_m, o.layer_thickness_m);
  return voxels.Porosity({0.0, 0.0, 0.0},
                         {o.container_length_m, o.container_width_m, o.layer_thickness_m});
}

TEST(CompressionTest, ATargetPorosityIsReachedByLoweringTheMakingsFriction) {
  // Equal spheres rained at friction 0.5 pack loose, the more so in this box of 8 diameters and
  // a layer of 4 (walls, floor and lid loosen the packing next to them); a bulk porosity of
  // 0.48 over the layer needs a denser bed. The rain brings that volume of balls, the lid
  // presses it into the layer, and where the bed does not yield the making's friction is
  // lowered (to 0.054 at seed 11). Checked: the bulk porosity by the balls' mass and by a voxel
  // count of the layer (a second method: 0.0012 apart at seed 11, within 0.01), nothing struck
  // off, the friction found below the deposition's, the surface near the layer (0.28 d below
  // at seed 11: the lid's surface is as rough as the grains), and the interior no denser than
  // random close packing of frictionless spheres (solid fraction 0.64, porosity 0.36: Silbert
  // et al. 2002; the RCP test's tolerance of 0.02), which no friction can pass.
  const clump::Library lib = BallLibrary();
  CompressionTestOptions o = BallBed();
  o.deposition_friction = o.deposition_wall_friction = 0.5;
  o.target_porosity = 0.48;
  o.checkpoint_every_steps = 400;  // for the kill below
  TempDir dir;
  const CompressionTestSummary s = CompressionTest(o, lib, dir.path()).Run();
  const double d = s.specimen.mean_diameter_m;
  EXPECT_NEAR(s.specimen.porosity_bulk, o.target_porosity, 0.005);
  EXPECT_NEAR(LayerPorosityByVoxels(dir.path(), o), s.specimen.porosity_bulk, 0.01);
  EXPECT_EQ(s.specimen.clumps_removed_by_levelling, 0);
  EXPECT_LT(s.specimen.making_friction, o.deposition_friction);
  EXPECT_GE(s.specimen.making_friction, 0.0);
  EXPECT_DOUBLE_EQ(s.specimen.making_wall_friction,
                   s.specimen.making_friction / o.deposition_friction * o.deposition_wall_friction);
  EXPECT_NEAR(s.specimen.surface_mean_m, o.layer_thickness_m, 0.5 * d);
  EXPECT_GT(s.specimen.porosity, 0.36 - 0.02);
  for (const std::string& w : s.warnings) {
    EXPECT_EQ(w.find("target_porosity"), std::string::npos) << w;
  }
  // Killed while the lid waits for the bed at a lowered friction (restart files every 400
  // steps: one falls inside the lid's stage) and resumed, the run gives the same bits: the
  // friction found and the lid's wait are part of the restart files. The lid's steps are the
  // stages' before it, in the order they ran (one round of rain: rain, settle, level).
  std::int64_t before_lid = 0, lid_steps = 0;
  for (const auto& [stage, line] : s.solver_profile) {
    const std::int64_t steps = std::stoll(line);  // "N steps, ..."
    if (stage == "lid down") {
      lid_steps = steps;
      break;
    }
    before_lid += steps;
  }
  ASSERT_GT(lid_steps, 800);
  const auto rows = ReadCsv(dir / "pressure_strain.csv");
  const auto compression_steps = static_cast<std::int64_t>(rows.back()[11]);
  ExpectKilledTwiceGivesTheSameBits(
      o, lib, dir.path(), s.steps, before_lid + lid_steps / 2, s.steps - compression_steps / 2);
}

TEST(CompressionTest, ATargetPorosityDenserThanRandomClosePackingIsStruckOffAndSaidSo) {
  // Spheres cannot pack randomly denser than a porosity of 0.36 (random close packing, as
  // above), and the layer's walls loosen them further: a bulk target of 0.34 is out of reach.
  // The lid lowers the friction to 0, waits, and then strikes off what it cannot press in; the
  // run says the target was not reached, with the porosity it reached, no denser than random
  // close packing (0.461 at seed 11, 67 balls struck off, the interior 0.370).
  const clump::Library lib = BallLibrary();
  CompressionTestOptions o = BallBed();
  o.target_porosity = 0.34;
  TempDir dir;
  const CompressionTestSummary s = CompressionTest(o, lib, dir.path()).Run();
  EXPECT_EQ(s.specimen.making_friction, 0.0);
  EXPECT_GT(s.specimen.clumps_removed_by_levelling, 0);
  EXPECT_GT(s.specimen.porosity_bulk, 0.36 - 0.02);
  EXPECT_TRUE(AWarningSays(s.warnings, {"specimen.target_porosity = 0.34 was not reached"}));
}

TEST(CompressionTest, ATargetLooserThanTheRainFillsTheLayerOnlySoHighAndSaysSo) {
  // Balls rained at friction 0.37 pack far denser than a bulk porosity of 0.62 over this layer:
  // the target's balls fill it only about two thirds high. Nothing presses them (the lid meets
  // no ball, or a few), the friction stays the deposition's, the mass is the target's, and the
  // run says the surface stands low and which way to turn the keys.
  const clump::Library lib = BallLibrary();
  CompressionTestOptions o = BallBed();
  o.target_porosity = 0.62;
  TempDir dir;
  const CompressionTestSummary s = CompressionTest(o, lib, dir.path()).Run();
  const double d = s.specimen.mean_diameter_m;
  EXPECT_NEAR(s.specimen.porosity_bulk, o.target_porosity, 0.005);
  EXPECT_DOUBLE_EQ(s.specimen.making_friction, o.deposition_friction);
  EXPECT_LT(s.specimen.surface_mean_m, o.layer_thickness_m - 0.5 * d);
  EXPECT_TRUE(AWarningSays(s.warnings,
                           {"specimen.target_porosity = 0.62: after levelling the surface",
                            "lower specimen.target_porosity"}));
}

// A layer thinner than every pebble: the levelling strikes all of them off. The run stops with a
// message naming the key to change (it used to wait forever for the empty bed to settle).
TEST(CompressionTest, ALayerThinnerThanThePebblesIsAClearErrorNotAHang) {
  TempDir dir;
  CompressionTestOptions o = SmallBed();
  o.layer_thickness_m = 0.003;                // under half the smallest pebble (8 mm)
  const clump::Library lib = SmallLibrary();  // the test keeps a reference
  CompressionTest test(o, lib, dir.path());
  try {
    test.Run();
    ADD_FAILURE() << "ran on an empty bed";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("specimen.layer_thickness_m"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("holds no pebble"), std::string::npos) << e.what();
  }
  // The console's line for a plate that touched nothing (no "-1 mm").
  EXPECT_EQ(FirstContactText(-1.0), "the plate touched no pebble");
  EXPECT_EQ(FirstContactText(0.5), "the first contact came 0.50 mm below the plate's zero");
}

TEST(CompressionTest, ResumingWithAnotherConfigurationIsRefused) {
  TempDir dir;
  const clump::Library lib = SmallLibrary();
  CompressionTestOptions o = SmallBed();
  struct Killed {};
  CompressionTestHooks hooks;
  // Stopped in the first settle: the rain's end wrote the restart files.
  hooks.on_chunk = [](std::string_view stage, double, std::int64_t) {
    if (stage == "settle") throw Killed{};
  };
  EXPECT_THROW(CompressionTest(o, lib, dir.path(), hooks).Run(), Killed);
  o.friction = 0.5;
  const std::string message =
      pebbledem::testing::ErrorOf([&] { CompressionTest::Resume(o, lib, dir.path()); });
  EXPECT_NE(message.find("driver.json: options"), std::string::npos) << message;
  EXPECT_NE(message.find("fields that differ: friction)"), std::string::npos) << message;
  TempDir empty;
  const std::string none =
      pebbledem::testing::ErrorOf([&] { CompressionTest::Resume(o, lib, empty.path()); });
  EXPECT_NE(none.find("nothing to resume"), std::string::npos) << none;
  // A hand-edited stage out of range is refused, naming the field (it used to hang).
  o.friction = SmallBed().friction;
  const fs::path driver = dir / "checkpoint" / "driver.json";
  for (const char* bad : {"99", "-1"}) {
    std::string text = Slurp(driver);
    const std::size_t at = text.find("\"stage\": ");
    ASSERT_NE(at, std::string::npos);
    const std::size_t end = text.find_first_of(",\n", at);
    text.replace(at, end - at, std::string("\"stage\": ") + bad);
    std::ofstream(driver, std::ios::binary) << text;
    const std::string stage =
        pebbledem::testing::ErrorOf([&] { CompressionTest::Resume(o, lib, dir.path()); });
    EXPECT_NE(stage.find("driver.json: stage"), std::string::npos) << stage;
  }
}

TEST(CompressionTest, SoftDepositionGivesTheSameSpecimenAsTheTestsStiffness) {
  const clump::Library lib = SmallLibrary();
  CompressionTestOptions soft = SmallBed();
  soft.final_strain_percent = 0.5;  // the specimen is the point here
  soft.checkpoints_percent = {0.0};
  CompressionTestOptions stiff = soft;
  stiff.deposition_stiffness_factor = 1.0;
  TempDir a, b;
  const SpecimenReport s = CompressionTest(soft, lib, a.path()).Run().specimen;
  const SpecimenReport t = CompressionTest(stiff, lib, b.path()).Run().specimen;
  // The two beds differ at random (the same rain, different bounces); the stated tolerances:
  // surface height within half a pebble, porosity within 0.03, coordination within 15 %, and
  // the overlaps at the test's stiffness alike (both carry the same weight on the same springs)
  // within a factor 1.5 on the mean.
  EXPECT_NEAR(s.surface_mean_m, t.surface_mean_m, 0.5 * t.mean_diameter_m);
  EXPECT_NEAR(s.porosity, t.porosity, 0.03);
  EXPECT_NEAR(s.coordination_number, t.coordination_number, 0.15 * t.coordination_number);
  EXPECT_LT(s.mean_overlap_fraction, 1.5 * t.mean_overlap_fraction);
  EXPECT_GT(s.mean_overlap_fraction, t.mean_overlap_fraction / 1.5);
  // Both end at rest at the test's stiffness: floor and side walls carry the weight (1 %). (How
  // much of it the side walls take by friction is random, 1-5 %, and not compared.)
  EXPECT_NEAR(s.walls_force_over_weight, 1.0, 0.01);
  EXPECT_NEAR(t.walls_force_over_weight, 1.0, 0.01);
}

TEST(CompressionTest, ASizeTableDrawsEachClassByMass) {
  TempDir dir;
  const clump::Library lib = SmallLibrary();
  CompressionTestOptions o = SmallBed();
  o.final_strain_percent = 0.5;  // the specimen is the point here
  o.checkpoints_percent = {0.0};
  o.draw = DrawMode::kTable;
  o.size_diameters_mm = {9.0, 12.0};
  o.size_mass_fractions = {0.5, 0.5};
  CompressionTest(o, lib, dir.path()).Run();
  // Every clump scaled to one of the two volume-equivalent diameters; their masses near half
  // and half (about 150 clumps: a binomial spread of a few per cent; 0.35-0.65 allowed, and
  // levelling takes clumps of both classes alike).
  const auto rows = ReadCsv(dir / "specimen_clumps.csv");
  ASSERT_GT(rows.size(), 50u);
  double small = 0.0, all = 0.0;
  for (const auto& r : rows) {
    const auto& t = lib.clumps[static_cast<std::size_t>(r[1])];
    const double d = r[2] * std::cbrt(6.0 * t.volume_m3 / std::numbers::pi);
    const bool is_small = std::abs(d - 0.009) < 1e-12;
    EXPECT_TRUE(is_small || std::abs(d - 0.012) < 1e-12) << d;
    const double mass = d * d * d;
    all += mass;
    if (is_small) small += mass;
  }
  EXPECT_GT(small / all, 0.35);
  EXPECT_LT(small / all, 0.65);
}

}  // namespace
}  // namespace pebbledem::solver
