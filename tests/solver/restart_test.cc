// Restart files are checked before they are trusted: scene.bin against the CRC-32 its
// driver.json recorded (a same-size corruption used to resume with exit 0 and other results),
// and the library against the spheres' own bytes (a template whose spheres moved, keeping its
// id, count and volume, used to resume too).
#include <fstream>
#include <string>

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

TEST(RestartFiles, ADamagedSceneOrAChangedLibraryIsRefusedNamingTheFile) {
  const clump::Library lib = SmallLibrary();
  const CompressionTestOptions o = SmallBed();
  TempDir run;
  CompressionTestHooks stop;
  stop.on_chunk = [](std::string_view, double, std::int64_t) { throw Stopped{}; };
  EXPECT_THROW(CompressionTest(o, lib, run.path(), stop).Run(), Stopped);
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

}  // namespace
}  // namespace pebbledem::solver
