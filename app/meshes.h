#pragma once
// What `import` and `export` check of a mesh's size.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "pebbledem/clump/clump.h"
#include "pebbledem/geometry/clump_builder.h"
#include "pebbledem/geometry/mesh_io.h"
#include "pebbledem/geometry/validation.h"

namespace pebbledem::app {

// A pebble is between these lengths (fine gravel to boulders); a mesh or clump outside them was
// almost surely read in the wrong unit (a metre file read as millimetres is 1000 times small).
inline constexpr double kMinPebbleLengthMm = 1.0;
inline constexpr double kMaxPebbleLengthMm = 1000.0;

// Throws pebbledem::Error naming `file` when `length_mm` is outside those bounds, saying which
// unit it was read in and which to try.
void CheckPebbleSize(const std::filesystem::path& file, double length_mm, const std::string& unit);

}  // namespace pebbledem::app
