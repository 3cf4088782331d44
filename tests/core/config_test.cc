#include "pebbledem/core/config.h"

#include <vector>

#include <gtest/gtest.h>

#include "../test_support.h"
#include "pebbledem/core/error.h"

namespace pebbledem {
namespace {

using pebbledem::testing::ErrorOf;

TEST(ConfigReader, ReadsTypedValuesAndFillsDefaults) {
  auto c = ConfigReader::FromString(
      "seed = 7\n[material]\nkn_N_per_m = 4.8e6\nfriction = 0.37\n[plate]\nspeed_mm_per_min = "
      "200\n",
      "run.toml");
  EXPECT_EQ(c.Integer("seed", 1), 7);
  EXPECT_DOUBLE_EQ(c.Number("material.kn_N_per_m", 1.0, Range::Positive()), 4.8e6);
  EXPECT_DOUBLE_EQ(c.Number("material.friction", 0.5), 0.37);
  // An integer in the file is accepted where a number is expected.
  EXPECT_DOUBLE_EQ(c.Number("plate.speed_mm_per_min", 1.0), 200.0);
  EXPECT_DOUBLE_EQ(c.Number("material.density_kg_m3", 2777.0), 2777.0);
  EXPECT_EQ(c.String("specimen.draw", "uniform", {"uniform"}), "uniform");
  EXPECT_TRUE(c.Boolean("output.vtk", true));
  EXPECT_NO_THROW(c.RejectUnknownKeys());
}

TEST(ConfigReader, OutOfRangeValueNamesFileKeyValueAndBound) {
  auto c = ConfigReader::FromString("[material]\nkn_N_per_m = -4.8e6\n", "run.toml");
  EXPECT_EQ(ErrorOf([&] { c.Number("material.kn_N_per_m", 1.0, Range::Positive()); }),
            "run.toml: material.kn_N_per_m = -4800000.0: expected a number > 0");
  // Shortest round trip, not the 17 digits toml++ prints by default (-0.29999999999999999).
  auto f =
      ConfigReader::FromString("[material]\nfriction = -0.3\nkn_N_per_m = 1.5e-320\n", "f.toml");
  EXPECT_EQ(ErrorOf([&] { f.Number("material.friction", 0.3, Range::AtLeast(0.0)); }),
            "f.toml: material.friction = -0.3: expected a number >= 0");
  EXPECT_EQ(ErrorOf([&] { f.Number("material.kn_N_per_m", 1.0, Range::AtLeast(1.0)); }),
            "f.toml: material.kn_N_per_m = 1.5e-320: expected a number >= 1");
}

TEST(ConfigReader, WrongTypeNamesExpectedType) {
  auto c = ConfigReader::FromString("friction = \"high\"\nflag = 1\nn = 2.5\n", "f.toml");
  EXPECT_EQ(ErrorOf([&] { c.Number("friction", 0.3, Range::Closed(0, 1)); }),
            "f.toml: friction = 'high': expected a number in [0, 1]");
  EXPECT_EQ(ErrorOf([&] { c.Boolean("flag", false); }), "f.toml: flag = 1: expected true or false");
  EXPECT_EQ(ErrorOf([&] { c.Integer("n", 1, 0, 10); }),
            "f.toml: n = 2.5: expected an integer in [0, 10]");
}

TEST(ConfigReader, ChoicesAreListedInTheMessage) {
  auto c = ConfigReader::FromString("draw = \"gaussian\"\n", "f.toml");
  EXPECT_EQ(ErrorOf([&] {
              c.String("draw", "uniform", {"uniform", "table"});
            }),
            "f.toml: draw = 'gaussian': expected one of \"uniform\", \"table\"");
}

TEST(ConfigReader, MissingRequiredKeyIsNamed) {
  auto c = ConfigReader::FromString("", "f.toml");
  EXPECT_EQ(ErrorOf([&] { c.RequiredPath("library"); }),
            "f.toml: library: missing: expected a path");
}

TEST(ConfigReader, MissingFileIsNamed) {
  EXPECT_EQ(ErrorOf([] { ConfigReader::FromFile("/nonexistent/run.toml"); }),
            "/nonexistent/run.toml: no such file (expected a TOML file)");
}

TEST(ConfigReader, SyntaxErrorGivesLine) {
  const std::string msg =
      ErrorOf([] { ConfigReader::FromString("a = 1\nb = = 2\n", "broken.toml"); });
  EXPECT_NE(msg.find("broken.toml: line 2"), std::string::npos) << msg;
}

TEST(ConfigReader, UnknownKeyIsRejected) {
  // The message for `toml` after the program has read the keys `read`, in that order.
  const auto message = [](const char* toml, const char* file, std::vector<const char*> read) {
    auto c = ConfigReader::FromString(toml, file);
    for (const char* key : read) c.Number(key, 0.37);
    return ErrorOf([&] { c.RejectUnknownKeys(); });
  };
  EXPECT_EQ(message("[material]\nfriction = 0.3\nfricton = 0.4\n", "f.toml", {"material.friction"}),
            "f.toml: material.fricton: unknown key: did you mean material.friction? (the README "
            "lists every key)");
  // A known name in the wrong table is pointed to its table; a key near none gets no guess.
  EXPECT_EQ(
      message(
          "[plate]\nfriction = 0.3\n", "t.toml", {"material.friction", "plate.speed_mm_per_min"}),
      "t.toml: plate.friction: unknown key: did you mean material.friction? (the README "
      "lists every key)");
  // A misspelt table: the one-letter typo of the whole key is nearer than the same name in
  // another table (deposition.friction is read first).
  EXPECT_EQ(
      message(
          "[materal]\nfriction = 0.3\n", "m.toml", {"deposition.friction", "material.friction"}),
      "m.toml: materal.friction: unknown key: did you mean material.friction? (the README "
      "lists every key)");
  EXPECT_EQ(message("colour = 1\n", "c.toml", {"material.friction"}),
            "c.toml: colour: unknown key: check the spelling against the README");
}

TEST(ConfigReader, EffectiveTomlRoundTripsEveryValueRead) {
  auto c = ConfigReader::FromString("[material]\nfriction = 0.3\n", "f.toml");
  c.Number("material.friction", 0.37);
  c.Number("material.kn_N_per_m", 4.8e6);
  c.Integer("seed", 11);
  c.NumberList("study.ratios", {1.0, 1.1, 1.3, 1.5});
  c.String("specimen.draw", "uniform");
  auto again = ConfigReader::FromString(c.EffectiveToml(), "effective.toml");
  EXPECT_DOUBLE_EQ(again.Number("material.friction", 0.0), 0.3);
  EXPECT_DOUBLE_EQ(again.Number("material.kn_N_per_m", 0.0), 4.8e6);
  EXPECT_EQ(again.Integer("seed", 0), 11);
  EXPECT_EQ(again.NumberList("study.ratios", {}), (std::vector<double>{1.0, 1.1, 1.3, 1.5}));
  EXPECT_EQ(again.String("specimen.draw", ""), "uniform");
  EXPECT_NO_THROW(again.RejectUnknownKeys());
}

// A read path is written absolute (the run's config.toml names what it used wherever it is
// read from); one set for the folder the text is saved in is written as set, and that text,
// saved there, reads back to the same folder.
TEST(ConfigReader, AnEffectivePathSetRelativeReadsBackFromWhereItIsSaved) {
  testing::TempDir dir;
  testing::WriteFile(dir / "cfg" / "run.toml", "library = \"../lib\"\n");
  auto c = ConfigReader::FromFile(dir / "cfg" / "run.toml");
  EXPECT_EQ(c.RequiredPath("library"), dir / "lib");
  EXPECT_NE(c.EffectiveToml().find((dir / "lib").string()), std::string::npos);
  c.SetEffective("library", ".");
  testing::WriteFile(dir / "lib" / "demo.toml", c.EffectiveToml());
  auto saved = ConfigReader::FromFile(dir / "lib" / "demo.toml");
  EXPECT_EQ(saved.RequiredPath("library"), dir / "lib");
}

TEST(ConfigReader, RelativePathsResolveAgainstTheFilesFolder) {
  testing::TempDir dir;
  testing::WriteFile(dir / "cfg" / "run.toml", "library = \"../lib\"\n");
  auto c = ConfigReader::FromFile(dir / "cfg" / "run.toml");
  EXPECT_EQ(c.RequiredPath("library"), dir / "lib");
}

TEST(Range, DescribesItsBounds) {
  EXPECT_EQ(Range::Positive().Describe(), "a number > 0");
  EXPECT_EQ(Range::HalfOpen(0, 1).Describe(), "a number in [0, 1)");
  EXPECT_FALSE(Range::HalfOpen(0, 1).Contains(1.0));
  EXPECT_TRUE(Range::HalfOpen(0, 1).Contains(0.0));
  EXPECT_FALSE(Range::Any().Contains(std::numeric_limits<double>::quiet_NaN()));
}

TEST(ConfigReader, OverrideReplacesAddsAndNamesTheChangeInMessages) {
  auto c = ConfigReader::FromString("seed = 1\n[material]\nfriction = 0.37\n", "base.toml");
  c.Override("material.friction", "0.5");
  c.Override("specimen.size_ratio", "1.3");      // a table that was not in the file
  c.Override("specimen.levelling", "centroid");  // not a TOML value: taken as a string
  c.Override("seed", "9");
  EXPECT_DOUBLE_EQ(c.Number("material.friction", 0.37), 0.5);
  EXPECT_DOUBLE_EQ(c.Number("specimen.size_ratio", 1.0), 1.3);
  EXPECT_EQ(c.String("specimen.levelling", "top"), "centroid");
  EXPECT_EQ(c.Integer("seed", 1), 9);
  c.Override("material.kn_N_per_m", "-1");
  EXPECT_EQ(ErrorOf([&] { c.Number("material.kn_N_per_m", 1.0, Range::Positive()); }),
            "base.toml (with material.friction = 0.5, specimen.size_ratio = 1.3, "
            "specimen.levelling = centroid, seed = 9, material.kn_N_per_m = -1): "
            "material.kn_N_per_m = -1: expected a number > 0");
  EXPECT_NE(ErrorOf([&] { c.Override("seed.value", "1"); }).find("seed is a value"),
            std::string::npos);
}

}  // namespace
}  // namespace pebbledem
