// The plate: its zero, its descent, the curve, the micro-analysis at the checkpoints and the
// validity measurements (pebbles on the plate, a column to the floor, overlaps).

#include "compression_driver.h"
#include "pebbledem/solver/pressure_strain.h"

namespace pebbledem::solver {

void CompressionTest::Impl::StartCompression() {
  specimen = MeasureSpecimen(scene, options, MeanDiameter(), specimen.clumps_removed_by_levelling);
  specimen.lid_peak_pressure_kPa = 1e-3 * lid_peak_pressure_Pa;
  specimen.making_friction = MakingFriction();
  specimen.making_wall_friction = MakingWallFriction();
  WritePorosityProfileCsv(run / "porosity_profile.csv",
                          PorosityProfile(scene,
                                          options.container_length_m,
                                          options.container_width_m,
                                          options.layer_thickness_m + MeanDiameter(),
                                          0.5 * MeanDiameter(),
                                          MeanDiameter()));
  // The highest sphere under the plate's footprint.
  const double cx = 0.5 * options.container_length_m, cy = 0.5 * options.container_width_m;
  const double hx = 0.5 * options.plate_length_m, hy = 0.5 * options.plate_width_m;
  double top = 0.0;
  for (const auto& s : scene.SpherePositions()) {
    const double dx = std::max(0.0, std::abs(s.x() - cx) - hx);
    const double dy = std::max(0.0, std::abs(s.y() - cy) - hy);
    const double dz2 = s.w() * s.w() - dx * dx - dy * dy;
    if (dz2 > 0.0) top = std::max(top, s.z() + std::sqrt(dz2));
  }
  // The plate's zero: the surface it finds, the highest sphere under its footprint after the
  // last settle. With the lid that is the layer height, a little above where a pebble came back
  // up when the lid went, or below where the bed settled further: a specimen made at a higher
  // friction than the test's (a calibration's) slumps by millimetres in the last settle, and a
  // plate held at the lid's height would press air for the first percent of its strain.
  const double z0 = top;
  plate_start_z_m = z0;
  specimen.plate_zero_m = z0;
  specimen.plate_gap_m = options.layer_thickness_m - z0;
  // What the floor carries of each pebble's weight before the plate: a column is what the
  // plate adds to it.
  floor_force_at_rest = WallForcePerClump(scene.Contacts(), kFloor, scene.num_clumps());
  // The bed as the plate finds it: every clump's template, scale, position and orientation.
  scene.WriteState(run / "specimen_clumps.csv");
  const ContactProperties wall = WallContact();
  plate = scene.AddBox({cx, cy, z0 + 0.5 * options.plate_thickness_m},
                       {hx, hy, 0.5 * options.plate_thickness_m},
                       wall);
  scene.SetWallVelocity(plate, {0.0, 0.0, -PlateSpeed()});
  const double step_penetration = PlateSpeed() * scene.time_step();
  compress_steps = static_cast<std::int64_t>(std::llround(
      options.final_strain_percent / 100.0 * options.layer_thickness_m / step_penetration));
  record_steps = std::max<std::int64_t>(1,
                                        std::llround(options.record_every_percent / 100.0 *
                                                     options.layer_thickness_m / step_penetration));
  compress_start_step = scene.step_count();
  penetration_m = 0.0;
  plate_velocity_m_s = PlateSpeed();
  next_checkpoint = 0;
  rows.clear();
  table.clear();
  stage = Stage::kCompress;
  WriteCheckpoint();
}

std::int64_t CompressionTest::Impl::CheckpointStep(std::size_t i) const {
  const double pen = options.checkpoints_percent[i] / 100.0 * options.layer_thickness_m;
  return std::min(
      compress_steps,
      static_cast<std::int64_t>(std::llround(pen / (PlateSpeed() * scene.time_step()))));
}

double CompressionTest::Impl::Penetration(std::int64_t j) const {
  return PlateSpeed() * scene.time_step() * static_cast<double>(j);
}

namespace {
// Penetrations closer than this share of a row are the same (rows end on exact targets).
constexpr double kSameRow = 1e-9;
}  // namespace

bool CompressionTest::Impl::CheckpointReached(std::size_t i, std::int64_t j) const {
  if (!QuasiStatic()) return j >= CheckpointStep(i);
  const double row = options.record_every_percent / 100.0 * options.layer_thickness_m;
  return penetration_m >= CheckpointPenetration(i) - kSameRow * row;
}

bool CompressionTest::Impl::Finished(std::int64_t j) const {
  if (!QuasiStatic()) return j >= compress_steps;
  const double row = options.record_every_percent / 100.0 * options.layer_thickness_m;
  return penetration_m >= FinalPenetration() - kSameRow * row;
}

double CompressionTest::Impl::QuasiStaticSpeed() const {
  const double slowest = PlateSpeed();
  const double fastest = options.plate_max_speed_mm_per_min / 60000.0;
  if (rows.empty()) return slowest;
  const CurveRow& last = rows.back();
  const double pressure_Pa = 1e3 * last[2];
  // The speed at which the last row's pressure gives the target inertial number.
  double v = pressure_Pa > 0.0 ? options.quasi_static_inertial_number * options.layer_thickness_m /
                                     MeanDiameter() * std::sqrt(pressure_Pa / options.density_kg_m3)
                               : slowest;
  v = std::min(v, 1.2 * plate_velocity_m_s);  // no jolt: at most 20 % faster a row
  if (last[5] > options.quasi_static_max_unbalanced_ratio) {
    v = std::min(v, 0.5 * plate_velocity_m_s);  // the bed lags behind the plate
  }
  return std::clamp(v, slowest, fastest);
}

PlateRow CompressionTest::Impl::PlanRow(std::int64_t j) const {
  PlateRow p;
  if (!QuasiStatic()) {
    // To the next row or checkpoint, whichever comes first.
    std::int64_t end = std::min(compress_steps, (j / record_steps + 1) * record_steps);
    if (next_checkpoint < options.checkpoints_percent.size()) {
      end = std::min(end, std::max(j + 1, CheckpointStep(next_checkpoint)));
    }
    p.steps = end - j;
    p.velocity_m_s = PlateSpeed();
    p.start_m = Penetration(j);
    p.end_m = Penetration(end);
    return p;
  }
  const double row = options.record_every_percent / 100.0 * options.layer_thickness_m;
  // The next row boundary above the penetration now, then the checkpoint and the end.
  double target = (std::floor(penetration_m / row + kSameRow) + 1.0) * row;
  target = std::min(target, FinalPenetration());
  if (next_checkpoint < options.checkpoints_percent.size() &&
      CheckpointPenetration(next_checkpoint) > penetration_m + kSameRow * row) {
    target = std::min(target, CheckpointPenetration(next_checkpoint));
  }
  const double dt = scene.time_step();
  const double travel = target - penetration_m;
  // A whole number of steps: the fewest at or under the speed wanted, within the bounds (at
  // most the steps of the slowest speed, at least those of the fastest).
  auto steps_at = [&](double v, bool round_up) {
    const double x = travel / (v * dt);
    return static_cast<std::int64_t>(round_up ? std::ceil(x - kSameRow) : std::floor(x + kSameRow));
  };
  const std::int64_t fewest =
      std::max<std::int64_t>(1, steps_at(options.plate_max_speed_mm_per_min / 60000.0, true));
  const std::int64_t most = std::max(fewest, steps_at(PlateSpeed(), false));
  p.steps = std::clamp(steps_at(QuasiStaticSpeed(), true), fewest, most);
  p.velocity_m_s = travel / (static_cast<double>(p.steps) * dt);
  p.start_m = penetration_m;
  p.end_m = target;
  return p;
}

// The weight of the bed under the plate's footprint (at porosity 0.4), N: below it the
// floor's forces are the bed's own weight more than anything the plate adds.
double CompressionTest::Impl::FootprintWeight() const {
  return OverburdenPressure() * options.plate_length_m * options.plate_width_m;
}

// A column from plate to floor: the largest rise of one pebble's floor force since the
// plate started, against the plate's force now (once the plate carries more than the weight
// of the bed under it).
void CompressionTest::Impl::CheckColumn(const std::vector<ContactRecord>& contacts,
                                        double plate_force_N) {
  if (!(plate_force_N > FootprintWeight())) return;
  const double share = FloorColumnShare(contacts, kFloor, floor_force_at_rest, plate_force_N);
  if (share > floor_share_max) {
    floor_share_max = share;
    floor_share_strain_percent = 100.0 * penetration_m / options.layer_thickness_m;
  }
}

void CompressionTest::Impl::MicroAnalysis(double strain, double plate_force_N) {
  const std::string label = StrainLabel(strain);
  const std::vector<ContactRecord> contacts = scene.Contacts();
  CheckColumn(contacts, plate_force_N);
  WriteContactsCsv(run / fmt::format("contacts_{}.csv", label), contacts);
  const ContactForceSummary summary = SummariseContactForces(strain, contacts);
  table.push_back(summary);
  WriteForcePdfCsv(run / fmt::format("force_pdf_{}.csv", label), contacts);
  WriteDirectionsCsv(run / fmt::format("directions_{}.csv", label), contacts);
  WriteContactForceTable(run / "contact_forces.csv", table);
  if (options.write_vtk) {
    const fs::path vtk = run / "vtk";
    const VtkStamp stamp{strain, scene.time_s()};
    // Files numbered by checkpoint (spheres_000.vtu, spheres_001.vtu, ...), as ParaView groups
    // a series; each collection (.pvd) gives each file its strain as time, and each file holds
    // its strain and time as field data.
    const std::size_t index = table.size() - 1;
    WriteSpheresVtu(vtk / VtkFileName("spheres", index, "vtu"), scene, stamp);
    WriteClumpVelocityVtp(vtk / VtkFileName("velocity", index, "vtp"), scene, stamp);
    WriteForceChainsVtp(vtk / VtkFileName("force_chains", index, "vtp"), scene, contacts, stamp);
    const Apparatus apparatus{
        {options.container_length_m, options.container_width_m, options.container_height_m},
        scene.wall_position(plate),
        0.5 * Eigen::Vector3d(
                  options.plate_length_m, options.plate_width_m, options.plate_thickness_m)};
    WriteApparatusVtp(vtk / VtkFileName("apparatus", index, "vtp"), apparatus, stamp);
    // One ParaView collection per series, strain as its time, over the checkpoints so far (the
    // table holds them, restored on a resume).
    for (const auto& [series, extension] : {std::pair{"spheres", "vtu"},
                                            {"velocity", "vtp"},
                                            {"force_chains", "vtp"},
                                            {"apparatus", "vtp"}}) {
      std::vector<std::pair<double, std::string>> files;
      for (std::size_t k = 0; k < table.size(); ++k) {
        files.emplace_back(table[k].strain_percent, VtkFileName(series, k, extension));
      }
      WriteVtkCollection(vtk / fmt::format("{}.pvd", series), files);
    }
  }
}

void CompressionTest::Impl::RunCompression() {
  const double area = options.plate_length_m * options.plate_width_m;
  const double d_mean = MeanDiameter();
  std::int64_t j = scene.step_count() - compress_start_step;
  if (j == 0 && next_checkpoint < options.checkpoints_percent.size() && CheckpointReached(0, 0)) {
    MicroAnalysis(options.checkpoints_percent[0], 0.0);
    next_checkpoint = 1;
    rows.push_back({0.0,
                    0.0,
                    0.0,
                    0.0,
                    KineticEnergy(),
                    scene.statistics().UnbalancedForceRatio(),
                    static_cast<double>(scene.statistics().active_contacts),
                    0.0,
                    -1.0,
                    -scene.wall_load(kFloor).force.z(),
                    scene.time_s(),
                    0.0,
                    60000.0 * plate_velocity_m_s});
    WriteCurve();
  }
  while (!Finished(j)) {
    // Rows are means over their steps.
    const PlateRow p = PlanRow(j);
    plate_velocity_m_s = p.velocity_m_s;
    scene.SetWallVelocity(plate, {0.0, 0.0, -p.velocity_m_s});
    auto penetration_after = [&](std::int64_t k) {  // k steps into the row
      return QuasiStatic() ? p.start_m + p.velocity_m_s * scene.time_step() * static_cast<double>(k)
                           : Penetration(j + k);
    };
    double plate_sum = 0.0, floor_sum = 0.0;
    int plate_contacts = 0;
    for (std::int64_t k = 0; k < p.steps; ++k) {
      scene.Step(1);
      plate_sum += scene.wall_load(plate).force.z();
      floor_sum -= scene.wall_load(kFloor).force.z();
      plate_contacts = scene.wall_load(plate).contacts;
      if (first_contact_penetration_m < 0.0 && plate_contacts > 0) {
        first_contact_penetration_m = penetration_after(k + 1);
      }
    }
    j += p.steps;
    penetration_m = p.end_m;
    const double n = static_cast<double>(p.steps);
    const double force = plate_sum / n;
    const double pressure = force / area;
    const double gamma_dot = p.velocity_m_s / options.layer_thickness_m;
    const double inertial = pressure > 0.0
                                ? gamma_dot * d_mean * std::sqrt(options.density_kg_m3 / pressure)
                                : -1.0;  // undefined without a load (written as an empty field)
    const StepStatistics st = scene.statistics();
    test_max_overlap_fraction = std::max(test_max_overlap_fraction, st.max_overlap_fraction);
    const double strain = 100.0 * penetration_m / options.layer_thickness_m;
    if (plate_pebbles < 0 &&
        (strain >= options.validity_plate_pebbles_strain_percent - 1e-9 || Finished(j))) {
      const std::vector<ContactRecord> contacts = scene.Contacts();
      plate_pebbles = ClumpsOnWall(contacts, plate);
      CheckColumn(contacts, force);
    }
    rows.push_back({strain,
                    1e3 * penetration_m,
                    1e-3 * pressure,
                    force,
                    KineticEnergy(),
                    st.UnbalancedForceRatio(),
                    static_cast<double>(st.active_contacts),
                    static_cast<double>(plate_contacts),
                    inertial,
                    floor_sum / n,
                    scene.time_s(),
                    static_cast<double>(j),
                    60000.0 * p.velocity_m_s});
    if (next_checkpoint < options.checkpoints_percent.size() &&
        CheckpointReached(next_checkpoint, j)) {
      MicroAnalysis(options.checkpoints_percent[next_checkpoint], force);
      ++next_checkpoint;
      WriteCurve();
      WriteCheckpoint();
    }
    Notify(QuasiStatic() ? penetration_m / FinalPenetration()
                         : static_cast<double>(j) / static_cast<double>(compress_steps));
    MaybeCheckpoint();
  }
  while (next_checkpoint < options.checkpoints_percent.size()) {
    MicroAnalysis(options.checkpoints_percent[next_checkpoint],
                  rows.empty() ? 0.0 : rows.back()[3]);
    ++next_checkpoint;
  }
  WriteCurve();
  EndStage(Stage::kDone);
}

double CompressionTest::Impl::KineticEnergy() const {
  const EnergyReport e = scene.Energy();
  return e.kinetic_translational + e.kinetic_rotational;
}

void CompressionTest::Impl::WriteCurve() const {
  // The driver's rows (CurveRow, stored so in the restart files) by name.
  std::vector<PressureStrainRow> named;
  named.reserve(rows.size());
  for (const CurveRow& r : rows) {
    named.push_back({.strain_percent = r[0],
                     .penetration_mm = r[1],
                     .pressure_kPa = r[2],
                     .plate_force_N = r[3],
                     .kinetic_energy_J = r[4],
                     .unbalanced_force_ratio = r[5],
                     .contacts = r[6],
                     .plate_contacts = r[7],
                     .inertial_number = r[8] >= 0.0 ? r[8] : PressureStrainRow::kNone,
                     .floor_force_N = r[9],
                     .time_s = r[10],
                     .step = r[11],
                     .plate_speed_mm_per_min = r[12]});
  }
  WritePressureStrainCsv(run / "pressure_strain.csv", named);
}

}  // namespace pebbledem::solver
