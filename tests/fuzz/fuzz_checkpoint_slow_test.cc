// The checkpoint fuzz target's own frame (fuzz/readers.h), in the slow suite: it runs a small
// bed through every stage to write its restart files (4 s in release, over 100 s under the
// sanitizers on a loaded machine, too near the fast suite's timeout there).
#include <algorithm>
#include <filesystem>
#include <vector>

#include <gtest/gtest.h>

#include "../../fuzz/readers.h"

namespace pebbledem::fuzz {
namespace {
namespace fs = std::filesystem;

// The checkpoint target's own frame, against the program's writer: every stage's restart files
// of its bed, as the run wrote them, resume and step (none refused: the NUL-split layout and
// the CRC-32 set in driver.json reach scene.bin's reader intact), and damage is refused.
TEST(FuzzRegressions, TheCheckpointTargetResumesEveryStagesRestartFilesAndRefusesDamage) {
  const fs::path seeds = ScratchFolder() / "seeds";
  const int written = WriteCheckpointSeeds(seeds);
  EXPECT_GE(written, 6);  // rain, settles, lid, stiffening, compression
  std::vector<std::uint8_t> last;
  for (const auto& entry : fs::directory_iterator(seeds)) {
    SCOPED_TRACE(entry.path().string());
    last = ReadBytes(entry.path());
    EXPECT_FALSE(ReadCheckpoint(last.data(), last.size()));
  }
  ASSERT_FALSE(last.empty());
  const auto nul = static_cast<std::size_t>(std::find(last.begin(), last.end(), 0) - last.begin());
  std::vector<std::uint8_t> truncated(last.begin(), last.begin() + (nul + last.size()) / 2);
  EXPECT_TRUE(ReadCheckpoint(truncated.data(), truncated.size()));  // scene.bin cut short
  std::vector<std::uint8_t> not_json = last;
  not_json[0] = '#';
  EXPECT_TRUE(ReadCheckpoint(not_json.data(), not_json.size()));
  std::error_code ec;
  fs::remove_all(ScratchFolder(), ec);
}

}  // namespace
}  // namespace pebbledem::fuzz
