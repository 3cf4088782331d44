#include "pebbledem/core/atomic_file.h"

#include <stdexcept>

#include <gtest/gtest.h>

#include "../test_support.h"
#include "pebbledem/core/error.h"

namespace pebbledem {
namespace {

using testing::ListDir;
using testing::ReadFile;
using testing::TempDir;

TEST(AtomicFile, WritesAndReplacesContent) {
  TempDir dir;
  const auto file = dir / "curve.csv";
  WriteTextAtomically(file, "a,b\n1,2\n");
  EXPECT_EQ(ReadFile(file), "a,b\n1,2\n");
  WriteTextAtomically(file, "a,b\n3,4\n");
  EXPECT_EQ(ReadFile(file), "a,b\n3,4\n");
  EXPECT_EQ(ListDir(dir.path()), std::vector<std::string>{"curve.csv"});
}

TEST(AtomicFile, InterruptedWriteKeepsEarlierFileAndLeavesNoPartialFile) {
  TempDir dir;
  const auto file = dir / "pressure_strain.csv";
  WriteTextAtomically(file, "strain_percent,pressure_kPa\n0,0\n");
  EXPECT_THROW(WriteFileAtomically(file,
                                   [](std::ostream& out) {
                                     out << "strain_percent,pressure_kPa\n";
                                     for (int i = 0; i < 10000; ++i) out << i << ",1.0\n";
                                     throw std::runtime_error("interrupted mid-stream");
                                   }),
               std::runtime_error);
  EXPECT_EQ(ReadFile(file), "strain_percent,pressure_kPa\n0,0\n");
  // Neither the final name nor any temporary file holds the half-written content.
  EXPECT_EQ(ListDir(dir.path()), std::vector<std::string>{"pressure_strain.csv"});
}

TEST(AtomicFile, InterruptedFirstWriteLeavesNothing) {
  TempDir dir;
  const auto file = dir / "sub" / "metadata.json";
  EXPECT_THROW(WriteFileAtomically(file,
                                   [](std::ostream& out) {
                                     out << "{\"half\":";
                                     throw std::runtime_error("boom");
                                   }),
               std::runtime_error);
  EXPECT_FALSE(std::filesystem::exists(file));
  EXPECT_TRUE(ListDir(dir / "sub").empty());
}

TEST(AtomicFile, UncommittedTempFileIsRemovedAndKeepsExtension) {
  TempDir dir;
  std::filesystem::path temp;
  {
    AtomicFile f(dir / "qa_front.png");
    temp = f.temp_path();
    EXPECT_EQ(temp.extension(), ".png");
    EXPECT_EQ(temp.parent_path(), dir.path());
    EXPECT_EQ(temp.filename().string().front(), '.');  // hidden while unfinished
    testing::WriteFile(temp, "partial");
  }
  EXPECT_FALSE(std::filesystem::exists(temp));
  EXPECT_FALSE(std::filesystem::exists(dir / "qa_front.png"));
}

TEST(AtomicFile, CommitWithoutContentIsAnError) {
  TempDir dir;
  AtomicFile f(dir / "mesh.stl");
  try {
    f.Commit();
    FAIL() << "expected pebbledem::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("mesh.stl"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace pebbledem
