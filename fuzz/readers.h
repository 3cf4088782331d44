// Each reader of untrusted input as a fuzz target calls it, on the input's bytes: the fuzz
// targets (fuzz_*.cc) and the regression test of their findings (tests/fuzz/) share these.
// Each returns true where the reader refused the input with a pebbledem::Error.
#pragma once

#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <set>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "../tests/solver/scene_fixtures.h"  // the solver tests' exact dumbbell
#include "fuzz_support.h"
#include "pebbledem/clump/clump.h"
#include "pebbledem/core/config.h"
#include "pebbledem/geometry/mesh_io.h"
#include "pebbledem/solver/compression_config.h"
#include "pebbledem/solver/compression_test.h"
#include "pebbledem/study/curve.h"
#include "pebbledem/vision/contour.h"
#include "pebbledem/vision/contour_read.h"
#include "pebbledem/vision/photo_set.h"

namespace pebbledem::fuzz {

// The compression test's configuration: TOML parsing (toml++), every key's type and range, the
// consistency checks between keys.
inline bool ReadConfigToml(const std::uint8_t* data, std::size_t size) {
  return RefusedWithError([&] {
    ConfigReader config = ConfigReader::FromString(AsText(data, size), "fuzz.toml");
    solver::LoadCompressionTestOptions(config);
  });
}

// A photo set's pebble.toml: id, views, scale, dimensions. The photographs it names are not
// there, which LoadPhotoSet reports as an Error like any other mistake.
inline bool ReadPebbleToml(const std::uint8_t* data, std::size_t size) {
  std::filesystem::create_directories(ScratchFolder() / "set");
  WriteInput(data, size, "set/pebble.toml");
  return RefusedWithError([&] { vision::LoadPhotoSet(ScratchFolder() / "set"); });
}

// A clump JSON and, the same bytes as an index, a library.json (listing, perhaps, the clump
// just written): every field's type and range, the inertia's contract, the listed paths kept
// inside the folder. True where either refused it.
inline bool ReadClumpJson(const std::uint8_t* data, std::size_t size) {
  const std::filesystem::path clump = WriteInput(data, size, "clump.json");
  const bool clump_refused = RefusedWithError([&] { clump::ReadClump(clump); });
  WriteInput(data, size, "library.json");
  const bool library_refused = RefusedWithError([&] { clump::ReadLibrary(ScratchFolder()); });
  return clump_refused || library_refused;
}

// A mesh file as `import` reads it (assimp, then the project's own checks). The first byte
// picks the format (STL, OBJ, PLY), the rest is the file.
inline bool ReadMeshFile(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return true;
  static const char* const kNames[] = {"mesh.stl", "mesh.obj", "mesh.ply"};
  const std::filesystem::path file = WriteInput(data + 1, size - 1, kNames[data[0] % 3]);
  return RefusedWithError([&] { geometry::ReadMesh(file, 200000); });
}

// A run folder's pressure_strain.csv as `report`, `calibrate` and `study` read it (the numeric
// CSV reader every run-folder table goes through), and the same bytes as a laboratory reference
// curve (LoadReference: strain, pressure).
inline bool ReadRunCsv(const std::uint8_t* data, std::size_t size) {
  std::filesystem::create_directories(ScratchFolder() / "run");
  const std::filesystem::path file = WriteInput(data, size, "run/pressure_strain.csv");
  const bool curve_refused =
      RefusedWithError([&] { study::ReadPressureStrain(file.parent_path()); });
  const bool reference_refused = RefusedWithError([&] { study::LoadReference(file.string()); });
  return curve_refused || reference_refused;
}

// A photograph through the vision stage's decoding and edge stage (one view, at a fixed scale):
// the first byte picks the name (PNG, JPEG), the rest is the file. Small images only (a few
// hundred pixels across): the resource limits are checked before decoding.
inline bool ReadPhotograph(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return true;
  static const char* const kNames[] = {"view.png", "view.jpg"};
  const std::filesystem::path file = WriteInput(data + 1, size - 1, kNames[data[0] % 2]);
  vision::ContourOptions options;
  options.max_megapixels = 0.5;
  return RefusedWithError(
      [&] { vision::ExtractViewContour(file, vision::View::kFront, 0.1, options); });
}

// --- a pebble's contours, read back (`process CONTOURS`) ---

// A good pebble folder's files, as WriteContours writes them: a 40 x 30 x 20 mm ellipsoid at
// 0.1 mm per pixel (front 40 x 20, left 30 x 20, top 40 x 30), curves of 11 samples, outlines of
// 16 points: the fixture the input replaces one file of. View k: 0 front, 1 left, 2 top.
struct FixtureView {
  const char* name;
  double length_px, height_px;
};
inline constexpr FixtureView kFixtureViews[] = {
    {"front", 400, 200}, {"left", 300, 200}, {"top", 400, 300}};

inline std::string ContoursJsonFixture() {
  std::string views;
  for (const FixtureView& v : kFixtureViews) {
    views += fmt::format(
        R"({}"{}": {{"image": "/nowhere/{}.png", "mm_per_pixel": 0.1, "mm_per_unit": {},
        "length_mm": {}, "height_mm": {}, "silhouette_area_mm2": 600, "length_px": {},
        "height_px": {}, "silhouette_area_px": 60000, "rotation_deg": 0,
        "chord_px": [[100, 300], [{}, 300]], "segmentation": "log", "colour_agreement": null,
        "bridged_gap_px": 0, "sigma_px": 1.6, "log_noise_spread": 2.0,
        "curves": "{}_curves.csv", "outline": "{}_outline.csv", "mask": "{}_mask.png"}})",
        views.empty() ? "" : ", ",
        v.name,
        v.name,
        v.length_px * 0.1 / 100,
        v.length_px * 0.1,
        v.height_px * 0.1,
        v.length_px,
        v.height_px,
        100 + v.length_px,
        v.name,
        v.name,
        v.name);
  }
  return R"({"format_version": 1, "id": "p", "dimensions_mm": {"length": 40, "width": 30,
      "height": 20}, "warnings": [], "views": {)" +
         views + "}}\n";
}

inline std::string CurvesCsvFixture(const FixtureView& v) {
  const double mm_per_unit = v.length_px * 0.1 / 100, half = 50.0 * v.height_px / v.length_px;
  std::string csv = "x_units,z_upper_units,z_lower_units,x_mm,z_upper_mm,z_lower_mm\n";
  for (int k = 0; k <= 10; ++k) {
    const double x = 10.0 * k, u = x / 50 - 1, z = half * std::sqrt(std::max(0.0, 1.0 - u * u));
    csv += fmt::format("{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f}\n",
                       x,
                       z,
                       -z,
                       x * mm_per_unit,
                       z * mm_per_unit,
                       -z * mm_per_unit);
  }
  return csv;
}

inline std::string OutlineCsvFixture(const FixtureView& v) {
  std::string csv = "x_px,y_px\n";
  for (int k = 0; k < 16; ++k) {
    const double t = 2 * 3.141592653589793 * k / 16;
    csv += fmt::format("{:.4f},{:.4f}\n",
                       100 + 0.5 * v.length_px * (1 + std::cos(t)),
                       300 - 0.5 * v.height_px * std::sin(t));
  }
  return csv;
}

// A pebble folder through ReadContours: the first byte picks the file the rest replaces
// (contours.json, then each view's curves and outline), the others are the fixture's.
inline bool ReadContoursFiles(const std::uint8_t* data, std::size_t size) {
  static const char* const kFiles[] = {"contours.json",
                                       "front_curves.csv",
                                       "front_outline.csv",
                                       "left_curves.csv",
                                       "top_outline.csv"};
  const std::filesystem::path folder = ScratchFolder() / "contours" / "p";
  std::filesystem::remove_all(folder);
  std::filesystem::create_directories(folder);
  auto write = [&](const std::string& name, const std::string& text) {
    WriteInput(
        reinterpret_cast<const std::uint8_t*>(text.data()), text.size(), "contours/p/" + name);
  };
  write("contours.json", ContoursJsonFixture());
  for (const FixtureView& v : kFixtureViews) {
    write(std::string(v.name) + "_curves.csv", CurvesCsvFixture(v));
    write(std::string(v.name) + "_outline.csv", OutlineCsvFixture(v));
  }
  if (size >= 1) {
    WriteInput(data + 1, size - 1, std::string("contours/p/") + kFiles[data[0] % 5]);
  }
  return RefusedWithError([&] { vision::ReadContours(folder); });
}

// The corpus's first inputs: each file of the fixture behind the byte that picks it, into
// `folder` (fuzz/run.sh asks for them with PEBBLEDEM_FUZZ_WRITE_SEEDS=FOLDER). Returns how many.
inline int WriteContoursSeeds(const std::filesystem::path& folder) {
  std::filesystem::create_directories(folder);
  const std::string files[] = {ContoursJsonFixture(),
                               CurvesCsvFixture(kFixtureViews[0]),
                               OutlineCsvFixture(kFixtureViews[0]),
                               CurvesCsvFixture(kFixtureViews[1]),
                               OutlineCsvFixture(kFixtureViews[2])};
  for (int k = 0; k < 5; ++k) {
    std::ofstream out(folder / fmt::format("{}-fixture", k), std::ios::binary);
    out.put(static_cast<char>(k));
    out << files[k];
  }
  return 5;
}

// --- the compression test's restart files ---

// The bed whose checkpoints the target reads: a few balls and dumbbells of touching spheres in
// a 40 mm box (about 30 clumps; a step costs microseconds), soft springs, restart files every
// 400 steps, so that every stage writes some.
inline clump::Library CheckpointLibrary() {
  clump::Library lib;
  lib.folder = "in-memory";
  lib.clumps.push_back(clump::MakeSingleSphere("ball", 0.004));
  lib.clumps.push_back(solver::Dumbbell(0.0035));
  return lib;
}

inline solver::CompressionTestOptions CheckpointBed() {
  solver::CompressionTestOptions o;
  o.library = "in-memory";
  o.seed = 3;
  o.container_length_m = 0.04;
  o.container_width_m = 0.04;
  o.container_height_m = 0.05;
  o.layer_thickness_m = 0.018;
  o.plate_length_m = 0.025;
  o.plate_width_m = 0.025;
  o.plate_thickness_m = 0.004;
  o.kn_N_per_m = 4.8e5;
  o.ks_N_per_m = 2.4e6;
  o.plate_speed_mm_per_min = 3000.0;
  o.deposition_region_height_m = 0.02;
  o.record_every_percent = 0.05;
  o.write_vtk = false;
  o.checkpoint_every_steps = 400;
  return o;
}

// A checkpoint as one input: driver.json's bytes, a NUL byte, scene.bin's bytes.
inline std::vector<std::uint8_t> CheckpointInput(const std::filesystem::path& checkpoint) {
  std::vector<std::uint8_t> input = ReadBytes(checkpoint / "driver.json");
  input.push_back(0);
  const std::vector<std::uint8_t> scene = ReadBytes(checkpoint / "scene.bin");
  input.insert(input.end(), scene.begin(), scene.end());
  return input;
}

// Thrown by the target's hook to end a resumed run after a few chunks of steps.
struct EnoughSteps {};

// `simulate --resume` on a run folder whose checkpoint/ holds the input (CheckpointInput's
// layout), then the first two chunks of steps from what it holds: driver.json's fields, scene.bin's
// templates, clumps, walls and contacts, and the physics of whatever state they describe. Where
// driver.json is a JSON object its scene_bin_crc32 is set to the CRC-32 of the scene bytes
// given, so that the reader of scene.bin is reached (the CRC check itself refuses any other
// change: restart_test checks it).
inline bool ReadCheckpoint(const std::uint8_t* data, std::size_t size) {
  const std::uint8_t* nul = std::find(data, data + size, std::uint8_t{0});
  const std::size_t driver_size = static_cast<std::size_t>(nul - data);
  const std::uint8_t* scene = nul == data + size ? nul : nul + 1;
  const std::size_t scene_size = static_cast<std::size_t>(data + size - scene);
  std::string driver(reinterpret_cast<const char*>(data), driver_size);
  const nlohmann::json j = nlohmann::json::parse(driver, nullptr, false);
  if (j.is_object()) {
    nlohmann::json fixed = j;
    uLong crc = crc32(0L, Z_NULL, 0);
    if (scene_size > 0) crc = crc32(crc, scene, static_cast<uInt>(scene_size));
    fixed["scene_bin_crc32"] = fmt::format("{:08x}", crc);
    driver = fixed.dump();
  }
  const std::filesystem::path run = ScratchFolder() / "run";
  std::filesystem::remove_all(run);
  WriteInput(reinterpret_cast<const std::uint8_t*>(driver.data()),
             driver.size(),
             "run/checkpoint/driver.json");
  WriteInput(scene, scene_size, "run/checkpoint/scene.bin");
  static const clump::Library library = CheckpointLibrary();
  const solver::CompressionTestOptions options = CheckpointBed();
  int chunks = 0;
  solver::CompressionTestHooks hooks;
  hooks.on_chunk = [&chunks](std::string_view, double, std::int64_t) {
    if (++chunks > 1) throw EnoughSteps{};
  };
  return RefusedWithError([&] {
    try {
      solver::CompressionTest::Resume(options, library, run, hooks).Run();
    } catch (const EnoughSteps&) {
    }
  });
}

// The corpus's first inputs: the checkpoints of CheckpointBed() as its run writes them, the
// first of each stage up to the compression's, into `folder` (fuzz/run.sh asks for them with
// PEBBLEDEM_FUZZ_WRITE_SEEDS=FOLDER). Returns how many.
inline int WriteCheckpointSeeds(const std::filesystem::path& folder) {
  std::filesystem::create_directories(folder);
  const std::filesystem::path run = ScratchFolder() / "seed-run";
  std::filesystem::remove_all(run);
  const clump::Library library = CheckpointLibrary();
  std::set<std::string, std::less<>> stages;
  std::string last_driver;
  int written = 0;
  solver::CompressionTestHooks hooks;
  hooks.on_chunk = [&](std::string_view stage, double, std::int64_t) {
    const std::filesystem::path checkpoint = run / "checkpoint";
    if (stages.count(stage) > 0 || !std::filesystem::exists(checkpoint / "driver.json")) return;
    const std::vector<std::uint8_t> input = CheckpointInput(checkpoint);
    const std::string driver(input.begin(), std::find(input.begin(), input.end(), 0));
    if (driver == last_driver) return;  // the stage's own checkpoint is not written yet
    stages.emplace(stage);
    last_driver = driver;
    std::string name = fmt::format("{:02d}-{}", written++, stage);
    std::replace(name.begin(), name.end(), ' ', '-');
    std::ofstream(folder / name, std::ios::binary)
        .write(reinterpret_cast<const char*>(input.data()),
               static_cast<std::streamsize>(input.size()));
    if (stage == "compression") throw EnoughSteps{};
  };
  try {
    solver::CompressionTest(CheckpointBed(), library, run, hooks).Run();
  } catch (const EnoughSteps&) {
  }
  return written;
}

}  // namespace pebbledem::fuzz
