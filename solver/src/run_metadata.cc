// The run folder's metadata.json, written by the test that ran (CompressionTest::Run): who ran
// it, the specimen and the curve in numbers (in the units their keys name), the timings, the
// assumptions, the warnings and the verdict.
#include <omp.h>

#include "compression_driver.h"

namespace pebbledem::solver {

RunMetadata SimulateMetadata(const CompressionTestOptions& options,
                             const RunInvocation& invocation) {
  RunMetadata meta;
  meta.command = "simulate";
  meta.arguments = invocation.arguments;
  meta.seed = options.seed;
  meta.threads = invocation.threads > 0 ? invocation.threads : omp_get_max_threads();
  meta.config_toml = invocation.config_toml;
  return meta;
}

RunMetadata CompressionTest::Impl::Metadata(const CompressionTestSummary& summary) const {
  const SpecimenReport& sp = summary.specimen;
  RunMetadata meta = SimulateMetadata(options, invocation);
  meta.timings_s = summary.timings_s;
  meta.timings_s.emplace_back(
      "total", std::chrono::duration<double>(std::chrono::steady_clock::now() - created).count());
  meta.assumptions = summary.assumptions;
  // Numbers as numbers, in the units their keys name (metadata format 2).
  meta.notes = {
      {"resumed", resumed},  // timings are this session's when true
      {"specimen_from",
       specimen_source.empty() ? std::string("this run") : specimen_source.parent_path().string()},
      {"clumps", sp.clumps},
      {"spheres", sp.spheres},
      {"clumps_removed_by_levelling", sp.clumps_removed_by_levelling},
      {"surface_mean_mm", 1e3 * sp.surface_mean_m},
      {"surface_max_mm", 1e3 * sp.surface_max_m},
      {"porosity", sp.porosity},
      {"porosity_layer", sp.porosity_layer},
      {"porosity_interior", sp.porosity_interior},
      {"porosity_bulk", sp.porosity_bulk},
      {"target_porosity", options.target_porosity},
      {"making_friction", sp.making_friction},
      {"making_wall_friction", sp.making_wall_friction},
      {"surface_mean_under_plate_mm", 1e3 * sp.surface_mean_under_plate_m},
      {"surface_std_under_plate_mm", 1e3 * sp.surface_std_under_plate_m},
      {"lid_peak_pressure_kPa", sp.lid_peak_pressure_kPa},
      {"plate_zero_mm", 1e3 * sp.plate_zero_m},
      {"plate_gap_mm", 1e3 * sp.plate_gap_m},
      {"first_contact_penetration_mm", summary.first_contact_penetration_mm},
      {"plate_pebbles", summary.plate_pebbles},
      {"floor_pebble_share_max", summary.floor_pebble_share_max},
      {"max_overlap_fraction", summary.max_overlap_fraction},
      {"coordination_number", sp.coordination_number},
      {"floor_force_over_weight", sp.floor_force_over_weight},
      {"peak_pressure_kPa", summary.peak_pressure_kPa},
      {"unit_weight_kN_m3", summary.unit_weight_kN_m3},
      {"bearing_capacity_30deg_kPa", summary.bearing_capacity_30_kPa},
      {"bearing_capacity_40deg_kPa", summary.bearing_capacity_40_kPa},
      {"peak_friction_angle_deg", summary.peak_friction_angle_deg},
      {"inertial_number", summary.inertial_number},
      {"quasi_static", summary.quasi_static},
      {"time_step_deposition_s", summary.time_step_deposition_s},
      {"time_step_test_s", summary.time_step_test_s},
      {"steps", summary.steps},
      {"peak_resident_MB", PeakResidentMegabytes()},
      {"mean_diameter_mm", 1e3 * sp.mean_diameter_m}};
  for (const auto& [name, line] : summary.solver_profile) {
    meta.notes.emplace_back("solver_profile " + name, line);
  }
  meta.warnings = summary.warnings;
  meta.validity = RunMetadata::Validity{summary.valid, summary.invalid_reasons};
  return meta;
}

}  // namespace pebbledem::solver
