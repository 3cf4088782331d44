#pragma once
// The configuration of the open-top box compression test (paper, section 2.2), as people write
// it in TOML. Every default is the paper's value (reference/paper.md); units are in the key names.
//
//   library = "path/to/clump-library"   # folder with library.json (relative to this file)
//   seed = 1
//   [container]  length_m = 0.343  width_m = 0.236  height_m = 0.164
//   [specimen]   layer_thickness_m = 0.0885  size_ratio = 1.0  draw = "uniform"
//   [plate]      length_m = 0.1  width_m = 0.1  thickness_m = 0.01
//                speed_mm_per_min = 200  final_strain_percent = 5.65
//   [material]   density_kg_m3 = 2777  kn_N_per_m = 4.8e6  ks_N_per_m = 2.4e7
//                friction = 0.37  local_damping = 0.7

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace pebbledem {
class ConfigReader;
}

namespace pebbledem::solver {

enum class DrawMode { kUniform };
std::string_view ToString(DrawMode mode);
DrawMode DrawModeFromString(std::string_view name);  // throws pebbledem::Error

struct CompressionTestOptions {
  std::filesystem::path library;  // clump library folder (required)
  std::uint64_t seed = 1;         // seed of every random choice of the run, recorded in metadata

  double container_length_m = 0.343;  // X, paper 2.2
  double container_width_m = 0.236;   // Y, paper 2.2
  double container_height_m = 0.164;  // Z, paper 2.2

  double layer_thickness_m = 0.0885;   // pebble layer after levelling, paper 2.2
  double size_ratio = 1.0;             // every clump scaled by this (paper: 1.0, 1.1, 1.3, 1.5)
  DrawMode draw = DrawMode::kUniform;  // how templates are drawn from the library

  double plate_length_m = 0.1;            // paper 2.2
  double plate_width_m = 0.1;             // paper 2.2
  double plate_thickness_m = 0.01;        // paper 2.2
  double plate_speed_mm_per_min = 200.0;  // laboratory speed, paper 2.2
  double final_strain_percent = 5.65;     // last checkpoint, paper 3 (5 mm of 88.5 mm)

  double density_kg_m3 = 2777.0;  // drainage method, paper 2.2
  double kn_N_per_m = 4.8e6;      // normal stiffness, paper 2.2
  double ks_N_per_m = 2.4e7;      // shear stiffness, paper 2.2 (as printed: ks > kn)
  double friction = 0.37;         // calibrated Coulomb coefficient, paper 2.2
  double local_damping = 0.7;     // PFC local damping coefficient, paper 2.2

  // Throws pebbledem::Error naming `source` and the key for any value out of range or any
  // inconsistency between values (a plate wider than the container, a layer above the rim).
  void Validate(std::string_view source) const;
};

// Reads every key above from `config` (defaults filled in), validates, and rejects unknown keys.
CompressionTestOptions LoadCompressionTestOptions(ConfigReader& config);

}  // namespace pebbledem::solver
