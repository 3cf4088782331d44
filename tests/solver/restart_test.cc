// Restart files are checked before they are trusted: scene.bin against the CRC-32 its
// driver.json recorded (a same-size corruption used to resume with exit 0 and other results),
// and the library against the spheres' own bytes (a template whose spheres moved, keeping its
// id, count and volume, used to resume too).
#include <fstream>
#include <functional>
#include <string>

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include "../test_support.h"
#include "pebbledem/solver/compression_test.h"
#include "scene_fixtures.h"

namespace pebbledem::solver {
namespace {
namespace fs = std::filesystem;
using pebbledem::testing::ErrorOf;
using pebbledem::testing::ReadFile;
using pebbledem::testing::TempDir;

struct Stopped {};

// A run stopped at its first chunk of steps: its restart files as written before the first step.
void StopAtTheFirstChunk(const CompressionTestOptions& o,
                         const clump::Library& lib,
                         const fs::path& run) {
  CompressionTestHooks stop;
  stop.on_chunk = [](std::string_view, double, std::int64_t) { throw Stopped{}; };
  EXPECT_THROW(CompressionTest(o, lib, run, stop).Run(), Stopped);
}

TEST(RestartFiles, ADamagedSceneOrAChangedLibraryIsRefusedNamingTheFile) {
  const clump::Library lib = SmallLibrary();
  const CompressionTestOptions o = SmallBed();
  TempDir run;
  StopAtTheFirstChunk(o, lib, run.path());
  const fs::path scene = run / "checkpoint" / "scene.bin";
  ASSERT_TRUE(fs::exists(scene));
  EXPECT_NO_THROW(CompressionTest::Resume(o, lib, run.path()));

  const std::string bytes = ReadFile(scene);
  std::string damaged = bytes;
  damaged[damaged.size() / 2] = static_cast<char>(damaged[damaged.size() / 2] ^ 0x10);
  std::ofstream(scene, std::ios::binary) << damaged;
  const std::string message = ErrorOf([&] { CompressionTest::Resume(o, lib, run.path()); });
  EXPECT_NE(message.find(scene.string() + ": its CRC-32 is"), std::string::npos) << message;
  EXPECT_NE(message.find("not the"), std::string::npos) << message;
  std::ofstream(scene, std::ios::binary) << bytes;

  // The dumbbell's spheres moved by a micrometre: same id, count and volume, another library.
  clump::Library moved = lib;
  moved.clumps[1].spheres[0].center.x() += 1e-6;
  moved.clumps[1].spheres[1].center.x() += 1e-6;
  const std::string library = ErrorOf([&] { CompressionTest::Resume(o, moved, run.path()); });
  EXPECT_NE(library.find("driver.json: library"), std::string::npos) << library;
  EXPECT_NO_THROW(CompressionTest::Resume(o, lib, run.path()));
}

// driver.json's numbers are checked before they are used, and each refusal names the file and
// the field (a new user's trial: target_volume_m3 = 1e300 rained for ever, rained_volume_m3 =
// 1e300 stopped on "CriticalTimeStep: the scene holds no clump", a missing key was told as
// nlohmann's out_of_range, a missing CRC-32 blamed on scene.bin).
TEST(RestartFiles, ADamagedDriverStateIsRefusedNamingTheFileAndTheField) {
  const clump::Library lib = SmallLibrary();
  const CompressionTestOptions o = SmallBed();
  TempDir run;
  StopAtTheFirstChunk(o, lib, run.path());
  const fs::path driver = run / "checkpoint" / "driver.json";
  const std::string bytes = ReadFile(driver);
  const auto damaged = [&](const std::function<void(nlohmann::json&)>& damage) {
    nlohmann::json j = nlohmann::json::parse(bytes);
    damage(j);
    std::ofstream(driver) << j.dump();
    const std::string message = ErrorOf([&] { CompressionTest::Resume(o, lib, run.path()); });
    std::ofstream(driver) << bytes;
    return message;
  };
  const std::string named = driver.string() + ": ";
  for (const char* key : {"target_volume_m3", "rained_volume_m3", "pending_scale", "dt_test"}) {
    for (double value : {1e300, -1.0}) {
      const std::string m = damaged([&](nlohmann::json& j) { j[key] = value; });
      EXPECT_NE(m.find(named + key + ": "), std::string::npos) << m;
      EXPECT_NE(m.find("expected a number in ["), std::string::npos) << m;
    }
  }
  const std::string missing = damaged([](nlohmann::json& j) { j.erase("rng"); });
  EXPECT_NE(missing.find(named + "damaged: key 'rng' not found"), std::string::npos) << missing;
  const std::string no_crc = damaged([](nlohmann::json& j) { j.erase("scene_bin_crc32"); });
  EXPECT_NE(no_crc.find(named + "scene_bin_crc32: missing"), std::string::npos) << no_crc;
  EXPECT_NO_THROW(CompressionTest::Resume(o, lib, run.path()));
}

}  // namespace
}  // namespace pebbledem::solver
