// The inputs of the fuzz targets' findings (fuzz/regressions/TARGET/), each read again by the
// reader that failed on it (fuzz/readers.h), in the time of a fast test: each now either reads
// or is refused with a pebbledem::Error (the one line `main` prints); any other exception fails
// the test, an abort or a hang (the test's timeout) fails it too. Before their fixes:
// number-overflow.json escaped as nlohmann's out_of_range (a message naming no file),
// ply-header-without-end.ply and ply-capitalised-header.ply hung `import` inside assimp,
// ply-face-index-out-of-range.ply and ply-face-list-malformed.ply aborted it (assimp's asserts).
// Those whose whole fix is a refusal are expected refused (`must_refuse`).
#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "../../fuzz/readers.h"

namespace pebbledem::fuzz {
namespace {
namespace fs = std::filesystem;

// Every kept input of `target`, sorted; the test fails if there are none (a folder moved).
std::vector<fs::path> KeptInputs(const std::string& target) {
  const fs::path folder = fs::path(PEBBLEDEM_SOURCE_DIR) / "fuzz" / "regressions" / target;
  std::vector<fs::path> files;
  if (fs::is_directory(folder)) {
    for (const auto& entry : fs::directory_iterator(folder)) files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

// Reads every kept input of `target`; those named in `must_refuse` must be refused.
template <typename Reader>
void ReadEveryKeptInput(const std::string& target,
                        Reader read,
                        const std::vector<std::string>& must_refuse) {
  const std::vector<fs::path> inputs = KeptInputs(target);
  ASSERT_FALSE(inputs.empty()) << "no kept inputs under fuzz/regressions/" << target;
  for (const fs::path& input : inputs) {
    SCOPED_TRACE(input.string());
    const std::vector<std::uint8_t> bytes = ReadBytes(input);
    const bool refused = read(bytes.data(), bytes.size());
    const std::string name = input.filename().string();
    if (std::find(must_refuse.begin(), must_refuse.end(), name) != must_refuse.end()) {
      EXPECT_TRUE(refused);
    }
  }
  std::error_code ec;
  fs::remove_all(ScratchFolder(), ec);
}

// The contours target's fixture is a good pebble folder (its seeds are inputs that read), and
// each of its files replaced by nothing, or by another's, is refused.
TEST(FuzzRegressions, TheContoursFixtureReadsAndEachFileBrokenIsRefused) {
  EXPECT_FALSE(ReadContoursFiles(nullptr, 0));
  const fs::path seeds = ScratchFolder() / "seeds";
  ASSERT_EQ(WriteContoursSeeds(seeds), 5);
  for (int k = 0; k < 5; ++k) {
    SCOPED_TRACE(k);
    const std::vector<std::uint8_t> seed = ReadBytes(seeds / fmt::format("{}-fixture", k));
    EXPECT_FALSE(ReadContoursFiles(seed.data(), seed.size()));
    const std::uint8_t empty[] = {static_cast<std::uint8_t>(k)};
    EXPECT_TRUE(ReadContoursFiles(empty, 1));
  }
  std::error_code ec;
  fs::remove_all(ScratchFolder(), ec);
}

TEST(FuzzRegressions, EveryKeptClumpJsonIsReadOrAClearError) {
  ReadEveryKeptInput("fuzz_clump_json", ReadClumpJson, {"number-overflow.json"});
}

TEST(FuzzRegressions, EveryKeptMeshIsReadOrAClearErrorNeverAHangOrAnAbort) {
  ReadEveryKeptInput("fuzz_mesh",
                     ReadMeshFile,
                     {"ply-header-without-end.ply",
                      "ply-capitalised-header.ply",
                      "ply-list-property-malformed.ply",
                      "ply-face-index-out-of-range.ply"});
}

// png-signature-half-dicom-inside.png (behind the target's name byte) began "\x89PNG" and
// ended with IEND, as the reader checked, but not with the rest of the PNG signature, and held
// "DICM" at byte 128: OpenCV gave it to its DICOM reader (GDCM), which asked for 3.9 GB (the fuzz
// run's out-of-memory), past the pixel limit, which reads PNG and JPEG headers only. The whole
// signature is now checked, and a photograph whose header gives no size is refused.
TEST(FuzzRegressions, EveryKeptPhotographIsRefusedBeforeItsDecoderAllocates) {
  ReadEveryKeptInput("fuzz_photograph", ReadPhotograph, {"png-signature-half-dicom-inside.png"});
}

// Restart files (the input of CheckpointBed()'s run, so they pass its fingerprints):
// driver-field-missing, a driver.json without target_volume_m3, let nlohmann's out_of_range out
// of the reader, a message naming neither the file nor the run; driver-integer-overflow's
// plate_pebbles of -5.6e104 went through nlohmann's float-to-int cast (undefined: UBSan in the
// ASan suite); scene-not-finite's NaN clump position reached the neighbour grid's cell index
// (the same); contacts-without-force's checkpoint made the force PDF divide 0 by 0 and cast the
// NaN to a bin index (the same; it now ends as an unstable run, a pebbledem::Error).
TEST(FuzzRegressions, EveryKeptCheckpointResumesOrIsAClearError) {
  ReadEveryKeptInput("fuzz_checkpoint",
                     ReadCheckpoint,
                     {"driver-field-missing", "driver-integer-overflow", "scene-not-finite"});
}

}  // namespace
}  // namespace pebbledem::fuzz
