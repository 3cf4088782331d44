#include "pebbledem/solver/compression_config.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <numbers>
#include <string>
#include <type_traits>
#include <vector>

#include <gtest/gtest.h>

#include "../test_support.h"

#include "pebbledem/clump/clump.h"
#include "pebbledem/core/config.h"
#include "pebbledem/core/error.h"
#include "pebbledem/solver/compression_test.h"
#include "pebbledem/solver/scene.h"
#include "scene_fixtures.h"

namespace pebbledem::solver {
namespace {

using pebbledem::testing::ErrorOf;

// VisitFields lists every field of the options once: sorted by their place in the struct, the
// fields leave no gap a field could sit in (a gap as wide as the next field's alignment, or
// the struct's at its end, holds a field the list left out, which the restart files'
// fingerprints would then ignore), and none overlaps another (none listed twice). Each field's
// role is the one the public check sees: changing a specimen field makes another specimen,
// changing any other field does not.
TEST(CompressionConfig, EveryOptionIsListedOnceWithItsRole) {
  CompressionTestOptions o;
  struct Span {
    std::size_t offset, size, align;
    std::string name;
  };
  std::vector<Span> spans;
  const auto* base = reinterpret_cast<const unsigned char*>(&o);
  VisitFields(o, [&](std::string_view name, auto& field, FieldRole) {
    using T = std::decay_t<decltype(field)>;
    spans.push_back(
        {static_cast<std::size_t>(reinterpret_cast<const unsigned char*>(&field) - base),
         sizeof(T),
         alignof(T),
         std::string(name)});
  });
  std::sort(
      spans.begin(), spans.end(), [](const Span& a, const Span& b) { return a.offset < b.offset; });
  ASSERT_FALSE(spans.empty());
  EXPECT_EQ(spans.front().offset, 0u) << "a field before " << spans.front().name;
  for (std::size_t i = 1; i < spans.size(); ++i) {
    const std::size_t end = spans[i - 1].offset + spans[i - 1].size;
    EXPECT_GE(spans[i].offset, end) << spans[i].name << " overlaps " << spans[i - 1].name;
    EXPECT_LT(spans[i].offset - end, spans[i].align)
        << "a field between " << spans[i - 1].name << " and " << spans[i].name
        << " is not in VisitFields";
  }
  EXPECT_LT(sizeof(CompressionTestOptions) - (spans.back().offset + spans.back().size),
            alignof(CompressionTestOptions))
      << "a field after " << spans.back().name << " is not in VisitFields";

  for (std::size_t k = 0; k < spans.size(); ++k) {
    CompressionTestOptions changed;
    std::size_t i = 0;
    FieldRole role = FieldRole::kFree;
    std::string name;
    VisitFields(changed, [&](std::string_view n, auto& field, FieldRole r) {
      using T = std::decay_t<decltype(field)>;
      if (i++ != k) return;
      role = r;
      name = n;
      if constexpr (std::is_enum_v<T>) {
        field = static_cast<T>(static_cast<int>(field) + 1);
      } else if constexpr (std::is_same_v<T, bool>) {
        field = !field;
      } else if constexpr (std::is_arithmetic_v<T>) {
        field = static_cast<T>(field + 1);
      } else if constexpr (std::is_same_v<T, std::filesystem::path>) {
        field /= "other";
      } else {
        field.push_back(1.0);
      }
    });
    EXPECT_EQ(CompressionTest::SameSpecimen(CompressionTestOptions{}, changed),
              role != FieldRole::kSpecimen)
        << name;
  }
}

TEST(CompressionConfig, DefaultsAreThePapersValues) {
  auto c = ConfigReader::FromString("library = \"lib\"\n", "run.toml");
  const CompressionTestOptions o = LoadCompressionTestOptions(c);
  // reference/paper.md, section 2.2.
  EXPECT_DOUBLE_EQ(o.container_length_m, 0.343);
  EXPECT_DOUBLE_EQ(o.container_width_m, 0.236);
  EXPECT_DOUBLE_EQ(o.container_height_m, 0.164);
  EXPECT_DOUBLE_EQ(o.layer_thickness_m, 0.0885);
  EXPECT_DOUBLE_EQ(o.plate_length_m, 0.1);
  EXPECT_DOUBLE_EQ(o.plate_thickness_m, 0.01);
  EXPECT_DOUBLE_EQ(o.plate_speed_mm_per_min, 200.0);
  EXPECT_DOUBLE_EQ(o.kn_N_per_m, 4.8e6);
  EXPECT_DOUBLE_EQ(o.ks_N_per_m, 2.4e7);
  EXPECT_DOUBLE_EQ(o.friction, 0.37);
  EXPECT_DOUBLE_EQ(o.local_damping, 0.7);
  EXPECT_DOUBLE_EQ(o.density_kg_m3, 2777.0);
  // 5 mm of penetration into the 88.5 mm layer.
  EXPECT_NEAR(o.final_strain_percent, 100.0 * 5.0 / 88.5, 0.005);
  EXPECT_EQ(o.library, std::filesystem::path("lib"));
}

// Every configuration shipped in samples/ loads (a README command runs it), and bearing.toml is
// at the apparatus's scale it claims for the sample pebbles: the layer 5 and the plate 6 mean
// volume-equivalent diameters (the run's scale warning, from the library's own volumes).
TEST(CompressionConfig, TheShippedConfigurationsLoadAndBearingIsAtTheApparatusScale) {
  namespace fs = std::filesystem;
  int loaded = 0;
  for (const auto& entry : fs::directory_iterator(PEBBLEDEM_SAMPLES_DIR)) {
    if (entry.path().extension() != ".toml") continue;
    auto c = ConfigReader::FromFile(entry.path());
    EXPECT_NO_THROW(LoadCompressionTestOptions(c)) << entry.path();
    ++loaded;
  }
  EXPECT_GE(loaded, 3);  // demo, paper, bearing
  auto c = ConfigReader::FromFile(fs::path(PEBBLEDEM_SAMPLES_DIR) / "bearing.toml");
  const CompressionTestOptions o = LoadCompressionTestOptions(c);
  const fs::path folder =
      o.library.is_absolute() ? o.library : fs::path(PEBBLEDEM_SAMPLES_DIR) / o.library;
  const clump::Library lib = clump::ReadLibrary(folder);
  ASSERT_EQ(lib.clumps.size(), 12u);
  double d = 0.0;  // the uniform draw's mean diameter
  for (const auto& t : lib.clumps) d += std::cbrt(6.0 * t.volume_m3 / M_PI) / 12.0;
  d *= o.size_ratio;
  EXPECT_GE(o.layer_thickness_m / d, 5.0);
  EXPECT_LT(o.layer_thickness_m / d, 5.2);
  EXPECT_GE(std::min(o.plate_length_m, o.plate_width_m) / d, 6.0);
  EXPECT_LT(std::min(o.plate_length_m, o.plate_width_m) / d, 6.2);
}

TEST(CompressionConfig, NegativeStiffnessNamesFileAndKey) {
  auto c = ConfigReader::FromString("library = \"lib\"\n[material]\nkn_N_per_m = -1\n", "run.toml");
  EXPECT_EQ(ErrorOf([&] { LoadCompressionTestOptions(c); }),
            "run.toml: material.kn_N_per_m = -1: expected a number > 0");
}

TEST(CompressionConfig, InconsistentGeometryIsRejected) {
  auto c = ConfigReader::FromString("library = \"lib\"\n[plate]\nwidth_m = 0.3\n", "run.toml");
  EXPECT_EQ(ErrorOf([&] { LoadCompressionTestOptions(c); }),
            "run.toml: plate.width_m = 0.3: expected < container.width_m = 0.236");
  auto d =
      ConfigReader::FromString("library = \"lib\"\n[material]\nlocal_damping = 1.0\n", "run.toml");
  EXPECT_EQ(ErrorOf([&] { LoadCompressionTestOptions(d); }),
            "run.toml: material.local_damping = 1.0: expected a number in [0, 1)");
}

TEST(CompressionConfig, DepositionFrictionFollowsTheTestsUnlessGivenAndWallFrictionStaysPut) {
  // Not given: the specimen is made with the test's friction (the paper's one friction).
  auto a = ConfigReader::FromString(
      "library = \"lib\"\n[material]\nfriction = 0.5\nwall_friction = 0.2\n", "run.toml");
  const CompressionTestOptions oa = LoadCompressionTestOptions(a);
  EXPECT_DOUBLE_EQ(oa.deposition_friction, 0.5);
  EXPECT_DOUBLE_EQ(oa.deposition_wall_friction, 0.2);
  // Given: both pebble-pebble and pebble-wall take it while the specimen is made.
  auto b = ConfigReader::FromString(
      "library = \"lib\"\n[material]\nfriction = 0.5\n[deposition]\nfriction = 0.3\n", "run.toml");
  const CompressionTestOptions ob = LoadCompressionTestOptions(b);
  EXPECT_DOUBLE_EQ(ob.deposition_friction, 0.3);
  EXPECT_DOUBLE_EQ(ob.deposition_wall_friction, 0.3);
  EXPECT_DOUBLE_EQ(ob.friction, 0.5);
  // The apparatus's friction is its own: calibrating the pebbles' leaves it at its default.
  EXPECT_DOUBLE_EQ(ob.wall_friction, CompressionTestOptions{}.wall_friction);
  EXPECT_DOUBLE_EQ(ob.wall_friction, 0.37);
}

TEST(CompressionConfig, LevellingIsTheLidUnlessAnotherIsNamed) {
  auto a = ConfigReader::FromString("library = \"lib\"\n", "run.toml");
  EXPECT_EQ(LoadCompressionTestOptions(a).levelling, Levelling::kLid);
  auto b = ConfigReader::FromString("library = \"lib\"\n[specimen]\nlevelling = \"centroid\"\n",
                                    "run.toml");
  EXPECT_EQ(LoadCompressionTestOptions(b).levelling, Levelling::kCentroid);
  auto c =
      ConfigReader::FromString("library = \"lib\"\n[specimen]\nlevelling = \"rake\"\n", "run.toml");
  const std::string message = ErrorOf([&] { LoadCompressionTestOptions(c); });
  EXPECT_NE(message.find("specimen.levelling"), std::string::npos) << message;
  EXPECT_NE(message.find("lid"), std::string::npos) << message;
}

TEST(CompressionConfig, ATargetPorosityIsOffUnlessGivenAndNeedsTheLid) {
  auto a = ConfigReader::FromString("library = \"lib\"\n", "run.toml");
  EXPECT_EQ(LoadCompressionTestOptions(a).target_porosity, 0.0);
  auto b = ConfigReader::FromString("library = \"lib\"\n[specimen]\ntarget_porosity = 0.45\n",
                                    "run.toml");
  EXPECT_DOUBLE_EQ(LoadCompressionTestOptions(b).target_porosity, 0.45);
  // A porosity written as a percentage, or beyond any random packing of grains.
  auto c = ConfigReader::FromString("library = \"lib\"\n[specimen]\ntarget_porosity = 0.1\n",
                                    "run.toml");
  EXPECT_EQ(ErrorOf([&] { LoadCompressionTestOptions(c); }),
            "run.toml: specimen.target_porosity = 0.1: expected 0 (off) or a porosity in [0.2, "
            "0.8]");
  auto d =
      ConfigReader::FromString("library = \"lib\"\n[specimen]\ntarget_porosity = 40\n", "run.toml");
  EXPECT_NE(ErrorOf([&] { LoadCompressionTestOptions(d); }).find("specimen.target_porosity = 40"),
            std::string::npos);
  // The lid presses the rained mass into the layer: a strike-off would change the mass.
  auto e = ConfigReader::FromString(
      "library = \"lib\"\n[specimen]\ntarget_porosity = 0.45\nlevelling = \"top\"\n", "run.toml");
  const std::string message = ErrorOf([&] { LoadCompressionTestOptions(e); });
  EXPECT_NE(message.find("run.toml: specimen.levelling = top: expected \"lid\""), std::string::npos)
      << message;
}

TEST(CompressionConfig, UnknownKeyIsRejected) {
  auto c = ConfigReader::FromString("library = \"lib\"\n[material]\nfirction = 0.3\n", "run.toml");
  EXPECT_EQ(ErrorOf([&] { LoadCompressionTestOptions(c); }),
            "run.toml: material.firction: unknown key: did you mean material.friction? (the "
            "README lists every key)");
}

// The run's estimate before it starts: its time step is the one the scene computes for the same
// pebbles (Scene::CriticalTimeStep over one clump of each template, at size_ratio, on the
// stiffest spring, times the fraction); the compression's steps are the plate's travel over
// speed and step; the pebbles are the layer's bulk over the mean pebble. Beyond the limits it
// says why, naming the keys.
TEST(RunEstimate, TheTimeStepIsTheScenesAndTheStepsThePlatesTravel) {
  clump::Library lib;
  lib.folder = "in-memory";
  lib.clumps.push_back(clump::MakeSingleSphere("ball", 0.005));
  clump::ClumpTemplate d = Dumbbell(0.004);
  d.id = "dumbbell";
  lib.clumps.push_back(d);
  CompressionTestOptions o;
  o.size_ratio = 1.3;
  o.kn_N_per_m = 4.8e5;
  o.ks_N_per_m = 2.4e6;
  const RunEstimate e = EstimateRun(o, lib);
  SceneOptions so;
  so.density_kg_m3 = o.density_kg_m3;
  so.contact.kn_N_per_m = o.kn_N_per_m;
  so.contact.ks_N_per_m = o.ks_N_per_m;
  Scene scene(so);
  for (std::size_t t = 0; t < lib.clumps.size(); ++t) {
    scene.AddTemplate(lib.clumps[t]);
    scene.AddClump({.template_index = static_cast<int>(t),
                    .position = {0.1 * static_cast<double>(t), 0, 0},
                    .scale = o.size_ratio});
  }
  EXPECT_NEAR(
      e.time_step_s, o.time_step_fraction * scene.CriticalTimeStep(), 1e-12 * e.time_step_s);
  const double travel = 0.01 * o.final_strain_percent * o.layer_thickness_m;
  EXPECT_NEAR(e.compression_steps,
              travel / (o.plate_speed_mm_per_min / 60000.0) / e.time_step_s,
              1e-9 * e.compression_steps);
  const double mean_volume =
      0.5 * (lib.clumps[0].volume_m3 + lib.clumps[1].volume_m3) * std::pow(1.3, 3);
  EXPECT_NEAR(e.pebbles,
              o.deposition_overfill * o.container_length_m * o.container_width_m *
                  o.layer_thickness_m * (1.0 - o.deposition_porosity_guess) / mean_volume,
              1e-9 * e.pebbles);
  EXPECT_NEAR(e.spheres, 1.5 * e.pebbles, 1e-9 * e.spheres);  // 1 and 2 spheres
  // A target porosity rains exactly the pebbles of that porosity over the layer.
  CompressionTestOptions target = o;
  target.target_porosity = 0.45;
  EXPECT_NEAR(
      EstimateRun(target, lib).pebbles,
      o.container_length_m * o.container_width_m * o.layer_thickness_m * (1.0 - 0.45) / mean_volume,
      1e-9 * e.pebbles);
  EXPECT_EQ(EstimateBeyondLimits(e), "");
  o.kn_N_per_m = 1e15;
  EXPECT_NE(EstimateBeyondLimits(EstimateRun(o, lib)).find("material.kn_N_per_m"),
            std::string::npos);
  o.kn_N_per_m = 4.8e5;
  o.container_length_m = 20.0;
  o.container_width_m = 15.0;
  EXPECT_NE(EstimateBeyondLimits(EstimateRun(o, lib)).find("container."), std::string::npos);
  EXPECT_EQ(EstimateBeyondLimits(EstimateRun(o, lib)).find("wrong unit"), std::string::npos);
  // The mean pebble's volume-equivalent diameter (closed form); a library a thousand times too
  // small (a metre mesh read as millimetres) is refused naming the unit.
  EXPECT_NEAR(e.mean_diameter_m, std::cbrt(6.0 * mean_volume / std::numbers::pi), 1e-12);
  o.container_length_m = 0.343;
  o.container_width_m = 0.236;
  o.size_ratio = 1e-3;
  const std::string tiny = EstimateBeyondLimits(EstimateRun(o, lib));
  EXPECT_NE(tiny.find("outside 1 mm to 1 m: was the library imported in the wrong unit"),
            std::string::npos)
      << tiny;
}

}  // namespace
}  // namespace pebbledem::solver
