#include "pebbledem/solver/compression_config.h"

#include <fmt/format.h>

#include "pebbledem/core/config.h"
#include "pebbledem/core/error.h"

namespace pebbledem::solver {

std::string_view ToString(DrawMode mode) {
  switch (mode) {
    case DrawMode::kUniform:
      return "uniform";
  }
  return "?";
}

DrawMode DrawModeFromString(std::string_view name) {
  if (name == "uniform") return DrawMode::kUniform;
  throw Error(fmt::format("unknown draw mode \"{}\": expected \"uniform\"", name));
}

void CompressionTestOptions::Validate(std::string_view source) const {
  auto bad = [&](std::string_view key, double value, std::string_view expected) {
    throw Error::BadValue(source, key, fmt::format("{}", value), expected);
  };
  if (plate_length_m >= container_length_m) {
    bad("plate.length_m",
        plate_length_m,
        fmt::format("< container.length_m = {}", container_length_m));
  }
  if (plate_width_m >= container_width_m) {
    bad("plate.width_m", plate_width_m, fmt::format("< container.width_m = {}", container_width_m));
  }
  if (layer_thickness_m >= container_height_m) {
    bad("specimen.layer_thickness_m",
        layer_thickness_m,
        fmt::format("< container.height_m = {}", container_height_m));
  }
  if (final_strain_percent >= 100.0) {
    bad("plate.final_strain_percent", final_strain_percent, "a number in (0, 100)");
  }
}

CompressionTestOptions LoadCompressionTestOptions(ConfigReader& config) {
  CompressionTestOptions o;
  const Range positive = Range::Positive();
  o.library = config.RequiredPath("library");
  o.seed = static_cast<std::uint64_t>(config.Integer("seed", 1, 0));

  o.container_length_m = config.Number("container.length_m", o.container_length_m, positive);
  o.container_width_m = config.Number("container.width_m", o.container_width_m, positive);
  o.container_height_m = config.Number("container.height_m", o.container_height_m, positive);

  o.layer_thickness_m = config.Number("specimen.layer_thickness_m", o.layer_thickness_m, positive);
  o.size_ratio = config.Number("specimen.size_ratio", o.size_ratio, positive);
  o.draw = DrawModeFromString(config.String("specimen.draw", ToString(o.draw), {"uniform"}));

  o.plate_length_m = config.Number("plate.length_m", o.plate_length_m, positive);
  o.plate_width_m = config.Number("plate.width_m", o.plate_width_m, positive);
  o.plate_thickness_m = config.Number("plate.thickness_m", o.plate_thickness_m, positive);
  o.plate_speed_mm_per_min =
      config.Number("plate.speed_mm_per_min", o.plate_speed_mm_per_min, positive);
  o.final_strain_percent =
      config.Number("plate.final_strain_percent", o.final_strain_percent, positive);

  o.density_kg_m3 = config.Number("material.density_kg_m3", o.density_kg_m3, positive);
  o.kn_N_per_m = config.Number("material.kn_N_per_m", o.kn_N_per_m, positive);
  o.ks_N_per_m = config.Number("material.ks_N_per_m", o.ks_N_per_m, positive);
  o.friction = config.Number("material.friction", o.friction, Range::NonNegative());
  o.local_damping =
      config.Number("material.local_damping", o.local_damping, Range::HalfOpen(0.0, 1.0));

  config.RejectUnknownKeys();
  o.Validate(config.source());
  return o;
}

}  // namespace pebbledem::solver
