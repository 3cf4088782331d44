#include "pebbledem/liggghts/liggghts.h"

#include <sys/stat.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "../test_support.h"
#include "pebbledem/clump/clump.h"
#include "pebbledem/core/error.h"
#include "pebbledem/solver/compression_test.h"

namespace pebbledem::liggghts {
namespace {

using pebbledem::testing::ReadFile;
using pebbledem::testing::TempDir;
using pebbledem::testing::WriteFile;
namespace fs = std::filesystem;

bool IsPrime(std::uint64_t n) {
  if (n < 2) return false;
  for (std::uint64_t d = 2; d * d <= n; ++d) {
    if (n % d == 0) return false;
  }
  return true;
}

// The number after `key` on the line that holds `line_key`.
double NumberAfter(const std::string& deck, const std::string& line_key, const std::string& key) {
  const std::size_t line = deck.find(line_key);
  if (line == std::string::npos) return std::nan("");
  const std::size_t at = deck.find(key, line);
  if (at == std::string::npos || at > deck.find('\n', line)) return std::nan("");
  return std::stod(deck.substr(at + key.size()));
}

// A library of one sphere of radius 5 mm: its mass and inertia are known in closed form.
clump::Library OneSphere(const fs::path& folder) {
  clump::WriteLibrary(folder, "test", {clump::MakeSingleSphere("ball", 0.005)});
  return clump::ReadLibrary(folder);
}

solver::CompressionTestOptions Options(const fs::path& library) {
  solver::CompressionTestOptions o;
  o.library = library;
  o.container_length_m = 0.1;
  o.container_width_m = 0.1;
  o.container_height_m = 0.1;
  o.layer_thickness_m = 0.04;
  o.plate_length_m = 0.05;
  o.plate_width_m = 0.05;
  o.levelling = solver::Levelling::kTop;  // the one the deck exports
  return o;
}

TEST(LiggghtsDeck, CarriesTheExactMassInertiaAndTheEmbeddedSolversTimeStep) {
  TempDir dir;
  const clump::Library lib = OneSphere(dir / "lib");
  solver::CompressionTestOptions o = Options(lib.folder);
  const DeckSummary d = WriteDeck(o, lib, dir / "deck");
  const std::string deck = ReadFile(d.deck);
  // Closed forms: m = rho 4/3 pi r^3, I = 2/5 m r^2 about every axis.
  const double r = 0.005, m = 2777.0 * 4.0 / 3.0 * M_PI * r * r * r, inertia = 0.4 * m * r * r;
  EXPECT_NEAR(NumberAfter(deck, "fix pts1 ", " mass ") / m, 1.0, 1e-8);
  EXPECT_NEAR(NumberAfter(deck, "fix pts1 ", " inertia_tensor ") / inertia, 1.0, 1e-8);
  // The critical step as the embedded solver's: sqrt(I / (k R^2)) < sqrt(m / k), k = ks.
  const double dt = 0.2 * std::sqrt(inertia / (2.4e7 * r * r));
  EXPECT_NEAR(d.time_step_test_s / dt, 1.0, 1e-12);
  EXPECT_NEAR(d.time_step_deposition_s / (dt / std::sqrt(0.01)), 1.0, 1e-12);
  const std::size_t timestep = deck.find("\ntimestep ");  // the first: the deposition's
  ASSERT_NE(timestep, std::string::npos);
  EXPECT_NEAR(std::stod(deck.substr(timestep + 10)) / d.time_step_deposition_s, 1.0, 1e-8);
  // The rain: the overfill times what the layer holds at the porosity guess; then levelling.
  EXPECT_NEAR(d.planned_mass_kg, 1.15 * 0.58 * 2777.0 * 0.1 * 0.1 * 0.04, 1e-12);
  EXPECT_NE(deck.find("variable above atom v_top>0.04\ngroup above variable above\n"
                      "delete_atoms group above\n"),
            std::string::npos);
  EXPECT_EQ(d.clumps, static_cast<int>(std::lround(d.planned_mass_kg / m)));
  EXPECT_NEAR(NumberAfter(deck, "fix rain ", " mass ") / d.planned_mass_kg, 1.0, 1e-8);
  // The plate: 5.65 % of 40 mm at 200 mm/min; a row per 0.01 %; six checkpoints.
  const double step = 200.0 / 60.0 / 1000.0 * d.time_step_test_s;
  EXPECT_EQ(d.plate_steps, std::llround(0.0565 * 0.04 / step));
  EXPECT_EQ(d.steps_per_row, std::llround(0.0001 * 0.04 / step));
  ASSERT_EQ(d.checkpoint_steps.size(), 6u);
  EXPECT_EQ(d.checkpoint_steps.front(), 0);
  EXPECT_EQ(d.checkpoint_steps.back(), d.plate_steps);
  for (const char* label : {"0.00", "1.13", "5.65"}) {
    EXPECT_NE(deck.find(fmt::format("contacts_{}.txt", label)), std::string::npos) << label;
  }
  // Every seed LIGGGHTS reads is a prime above 10000.
  for (const char* key : {"particletemplate/multisphere ", "discrete/numberbased ", " seed "}) {
    const std::size_t at = deck.find(key);
    ASSERT_NE(at, std::string::npos) << key;
    const auto seed = std::stoull(deck.substr(at + std::string(key).size()));
    EXPECT_GT(seed, 10000u) << key;
    EXPECT_TRUE(IsPrime(seed)) << key << " " << seed;
  }
  EXPECT_EQ(NextPrime(10000), 10007u);
  EXPECT_EQ(NextPrime(10007), 10009u);
  // Every difference from the embedded solver is said in the deck.
  EXPECT_GE(d.differences.size(), 5u);
  for (const std::string& line : d.differences) EXPECT_NE(deck.find(line), std::string::npos);
  EXPECT_NE(deck.find("fix local_damping all addforce"), std::string::npos);
  EXPECT_TRUE(fs::is_regular_file(dir / "deck" / "templates" / "ball.txt"));
  EXPECT_EQ(ReadFile(dir / "deck" / "templates" / "ball.txt"), "0 0 0 0.005\n");
}

// A folder's name reaches the deck only in a comment: a line break in it must not end the
// comment and leave a LIGGGHTS command (`shell` runs a program).
TEST(LiggghtsDeck, ALineBreakInTheLibrarysFolderStaysInTheComment) {
  TempDir dir;
  const clump::Library lib = OneSphere(dir / "lib\nshell touch pwned\r\nrun 1");
  const std::string deck = ReadFile(WriteDeck(Options(lib.folder), lib, dir / "deck").deck);
  std::istringstream lines(deck);
  for (std::string line; std::getline(lines, line);) {
    EXPECT_NE(line.rfind("shell", 0), 0u) << line;
    EXPECT_EQ(line.find('\r'), std::string::npos) << line;
  }
  EXPECT_NE(deck.find("lib?shell touch pwned??run 1"), std::string::npos);
}

TEST(LiggghtsDeck, ScalesBySizeRatioAndRefusesASizeTable) {
  TempDir dir;
  const clump::Library lib = OneSphere(dir / "lib");
  solver::CompressionTestOptions o = Options(lib.folder);
  o.size_ratio = 1.5;
  const std::string deck = ReadFile(WriteDeck(o, lib, dir / "deck").deck);
  const double r = 0.005, m = 2777.0 * 4.0 / 3.0 * M_PI * r * r * r;
  EXPECT_NEAR(NumberAfter(deck, "fix pts1 ", " mass ") / (m * 1.5 * 1.5 * 1.5), 1.0, 1e-8);
  EXPECT_NEAR(
      NumberAfter(deck, "fix pts1 ", " inertia_tensor ") / (0.4 * m * r * r * std::pow(1.5, 5)),
      1.0,
      1e-8);
  EXPECT_NEAR(NumberAfter(deck, "fix pts1 ", " scale "), 1.5, 1e-12);
  o.draw = solver::DrawMode::kTable;
  try {
    WriteDeck(o, lib, dir / "deck2");
    ADD_FAILURE() << "a size table was exported";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("specimen.draw"), std::string::npos) << e.what();
  }
  o.draw = solver::DrawMode::kUniform;
  o.levelling = solver::Levelling::kCentroid;
  try {
    WriteDeck(o, lib, dir / "deck3");
    ADD_FAILURE() << "levelling by the centroid was exported";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("specimen.levelling"), std::string::npos) << e.what();
  }
  // A target porosity needs the lid, which is not exported: named before the levelling (a
  // user who then set levelling = "top" was refused by the target's own check).
  o.levelling = solver::Levelling::kLid;
  o.target_porosity = 0.45;
  try {
    WriteDeck(o, lib, dir / "deck4");
    ADD_FAILURE() << "a target porosity was exported";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("specimen.target_porosity = 0.45: expected 0 (off)"),
              std::string::npos)
        << e.what();
  }
}

// A deck.json that is not the plan simulate wrote (a hand edit, a damaged file) is refused
// naming the file and the keys, before any output is read: nlohmann's own exception named none.
TEST(LiggghtsConvert, ADamagedDeckPlanIsRefusedNamingTheFile) {
  TempDir dir;
  const clump::Library lib = OneSphere(dir / "lib");
  const solver::CompressionTestOptions o = Options(lib.folder);
  const fs::path deck = dir / "deck";
  WriteDeck(o, lib, deck);
  for (const char* text :
       {"{\"plate_speed_m_s\": 1e99999}", "{\"plate_speed_m_s\": \"fast\"}", "[1]"}) {
    SCOPED_TRACE(text);
    WriteFile(deck / "deck.json", text);
    const std::string message =
        pebbledem::testing::ErrorOf([&] { ConvertOutput(deck, o, dir / "run"); });
    EXPECT_NE(message.find("deck.json: is not the deck's plan as simulate wrote it"),
              std::string::npos)
        << message;
  }
}

TEST(LiggghtsConvert, WritesTheCurveAndTheContactStatisticsOfTheEnginesOutput) {
  TempDir dir;
  const clump::Library lib = OneSphere(dir / "lib");
  const solver::CompressionTestOptions o = Options(lib.folder);
  const fs::path deck = dir / "deck";
  const DeckSummary d = WriteDeck(o, lib, deck);
  WriteFile(
      deck / "liggghts.out",
      "INFO: Particle insertion rain: inserted 3 particle templates (mass 4.5e-03) at step 1\n"
      " - a total of 5 particle templates (mass 7.500000e-03) inserted so far.\n"
      "pebbledem: plate starts at z = 0.0123 m\n");
  WriteFile(
      deck / "specimen_spheres.txt",
      "ITEM: TIMESTEP\n100\nITEM: NUMBER OF ATOMS\n3\nITEM: BOX BOUNDS ff ff ff\n0 0.1\n0 0.1\n"
      "0 0.1\nITEM: ATOMS id x y z radius\n1 0.02 0.02 0.005 0.005\n2 0.05 0.05 0.005 0.005\n"
      "3 0.05 0.05 0.012 0.005\n");
  // Three clumps left after levelling, 1.5 g each.
  WriteFile(
      deck / "specimen_bodies.txt",
      "ITEM: TIMESTEP\n100\nITEM: NUMBER OF ENTRIES\n3\nITEM: BOX BOUNDS ff ff ff\n0 0.1\n0 0.1\n"
      "0 0.1\nITEM: ENTRIES c_body_mass c_body_type\n0.0015 1\n0.0015 1\n0.0015 1\n");
  // Two rows of plate force: 200 N and 250 N on the 0.05 x 0.05 m plate: 80 and 100 kPa.
  WriteFile(
      deck / "plate_force.txt",
      fmt::format("# Time-averaged data for fix plate_force\n# TimeStep f_plate[3]\n{} 200\n{} "
                  "250\n",
                  d.steps_per_row,
                  2 * d.steps_per_row));
  // At every checkpoint the same contacts: a pair listed twice (two processes) and another.
  const std::string entries =
      "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ENTRIES\n3\nITEM: BOX BOUNDS ff ff ff\n0 0.1\n0 0.1\n"
      "0 0.1\nITEM: ENTRIES c_pairs[1] ...\n"
      // pos_i(3) pos_j(3) id_i id_j periodic f(3) fn(3) ft(3) point(3) ms_i ms_j
      "0.05 0.05 0.005 0.05 0.05 0.012 2 3 0 0 0 -4 0 0 -3 0 0 -1 0.05 0.05 0.0085 1 2\n"
      "0.05 0.05 0.005 0.05 0.05 0.012 3 2 0 0 0 -4 0 0 -3 0 0 -1 0.05 0.05 0.0085 1 2\n"
      "0.02 0.02 0.005 0.05 0.05 0.005 1 2 0 -1 -1 0 -1 -1 0 0 0 0 0.035 0.035 0.005 0 1\n";
  for (double c : o.checkpoints_percent) {
    WriteFile(deck / fmt::format("contacts_{}.txt", solver::StrainLabel(c)), entries);
  }
  const fs::path run = dir / "run";
  const LiggghtsRun r = ConvertOutput(deck, o, run);
  EXPECT_EQ(r.rained_clumps, 5);
  EXPECT_DOUBLE_EQ(r.rained_mass_kg, 7.5e-3);
  EXPECT_EQ(r.clumps, 3);
  EXPECT_NEAR(r.mass_kg, 4.5e-3, 1e-15);
  const double ball = 2777.0 * 4.0 / 3.0 * M_PI * 0.005 * 0.005 * 0.005;
  EXPECT_NEAR(r.template_mass_kg, 3 * ball, 1e-15);
  EXPECT_DOUBLE_EQ(r.plate_start_m, 0.0123);
  EXPECT_EQ(r.spheres, 3);
  EXPECT_NEAR(r.surface_max_m, 0.017, 1e-12);
  EXPECT_NEAR(r.peak_pressure_kPa, 100.0, 1e-9);
  const std::string curve = ReadFile(run / "pressure_strain.csv");
  EXPECT_EQ(curve.rfind("strain_percent,penetration_mm,pressure_kPa,plate_force_N", 0), 0u);
  EXPECT_NE(curve.find(",80,200,"), std::string::npos) << curve;
  EXPECT_NE(curve.find(",100,250,"), std::string::npos) << curve;
  // Table 2 over the two distinct pairs: normal 3 and sqrt(2) N, tangential 1 and 0 N.
  const std::string table = ReadFile(run / "contact_forces.csv");
  EXPECT_NE(table.find(fmt::format("{:.6g}", 0.5 * (3.0 + std::sqrt(2.0)))), std::string::npos)
      << table;
  const std::string contacts = ReadFile(run / "contacts_3.39.csv");
  EXPECT_EQ(std::count(contacts.begin(), contacts.end(), '\n'), 3);  // header + two pairs
}

TEST(LiggghtsRun, NotInstalledOrARejectedDeckIsAClearError) {
  TempDir dir;
  const clump::Library lib = OneSphere(dir / "lib");
  const fs::path deck = dir / "deck";
  WriteDeck(Options(lib.folder), lib, deck);
  try {
    RunDeck(deck, {.processes = 2, .liggghts = "/nonexistent/liggghts"});
    ADD_FAILURE() << "ran without LIGGGHTS";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("liggghts and openmpi-bin"), std::string::npos)
        << e.what();
  }
  // A LIGGGHTS that rejects the deck as LIGGGHTS does: an ERROR line, exit 1.
  const fs::path fake = dir / "fake-liggghts";
  WriteFile(
      fake,
      "#!/bin/sh\necho 'LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0)'\n"
      "echo 'ERROR: Illegal fix insert/rate/region command (./src/fix_insert.cpp:77)'\nexit 1\n");
  ::chmod(fake.c_str(), 0755);
  try {
    RunDeck(deck, {.processes = 1, .liggghts = fake.string()});
    ADD_FAILURE() << "a rejected deck passed";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("ERROR: Illegal fix insert/rate/region command"), std::string::npos)
        << what;
    EXPECT_NE(what.find("in.pebbledem"), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace pebbledem::liggghts
