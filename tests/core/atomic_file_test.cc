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

// Many files staged beside their folder: none is there until Commit(), an error on the way leaves
// the folder as it was, and the staging folder never stays.
TEST(StagedFolder, AnUncommittedFolderLeavesTheTargetAsItWas) {
  TempDir dir;
  const auto target = dir / "meshes";
  testing::WriteFile(target / "a.stl", "earlier a");
  std::filesystem::path staging;
  EXPECT_THROW(
      {
        StagedFolder staged(target);
        staging = staged.path();
        EXPECT_EQ(staging.parent_path(), dir.path());
        EXPECT_EQ(staging.filename().string(), ".meshes.partial");
        testing::WriteFile(staged.path() / "a.stl", "new a");
        testing::WriteFile(staged.path() / "b.stl", "new b");
        throw Error("a bad bed file, half-way");
      },
      Error);
  EXPECT_EQ(ListDir(target), std::vector<std::string>{"a.stl"});
  EXPECT_EQ(ReadFile(target / "a.stl"), "earlier a");
  EXPECT_FALSE(std::filesystem::exists(staging));
}

TEST(StagedFolder, MergeReplacesNamesakesAndKeepsTheOtherFiles) {
  TempDir dir;
  const auto target = dir / "run";
  testing::WriteFile(target / "pressure_strain.csv", "mine");
  testing::WriteFile(target / "figures" / "report" / "old.svg", "old");
  {
    StagedFolder staged(target);
    testing::WriteFile(staged.path() / "report.html", "page");
    testing::WriteFile(staged.path() / "figures" / "report" / "old.svg", "redrawn");
    testing::WriteFile(staged.path() / "figures" / "report" / "new.svg", "new");
    EXPECT_EQ(staged.FinalPathOf(staged.path() / "figures" / "report" / "new.svg"),
              target / "figures" / "report" / "new.svg");
    EXPECT_FALSE(std::filesystem::exists(target / "report.html"));  // not before Commit
    staged.Commit(StagedFolder::Mode::kMerge);
  }
  EXPECT_EQ(ReadFile(target / "pressure_strain.csv"), "mine");
  EXPECT_EQ(ReadFile(target / "report.html"), "page");
  EXPECT_EQ(ReadFile(target / "figures" / "report" / "old.svg"), "redrawn");
  EXPECT_EQ(ReadFile(target / "figures" / "report" / "new.svg"), "new");
  EXPECT_EQ(ListDir(dir.path()), std::vector<std::string>{"run"});
}

TEST(StagedFolder, ReplaceLeavesOnlyTheNewFilesAndAFolderIsNeverOverwrittenByAFile) {
  TempDir dir;
  const auto target = dir / "pebble-01";
  testing::WriteFile(target / "stale.csv", "stale");
  {
    StagedFolder staged(target);
    testing::WriteFile(staged.path() / "contours.json", "{}");
    staged.Commit(StagedFolder::Mode::kReplace);
  }
  EXPECT_EQ(ListDir(target), std::vector<std::string>{"contours.json"});
  EXPECT_EQ(ListDir(dir.path()), std::vector<std::string>{"pebble-01"});
  // A staged file whose name is a folder there: refused naming it, and no file moved.
  std::filesystem::create_directories(target / "summary.csv");
  StagedFolder staged(target);
  testing::WriteFile(staged.path() / "a.csv", "a");
  testing::WriteFile(staged.path() / "summary.csv", "s");
  try {
    staged.Commit(StagedFolder::Mode::kMerge);
    ADD_FAILURE() << "a file was renamed over a folder";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("summary.csv: is a folder"), std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(target / "a.csv"));
}

}  // namespace
}  // namespace pebbledem
