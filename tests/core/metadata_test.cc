#include "pebbledem/core/metadata.h"

#include <limits>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../test_support.h"

namespace pebbledem {
namespace {

TEST(RunMetadata, WritesEveryFieldAsJson) {
  testing::TempDir dir;
  RunMetadata m;
  m.command = "simulate";
  m.arguments = {"pebbledem", "simulate", "run.toml"};
  m.seed = 42;
  m.threads = 2;
  m.config_toml = "seed = 42\n";
  m.timings_s = {{"deposition", 1.5}, {"compression", 2.5}};
  m.assumptions = {"plate speed inside the simulation: 0.1 m/s"};
  m.notes = {{"clumps", std::size_t{12}},
             {"porosity", 0.4237},
             {"inertial_number", std::numeric_limits<double>::infinity()},
             {"quasi_static", true},
             {"engine", "liggghts"}};
  WriteRunMetadata(dir / "metadata.json", m);

  const auto j = nlohmann::json::parse(testing::ReadFile(dir / "metadata.json"));
  EXPECT_EQ(j["format_version"], kRunMetadataFormatVersion);
  EXPECT_EQ(j["version"], std::string(Version()));
  EXPECT_EQ(j["git_revision"], std::string(GitRevision()));
  EXPECT_EQ(j["command"], "simulate");
  EXPECT_EQ(j["arguments"].size(), 3u);
  EXPECT_EQ(j["seed"], 42);
  EXPECT_EQ(j["threads"], 2);
  EXPECT_EQ(j["config_toml"], "seed = 42\n");
  EXPECT_DOUBLE_EQ(j["timings_s"]["compression"].get<double>(), 2.5);
  EXPECT_EQ(j["assumptions"][0], "plate speed inside the simulation: 0.1 m/s");
  // Numbers as numbers (format 2; format 1 wrote "12" and "0.4237"), a number that is not
  // finite as null, booleans as booleans.
  EXPECT_TRUE(j["notes"]["clumps"].is_number_integer());
  EXPECT_EQ(j["notes"]["clumps"], 12);
  EXPECT_TRUE(j["notes"]["porosity"].is_number_float());
  EXPECT_DOUBLE_EQ(j["notes"]["porosity"].get<double>(), 0.4237);
  EXPECT_TRUE(j["notes"]["inertial_number"].is_null());
  EXPECT_EQ(j["notes"]["quasi_static"], true);
  EXPECT_EQ(j["notes"]["engine"], "liggghts");
  EXPECT_EQ(kRunMetadataFormatVersion, 2);
  const std::string written = j["written_utc"];
  EXPECT_EQ(written.size(), 20u) << written;  // 2026-12-13T22:09:31Z
  EXPECT_EQ(written.back(), 'Z');
}

TEST(RunMetadata, SeedIsNullForDeterministicRuns) {
  testing::TempDir dir;
  RunMetadata m;
  m.command = "export";
  WriteRunMetadata(dir / "metadata.json", m);
  const auto j = nlohmann::json::parse(testing::ReadFile(dir / "metadata.json"));
  EXPECT_TRUE(j["seed"].is_null());
}

}  // namespace
}  // namespace pebbledem
