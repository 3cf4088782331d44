#include "pebbledem/solver/compression_config.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "pebbledem/core/config.h"
#include "pebbledem/core/error.h"

namespace pebbledem::solver {

std::string_view ToString(DrawMode mode) {
  return kDrawModeNames.Name(mode);
}
DrawMode DrawModeFromString(std::string_view name) {
  return kDrawModeNames.Parse(name);
}
std::string_view ToString(Levelling mode) {
  return kLevellingNames.Name(mode);
}
Levelling LevellingFromString(std::string_view name) {
  return kLevellingNames.Parse(name);
}
std::string_view ToString(PlateControl mode) {
  return kPlateControlNames.Name(mode);
}
PlateControl PlateControlFromString(std::string_view name) {
  return kPlateControlNames.Parse(name);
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
  if (target_porosity != 0.0) {
    // Random packings of rounded grains lie between about 0.26 (the densest of spheres is
    // 0.26, ordered) and 0.5 (loose, with walls near): beyond these a target is a typing error.
    if (target_porosity < 0.2 || target_porosity > 0.8) {
      bad("specimen.target_porosity", target_porosity, "0 (off) or a porosity in [0.2, 0.8]");
    }
    if (levelling != Levelling::kLid) {
      throw Error::BadValue(source,
                            "specimen.levelling",
                            std::string(ToString(levelling)),
                            "\"lid\" with specimen.target_porosity (the lid presses the "
                            "rained mass into the layer)");
    }
  }
  if (final_strain_percent >= 100.0) {
    bad("plate.final_strain_percent", final_strain_percent, "a number in (0, 100)");
  }
  if (plate_control == PlateControl::kQuasiStatic) {
    if (plate_max_speed_mm_per_min < plate_speed_mm_per_min) {
      bad("plate.max_speed_mm_per_min",
          plate_max_speed_mm_per_min,
          fmt::format(">= plate.speed_mm_per_min = {} (the slowest the quasi-static plate "
                      "goes)",
                      plate_speed_mm_per_min));
    }
    if (quasi_static_inertial_number >= max_inertial_number) {
      bad("plate.quasi_static_inertial_number",
          quasi_static_inertial_number,
          fmt::format("< compression.max_inertial_number = {} (the verdict's limit)",
                      max_inertial_number));
    }
  }
  if (draw == DrawMode::kTable) {
    if (size_diameters_mm.empty()) {
      throw Error::BadField(source,
                            "specimen.size_diameters_mm",
                            "missing: draw = \"table\" needs the diameters and mass fractions");
    }
    if (size_mass_fractions.size() != size_diameters_mm.size()) {
      throw Error::BadField(source,
                            "specimen.size_mass_fractions",
                            fmt::format("expected {} numbers, one per diameter; found {}",
                                        size_diameters_mm.size(),
                                        size_mass_fractions.size()));
    }
    double sum = 0.0;
    for (double f : size_mass_fractions) sum += f;
    if (std::abs(sum - 1.0) > 1e-6) {
      bad("specimen.size_mass_fractions", sum, "fractions that sum to 1");
    }
  } else if (!size_diameters_mm.empty() || !size_mass_fractions.empty()) {
    throw Error::BadField(source, "specimen.size_diameters_mm", "given, but draw is not \"table\"");
  }
  for (double c : checkpoints_percent) {
    if (c > final_strain_percent + 1e-9) {
      bad("compression.checkpoints_percent",
          c,
          fmt::format("strains <= plate.final_strain_percent = {}", final_strain_percent));
    }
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
  o.draw =
      DrawModeFromString(config.String("specimen.draw", ToString(o.draw), kDrawModeNames.Names()));
  o.levelling = LevellingFromString(
      config.String("specimen.levelling", ToString(o.levelling), kLevellingNames.Names()));
  o.target_porosity =
      config.Number("specimen.target_porosity", o.target_porosity, Range::Closed(0.0, 0.8));
  o.lid_speed_m_s = config.Number("level.lid_speed_m_s", o.lid_speed_m_s, positive);
  o.lid_max_pressure_kPa =
      config.Number("level.lid_max_pressure_kPa", o.lid_max_pressure_kPa, Range::NonNegative());
  if (o.draw == DrawMode::kTable || config.Has("specimen.size_diameters_mm")) {
    o.size_diameters_mm = config.NumberList("specimen.size_diameters_mm", {}, positive);
    o.size_mass_fractions =
        config.NumberList("specimen.size_mass_fractions", {}, Range::Closed(0.0, 1.0));
  }

  o.plate_length_m = config.Number("plate.length_m", o.plate_length_m, positive);
  o.plate_width_m = config.Number("plate.width_m", o.plate_width_m, positive);
  o.plate_thickness_m = config.Number("plate.thickness_m", o.plate_thickness_m, positive);
  o.plate_speed_mm_per_min =
      config.Number("plate.speed_mm_per_min", o.plate_speed_mm_per_min, positive);
  o.final_strain_percent =
      config.Number("plate.final_strain_percent", o.final_strain_percent, positive);
  o.plate_control = PlateControlFromString(
      config.String("plate.control", ToString(o.plate_control), kPlateControlNames.Names()));
  o.plate_max_speed_mm_per_min =
      config.Number("plate.max_speed_mm_per_min", o.plate_max_speed_mm_per_min, positive);
  o.quasi_static_inertial_number =
      config.Number("plate.quasi_static_inertial_number", o.quasi_static_inertial_number, positive);
  o.quasi_static_max_unbalanced_ratio = config.Number(
      "plate.quasi_static_max_unbalanced_ratio", o.quasi_static_max_unbalanced_ratio, positive);

  o.density_kg_m3 = config.Number("material.density_kg_m3", o.density_kg_m3, positive);
  o.kn_N_per_m = config.Number("material.kn_N_per_m", o.kn_N_per_m, positive);
  o.ks_N_per_m = config.Number("material.ks_N_per_m", o.ks_N_per_m, positive);
  o.friction = config.Number("material.friction", o.friction, Range::NonNegative());
  o.wall_friction = config.Number("material.wall_friction", o.wall_friction, Range::NonNegative());
  o.local_damping =
      config.Number("material.local_damping", o.local_damping, Range::HalfOpen(0.0, 1.0));
  const bool deposition_friction_given = config.Has("deposition.friction");
  o.deposition_friction = config.Number("deposition.friction", o.friction, Range::NonNegative());
  o.deposition_wall_friction =
      config.Number("deposition.wall_friction",
                    deposition_friction_given ? o.deposition_friction : o.wall_friction,
                    Range::NonNegative());

  o.deposition_stiffness_factor = config.Number(
      "deposition.stiffness_factor", o.deposition_stiffness_factor, Range{0.0, 1.0, false, true});
  o.deposition_region_height_m =
      config.Number("deposition.region_height_m", o.deposition_region_height_m, positive);
  o.deposition_gap_m = config.Number("deposition.gap_m", o.deposition_gap_m, Range::NonNegative());
  o.deposition_porosity_guess = config.Number(
      "deposition.porosity_guess", o.deposition_porosity_guess, Range::HalfOpen(0.0, 1.0));
  o.deposition_overfill =
      config.Number("deposition.overfill", o.deposition_overfill, Range::AtLeast(1.0));
  o.deposition_max_rounds =
      static_cast<int>(config.Integer("deposition.max_rounds", o.deposition_max_rounds, 1, 100));
  o.deposition_surface_margin_diameters = config.Number("deposition.surface_margin_diameters",
                                                        o.deposition_surface_margin_diameters,
                                                        Range::NonNegative());
  o.deposition_max_batch_time_s =
      config.Number("deposition.max_batch_time_s", o.deposition_max_batch_time_s, positive);

  o.settle_max_unbalanced_ratio =
      config.Number("settle.max_unbalanced_ratio", o.settle_max_unbalanced_ratio, positive);
  o.settle_test_max_unbalanced_ratio = config.Number(
      "settle.test_max_unbalanced_ratio", o.settle_test_max_unbalanced_ratio, positive);
  o.settle_max_kinetic_energy_J_per_kg = config.Number(
      "settle.max_kinetic_energy_J_per_kg", o.settle_max_kinetic_energy_J_per_kg, positive);
  o.settle_max_time_s = config.Number("settle.max_time_s", o.settle_max_time_s, positive);

  o.checkpoints_percent = config.NumberList(
      "compression.checkpoints_percent", o.checkpoints_percent, Range::NonNegative());
  std::sort(o.checkpoints_percent.begin(), o.checkpoints_percent.end());
  o.record_every_percent =
      config.Number("compression.record_every_percent", o.record_every_percent, positive);
  o.max_inertial_number =
      config.Number("compression.max_inertial_number", o.max_inertial_number, positive);

  o.validity_min_plate_pebbles = static_cast<int>(
      config.Integer("validity.min_plate_pebbles", o.validity_min_plate_pebbles, 0, 1000000));
  o.validity_plate_pebbles_strain_percent = config.Number("validity.plate_pebbles_strain_percent",
                                                          o.validity_plate_pebbles_strain_percent,
                                                          Range::NonNegative());
  o.validity_max_floor_pebble_share =
      config.Number("validity.max_floor_pebble_share", o.validity_max_floor_pebble_share, positive);
  o.validity_max_overlap_fraction =
      config.Number("validity.max_overlap_fraction", o.validity_max_overlap_fraction, positive);
  o.validity_min_layer_diameters = config.Number(
      "validity.min_layer_diameters", o.validity_min_layer_diameters, Range::NonNegative());
  o.validity_min_plate_diameters = config.Number(
      "validity.min_plate_diameters", o.validity_min_plate_diameters, Range::NonNegative());

  o.time_step_fraction = config.Number(
      "solver.time_step_fraction", o.time_step_fraction, Range{0.0, 1.0, false, true});
  o.skin_fraction =
      config.Number("solver.skin_fraction", o.skin_fraction, Range{0.0, 2.0, false, true});

  o.write_vtk = config.Boolean("output.vtk", o.write_vtk);
  o.checkpoint_interval_s =
      config.Number("run.checkpoint_interval_s", o.checkpoint_interval_s, positive);
  o.checkpoint_every_steps =
      config.Integer("run.checkpoint_every_steps", o.checkpoint_every_steps, 0);

  config.RejectUnknownKeys();
  o.Validate(config.source());
  return o;
}

}  // namespace pebbledem::solver
