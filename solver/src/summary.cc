// The run's summary: the inertial number, the scale warnings, the verdict, the assumptions.

#include "compression_driver.h"
#include "pebbledem/solver/bearing_capacity.h"
#include "pebbledem/solver/contact_law.h"

namespace pebbledem::solver {

std::string FirstContactText(double first_contact_penetration_mm) {
  if (first_contact_penetration_mm < 0.0) return "the plate touched no pebble";
  // The plate starts on the highest sphere under it, so its first contact is at its zero to
  // within a step's travel: said so, not printed as "0.00 mm" beside the report's 2.1e-05.
  if (first_contact_penetration_mm < 0.005) {
    return fmt::format("the first contact came at the plate's zero ({:.2g} mm below it)",
                       first_contact_penetration_mm);
  }
  return fmt::format("the first contact came {:.2f} mm below the plate's zero",
                     first_contact_penetration_mm);
}

std::string BearingCapacityText(const CompressionTestSummary& s) {
  // The angle is searched between 1 and 60 degrees (bearing_capacity.h): at either end the peak
  // lies beyond it, which is said so rather than printed as an angle.
  const double phi = s.peak_friction_angle_deg;
  const std::string angle = std::isnan(phi) ? std::string("no angle's: the plate carried no load")
                            : phi >= 60.0
                                ? std::string(
                                      "more than 60 degrees' (no gravel: a bed locked against its "
                                      "walls or its floor)")
                            : phi <= 1.0 ? std::string("less than 1 degree's")
                                         : fmt::format("the capacity at {:.1f} degrees", phi);
  return fmt::format(
      "Vesic's bearing capacity of the plate on this bed (unit weight {:.1f} kN/m3): {:.1f} kPa "
      "at a friction angle of 30 degrees, {:.1f} kPa at 40 (loose to dense rounded gravel); the "
      "peak is {}",
      s.unit_weight_kN_m3,
      s.bearing_capacity_30_kPa,
      s.bearing_capacity_40_kPa,
      angle);
}

namespace {

// How evenly the threads' shares were cut, where the stage ran on more than one: the share of
// the parallel phases' thread time the shares were busy (100 % even; the rest waiting).
std::string ThreadBalance(const StepStatistics& st) {
  const double contacts = st.ContactsBusyShare(), motion = st.MotionBusyShare();
  if (std::isnan(contacts) || std::isnan(motion)) return "";
  return fmt::format("; threads busy {:.0f} % of the contact phase, {:.0f} % of the motion phase",
                     100.0 * contacts,
                     100.0 * motion);
}

}  // namespace

void AddStageStatistics(StepStatistics& sum,
                        const StepStatistics& before,
                        const StepStatistics& after) {
  // A stage that made a new scene (a resumed or pressed specimen) starts its counters at 0.
  const StepStatistics from = after.steps >= before.steps ? before : StepStatistics{};
  sum.steps += after.steps - from.steps;
  sum.neighbor_rebuilds += after.neighbor_rebuilds - from.neighbor_rebuilds;
  sum.seconds_neighbors += after.seconds_neighbors - from.seconds_neighbors;
  sum.seconds_contacts += after.seconds_contacts - from.seconds_contacts;
  sum.seconds_integrate += after.seconds_integrate - from.seconds_integrate;
  sum.seconds_other += after.seconds_other - from.seconds_other;
  sum.seconds_contacts_busy += after.seconds_contacts_busy - from.seconds_contacts_busy;
  sum.seconds_contacts_held += after.seconds_contacts_held - from.seconds_contacts_held;
  sum.seconds_motion_busy += after.seconds_motion_busy - from.seconds_motion_busy;
  sum.seconds_motion_held += after.seconds_motion_held - from.seconds_motion_held;
  sum.candidate_pairs = after.candidate_pairs;
  sum.active_contacts = after.active_contacts;
}

CompressionTestSummary CompressionTest::Impl::Summary() const {
  CompressionTestSummary s;
  s.specimen = specimen;
  // The inertial number of the second half of the test, from its mean pressure (rows are
  // noisy: one row with the plate momentarily free would read as a fast flow).
  // The quasi-static plate: at its mean speed over the second half.
  double pressure_sum = 0.0, speed_sum = 0.0;
  int second_half = 0;
  for (const auto& r : rows) {
    s.peak_pressure_kPa = std::max(s.peak_pressure_kPa, r[2]);
    if (r[0] >= 0.5 * options.final_strain_percent) {
      pressure_sum += 1e3 * r[2];
      speed_sum += r[12] / 60000.0;
      ++second_half;
    }
  }
  if (!rows.empty()) s.final_pressure_kPa = rows.back()[2];
  const double mean_pressure = second_half > 0 ? pressure_sum / second_half : 0.0;
  const double speed = QuasiStatic() && second_half > 0 ? speed_sum / second_half : PlateSpeed();
  s.inertial_number = mean_pressure > 0.0 ? speed / options.layer_thickness_m * MeanDiameter() *
                                                std::sqrt(options.density_kg_m3 / mean_pressure)
                                          : std::numeric_limits<double>::infinity();
  s.quasi_static = s.inertial_number <= options.max_inertial_number;
  // A plate that carried nothing over the second half measured nothing: no inertial number to
  // judge (the verdict and the warning say what happened instead; the console reads the same).
  const bool unloaded = std::isinf(s.inertial_number);
  s.time_step_deposition_s = dt_soft;
  s.time_step_test_s = dt_test;
  s.steps = scene.step_count();
  s.warnings = warnings;
  if (unloaded) {
    s.warnings.push_back(
        "the plate carried no load over the second half of the test: no pebble stood under it "
        "(the inertial number, which needs a pressure, is not defined)");
  } else if (!s.quasi_static) {
    s.warnings.push_back(fmt::format(
        "the test was not quasi-static: inertial number {:.3g} over the second half, at a "
        "mean pressure of {:.3g} kPa and {} mm/min (limit compression.max_inertial_number = "
        "{}); the curve carries inertia as well as the bed's resistance: lower "
        "plate.speed_mm_per_min",
        s.inertial_number,
        1e-3 * mean_pressure,
        60000.0 * speed,
        options.max_inertial_number));
  }
  s.timings_s = timings;
  for (const auto& [stage_name, st] : stage_statistics) {
    const double total =
        st.seconds_neighbors + st.seconds_contacts + st.seconds_integrate + st.seconds_other;
    const auto share = [total](double x) { return total > 0.0 ? 100.0 * x / total : 0.0; };
    s.solver_profile.emplace_back(
        stage_name,
        fmt::format("{} steps, {} neighbour rebuilds, {} candidate pairs at the end ({} in "
                    "contact); neighbours {:.0f} %, contacts {:.0f} %, motion {:.0f} %, other "
                    "{:.0f} %",
                    st.steps,
                    st.neighbor_rebuilds,
                    st.candidate_pairs,
                    st.active_contacts,
                    share(st.seconds_neighbors),
                    share(st.seconds_contacts),
                    share(st.seconds_integrate),
                    share(st.seconds_other)) +
            ThreadBalance(st));
  }
  s.plate_pebbles = plate_pebbles;
  s.floor_pebble_share_max = floor_share_max;
  s.floor_pebble_share_strain_percent = floor_share_strain_percent;
  s.max_overlap_fraction = test_max_overlap_fraction;
  s.first_contact_penetration_mm =
      first_contact_penetration_m >= 0.0 ? 1e3 * first_contact_penetration_m : -1.0;
  const auto& o = options;
  // The yardstick: the plate's bearing capacity on this bed.
  const double unit_weight =
      o.density_kg_m3 * std::abs(scene.options().gravity_m_s2.z()) * (1.0 - specimen.porosity);
  s.unit_weight_kN_m3 = 1e-3 * unit_weight;
  s.bearing_capacity_30_kPa =
      1e-3 * SurfaceBearingCapacityPa(30.0, unit_weight, o.plate_width_m, o.plate_length_m);
  s.bearing_capacity_40_kPa =
      1e-3 * SurfaceBearingCapacityPa(40.0, unit_weight, o.plate_width_m, o.plate_length_m);
  s.peak_friction_angle_deg = FrictionAngleForBearingPressure(
      1e3 * s.peak_pressure_kPa, unit_weight, o.plate_width_m, o.plate_length_m);
  // The apparatus's scale.
  const double d = MeanDiameter();
  const double plate_side = std::min(o.plate_length_m, o.plate_width_m);
  if (o.layer_thickness_m < o.validity_min_layer_diameters * d) {
    s.warnings.push_back(fmt::format(
        "the layer is {:.1f} pebble diameters deep ({:.1f} mm of {:.1f} mm pebbles), under "
        "validity.min_layer_diameters = {}: the bed is too thin for its gravel",
        o.layer_thickness_m / d,
        1e3 * o.layer_thickness_m,
        1e3 * d,
        o.validity_min_layer_diameters));
  }
  if (plate_side < o.validity_min_plate_diameters * d) {
    s.warnings.push_back(fmt::format(
        "the plate is {:.1f} pebble diameters wide ({:.1f} mm of {:.1f} mm pebbles), under "
        "validity.min_plate_diameters = {}: it presses single pebbles more than the bed",
        plate_side / d,
        1e3 * plate_side,
        1e3 * d,
        o.validity_min_plate_diameters));
  }
  if (TargetPorosity() && std::abs(specimen.porosity_bulk - o.target_porosity) > 0.01) {
    s.warnings.push_back(fmt::format(
        "specimen.target_porosity = {} was not reached: the bed's bulk porosity is {:.3f} ({} "
        "pebbles struck off by the lid{})",
        o.target_porosity,
        specimen.porosity_bulk,
        specimen.clumps_removed_by_levelling,
        making_friction_scale == 0.0 ? ", which pressed the bed at friction 0" : ""));
  }
  // The verdict.
  if (plate_pebbles < o.validity_min_plate_pebbles) {
    s.invalid_reasons.push_back(fmt::format(
        "{} pebbles touched the plate at {} % strain (validity.min_plate_pebbles = {}): the "
        "plate pressed single pebbles, not the bed",
        plate_pebbles,
        o.validity_plate_pebbles_strain_percent,
        o.validity_min_plate_pebbles));
  }
  if (floor_share_max > o.validity_max_floor_pebble_share) {
    s.invalid_reasons.push_back(fmt::format(
        "a column from plate to floor: one pebble's floor force rose by {:.0f} % of the plate "
        "force at {:.2f} % strain (validity.max_floor_pebble_share = {})",
        100.0 * floor_share_max,
        floor_share_strain_percent,
        o.validity_max_floor_pebble_share));
  }
  if (test_max_overlap_fraction > o.validity_max_overlap_fraction) {
    s.invalid_reasons.push_back(
        fmt::format("overlaps reached {:.3g} of the smaller radius during the test "
                    "(validity.max_overlap_fraction = {}): the springs are too soft for this load",
                    test_max_overlap_fraction,
                    o.validity_max_overlap_fraction));
  }
  if (unloaded) {
    s.invalid_reasons.push_back(
        "the plate carried no load over the second half of the test: it pressed nothing");
  } else if (!s.quasi_static) {
    s.invalid_reasons.push_back(
        fmt::format("not quasi-static: inertial number {:.3g} (compression.max_inertial_number "
                    "= {})",
                    s.inertial_number,
                    o.max_inertial_number));
  }
  s.valid = s.invalid_reasons.empty();
  s.assumptions = {
      fmt::format("rainfall: clumps appear without overlap (bounding spheres) at uniform random "
                  "positions and orientations in a layer {} m thick, {} m above the highest "
                  "sphere, at rest, in batches; the container's side walls extend above the "
                  "rim{}",
                  RegionHeight(),
                  o.deposition_gap_m,
                  RegionHeight() > o.deposition_region_height_m
                      ? fmt::format(" (deposition.region_height_m = {} m raised to 1.25 x the "
                                    "largest clump, {:.1f} mm)",
                                    o.deposition_region_height_m,
                                    1e3 * LargestClumpDiameter())
                      : std::string()),
      fmt::format("deposition ran with kn and ks times {} (time step {:.3g} s), the test with "
                  "the full stiffness (time step {:.3g} s, {} of the critical step)",
                  o.deposition_stiffness_factor,
                  dt_soft,
                  dt_test,
                  o.time_step_fraction),
      fmt::format("settled when the mean unbalanced-force ratio < {} ({} in the last settle, "
                  "before the plate moves) and the kinetic energy < {} J/kg, checked every {} "
                  "steps",
                  o.settle_max_unbalanced_ratio,
                  o.settle_test_max_unbalanced_ratio,
                  o.settle_max_kinetic_energy_J_per_kg,
                  kChunkSteps),
      TargetPorosity()
          ? fmt::format(
                "density: the pebbles of a bulk porosity of {} over the layer ({:.4g} "
                "m3 of {:.4g} m3) were rained once, none struck off before the lid nor "
                "rained after it; a rigid lid came down from the highest sphere to the layer "
                "height at {} m/s; wherever "
                "the bed under it carried more than {:.3g} kPa for {} s the making's "
                "friction was multiplied by {} (to 0 below {}): it was {:.3g} between "
                "pebbles and {:.3g} at the walls when the lid reached the layer (deposition: "
                "{}, {}); the lid was held while the bed settled under it (its peak "
                "pressure {:.3g} kPa) and taken away; {} pebbles struck off by the lid "
                "at friction 0 (or squeezed above it); bulk porosity reached {:.4f}",
                o.target_porosity,
                target_volume_m3,
                BulkVolume(),
                o.lid_speed_m_s,
                1e-3 * LidMaxPressure(),
                kLidStallSeconds,
                kMakingFrictionStep,
                kLeastMakingFriction,
                MakingFriction(),
                MakingWallFriction(),
                o.deposition_friction,
                o.deposition_wall_friction,
                1e-3 * lid_peak_pressure_Pa,
                specimen.clumps_removed_by_levelling,
                specimen.porosity_bulk)
      : o.levelling == Levelling::kLid
          ? fmt::format("levelling: the rain was repeated until the settled surface stood {} "
                        "mean diameters above the layer; the clumps whose centroid lay above "
                        "{} m were removed; a rigid lid came down from the highest sphere to "
                        "the layer height at {} m/s, striking off the pebbles it touched "
                        "wherever it would have pressed more than {:.3g} kPa, was held while "
                        "the bed settled under it (its peak pressure over the container "
                        "{:.3g} kPa) and was taken away",
                        o.deposition_surface_margin_diameters,
                        o.layer_thickness_m,
                        o.lid_speed_m_s,
                        1e-3 * LidMaxPressure(),
                        1e-3 * lid_peak_pressure_Pa)
          : fmt::format("levelling removed the clumps whose {} lay above {} m (no lid)",
                        o.levelling == Levelling::kTop ? "highest point" : "centroid",
                        o.layer_thickness_m),
      specimen_source.empty()
          ? std::string("the specimen was made by this run (saved in specimen/ before the "
                        "test's friction was set, for other tests to press)")
          : fmt::format("the specimen was made by another run and pressed here: {} (the "
                        "test's friction set, the last settle and the plate as that run's)",
                        specimen_source.string()),
      fmt::format("pebble-wall and pebble-plate friction {} (fixed: not moved by "
                  "material.friction), stiffness as between pebbles",
                  o.wall_friction),
      fmt::format("the specimen was made with friction {:.3g} between pebbles and {:.3g} at "
                  "the walls; the test's ({}, {}) was set before the last settle",
                  MakingFriction(),
                  MakingWallFriction(),
                  o.friction,
                  o.wall_friction),
      fmt::format("the plate starts with its bottom face on the highest sphere under its "
                  "footprint after the last settle ({:.2f} mm below the layer height {} m{}); {}; "
                  "strain = penetration / layer thickness (the configured one)",
                  1e3 * (o.layer_thickness_m - plate_start_z_m),
                  o.layer_thickness_m,
                  o.levelling == Levelling::kLid ? ", the lid's" : "",
                  FirstContactText(s.first_contact_penetration_mm)),
      fmt::format("validity: at least {} pebbles on the plate at {} % strain; no pebble whose "
                  "floor force rises by more than {} of the plate force (a column); overlaps "
                  "under {} of the smaller radius; inertial number under {}",
                  o.validity_min_plate_pebbles,
                  o.validity_plate_pebbles_strain_percent,
                  o.validity_max_floor_pebble_share,
                  o.validity_max_overlap_fraction,
                  o.max_inertial_number),
      QuasiStatic()
          ? fmt::format("the quasi-static plate: each row at the speed that keeps the inertial "
                        "number at {} from the row before's pressure, between {} and {} "
                        "mm/min, at most 20 % faster than the row before and half as fast "
                        "after a row whose unbalanced-force ratio passed {} (the speed of each "
                        "row in pressure_strain.csv)",
                        o.quasi_static_inertial_number,
                        o.plate_speed_mm_per_min,
                        o.plate_max_speed_mm_per_min,
                        o.quasi_static_max_unbalanced_ratio)
          : fmt::format("the plate moved at a constant {} mm/min", o.plate_speed_mm_per_min),
      QuasiStatic()
          ? std::string("pressure is the mean vertical plate force over each row's steps, "
                        "divided by the plate area")
          : fmt::format("pressure is the mean vertical plate force over each row's {} steps, "
                        "divided by the plate area",
                        record_steps),
      "contact statistics count every sphere-sphere contact between different clumps "
      "(walls and plate excluded)",
      "the yardstick: Vesic's bearing capacity of a surface footing on cohesionless gravel, q = "
      "0.5 gamma B N_gamma s_gamma, N_gamma = 2 (N_q + 1) tan(phi), N_q = e^(pi tan(phi)) "
      "tan^2(45 + phi / 2), s_gamma = 1 - 0.4 B / L, B <= L the plate's sides, gamma = density "
      "x g x (1 - the reported porosity); for a deep bed: a floor under 2 B raises the "
      "capacity, so the angle read from the peak is an upper bound",
      fmt::format("inertial number I = (v / layer) d_mean sqrt(density / pressure), d_mean = "
                  "{:.4g} m, volume-equivalent",
                  MeanDiameter()),
  };
  return s;
}

RunEstimate EstimateRun(const CompressionTestOptions& o, const clump::Library& library) {
  RunEstimate e;
  if (library.clumps.empty()) return e;
  // Each template's scale: size_ratio (uniform draw), or each class's diameter (table draw).
  std::vector<double> scales;
  double mean_volume = 0.0, mean_spheres = 0.0;
  for (const auto& t : library.clumps) mean_spheres += static_cast<double>(t.spheres.size());
  mean_spheres /= static_cast<double>(library.clumps.size());
  if (o.draw == DrawMode::kTable) {
    for (std::size_t i = 0; i < o.size_diameters_mm.size(); ++i) {
      const double d = 1e-3 * o.size_ratio * o.size_diameters_mm[i];
      mean_volume += o.size_mass_fractions[i] * std::numbers::pi / 6.0 * d * d * d;
    }
  } else {
    for (const auto& t : library.clumps) mean_volume += t.volume_m3;
    mean_volume *= std::pow(o.size_ratio, 3) / static_cast<double>(library.clumps.size());
  }
  const double bulk = o.container_length_m * o.container_width_m * o.layer_thickness_m;
  e.pebbles = (o.target_porosity > 0.0
                   ? bulk * (1.0 - o.target_porosity)
                   : o.deposition_overfill * bulk * (1.0 - o.deposition_porosity_guess)) /
              mean_volume;
  e.spheres = e.pebbles * mean_spheres;
  e.mean_diameter_m = std::cbrt(6.0 * mean_volume / std::numbers::pi);
  const double k = std::max(o.kn_N_per_m, o.ks_N_per_m);
  double dt = std::numeric_limits<double>::infinity();
  for (const auto& t : library.clumps) {
    std::vector<double> class_scales;
    if (o.draw == DrawMode::kTable) {
      for (double d : o.size_diameters_mm) {
        class_scales.push_back(1e-3 * o.size_ratio * d / EquivalentDiameter(t));
      }
    } else {
      class_scales.push_back(o.size_ratio);
    }
    for (double s : class_scales) {
      const double mass = o.density_kg_m3 * t.volume_m3 * s * s * s;
      const Eigen::Vector3d inertia = o.density_kg_m3 * std::pow(s, 5) * t.inertia_over_density_m5;
      dt = std::min(dt, RigidBodyStepBound(mass, inertia, s * AxisReach(t.spheres), k));
    }
  }
  e.time_step_s = o.time_step_fraction * dt;
  const double travel_m = 0.01 * o.final_strain_percent * o.layer_thickness_m;
  e.compression_steps = travel_m / (o.plate_speed_mm_per_min / 60000.0) / e.time_step_s;
  return e;
}

std::string EstimateBeyondLimits(const RunEstimate& e) {
  const std::string size =
      e.mean_diameter_m >= 1e-3 && e.mean_diameter_m <= 1.0
          ? ""
          : fmt::format(
                "; the pebbles are {:.3g} mm (volume-equivalent diameter), outside 1 mm "
                "to 1 m: was the library imported in the wrong unit (pebbledem import "
                "--unit)?",
                1e3 * e.mean_diameter_m);
  if (e.spheres > kMaxRunSpheres) {
    return fmt::format(
        "about {:.3g} pebbles of {:.3g} spheres in all, above the limit of {:.3g} spheres: check "
        "container.*_m and specimen.layer_thickness_m (in metres) against the pebbles' size "
        "(specimen.size_ratio, the library){}",
        e.pebbles,
        e.spheres,
        kMaxRunSpheres,
        size);
  }
  if (!(e.compression_steps <= kMaxCompressionSteps)) {
    return fmt::format(
        "the compression alone would take about {:.3g} steps of {:.3g} s, above the limit of "
        "{:.3g}: check material.kn_N_per_m and ks_N_per_m (N/m), material.density_kg_m3 "
        "(kg/m3) and plate.speed_mm_per_min{}",
        e.compression_steps,
        e.time_step_s,
        kMaxCompressionSteps,
        size);
  }
  return {};
}

}  // namespace pebbledem::solver
