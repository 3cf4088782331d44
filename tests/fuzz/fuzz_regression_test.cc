// The inputs of the fuzz targets' findings (fuzz/regressions/TARGET/), each read again by the
// reader that failed on it (fuzz/readers.h): each is a bad input, so each must now be refused
// with a pebbledem::Error (the one line `main` prints), in the time of a fast test. Before their
// fixes: number-overflow.json escaped as nlohmann's out_of_range (an abort in the fuzz target, a
// message naming no file in `pebbledem`), ply-header-without-end.ply hung `import`.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "../../fuzz/readers.h"

namespace pebbledem::fuzz {
namespace {
namespace fs = std::filesystem;

std::vector<std::uint8_t> Bytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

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

template <typename Reader>
void ExpectEveryKeptInputRefused(const std::string& target, Reader read) {
  const std::vector<fs::path> inputs = KeptInputs(target);
  ASSERT_FALSE(inputs.empty()) << "no kept inputs under fuzz/regressions/" << target;
  for (const fs::path& input : inputs) {
    SCOPED_TRACE(input.string());
    const std::vector<std::uint8_t> bytes = Bytes(input);
    EXPECT_TRUE(read(bytes.data(), bytes.size()));
  }
  std::error_code ec;
  fs::remove_all(ScratchFolder(), ec);
}

TEST(FuzzRegressions, EveryKeptClumpJsonIsAClearError) {
  ExpectEveryKeptInputRefused("fuzz_clump_json", ReadClumpJson);
}

TEST(FuzzRegressions, EveryKeptMeshIsAClearErrorNotAHang) {
  ExpectEveryKeptInputRefused("fuzz_mesh", ReadMeshFile);
}

}  // namespace
}  // namespace pebbledem::fuzz
