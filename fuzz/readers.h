// Each reader of untrusted input as a fuzz target calls it, on the input's bytes: the fuzz
// targets (fuzz_*.cc) and the regression test of their findings (tests/fuzz/) share these.
// Each returns true where the reader refused the input with a pebbledem::Error.
#pragma once

#include "fuzz_support.h"
#include "pebbledem/clump/clump.h"
#include "pebbledem/core/config.h"
#include "pebbledem/geometry/mesh_io.h"
#include "pebbledem/solver/compression_config.h"
#include "pebbledem/study/curve.h"
#include "pebbledem/vision/contour.h"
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

}  // namespace pebbledem::fuzz
