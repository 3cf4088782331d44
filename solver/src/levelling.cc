// Levelling: the strike-off, and the lid that comes down to the layer height.

#include "compression_driver.h"

namespace pebbledem::solver {

void CompressionTest::Impl::RunLevel() {
  std::vector<int> above;
  const std::vector<double> tops = ClumpTops();
  // A target porosity's mass is kept whole: the lid presses it into the layer.
  for (int c = 0; c < (TargetPorosity() ? 0 : scene.num_clumps()); ++c) {
    const double height = options.levelling == Levelling::kTop ? tops[static_cast<std::size_t>(c)]
                                                               : scene.clump(c).position.z();
    if (height > options.layer_thickness_m) above.push_back(c);
  }
  scene.RemoveClumps(above);
  specimen.clumps_removed_by_levelling = static_cast<int>(above.size());
  const double top = HighestSphereTop();
  if (options.levelling != Levelling::kLid || top <= options.layer_thickness_m) {
    EndStage(Stage::kSettleLevelled);
    return;
  }
  // The lid: a plane facing down at the highest sphere top, at the deposition's stiffness
  // (as the container's walls now), to come down to the layer height in a whole number of
  // steps, its speed trimmed so that it stops on the layer height.
  ContactProperties law = WallContact();
  law.kn_N_per_m *= options.deposition_stiffness_factor;
  law.ks_N_per_m *= options.deposition_stiffness_factor;
  law.friction = options.deposition_wall_friction;
  lid = scene.AddPlane({0.0, 0.0, top}, {0.0, 0.0, -1.0}, law);
  const double travel = top - options.layer_thickness_m;
  lid_steps_left = std::max<std::int64_t>(
      1,
      static_cast<std::int64_t>(std::ceil(travel / (options.lid_speed_m_s * scene.time_step()))));
  lid_velocity_m_s = -travel / (static_cast<double>(lid_steps_left) * scene.time_step());
  lid_wait_chunks = 0;
  lid_stall_chunks = 0;
  lid_peak_pressure_Pa = 0.0;
  EndStage(Stage::kLidDown);
}

double CompressionTest::Impl::LidPressure() const {
  return scene.wall_load(lid).force.z() / (options.container_length_m * options.container_width_m);
}

double CompressionTest::Impl::LidMaxPressure() const {
  if (options.lid_max_pressure_kPa > 0.0) return 1e3 * options.lid_max_pressure_kPa;
  return OverburdenPressure();
}

// The lid would press harder than its limit: the pebbles it touches that stand above the
// layer by their centroid go (or, if none does, the one standing highest), as a screed
// strikes off what it cannot push into the bed.
void CompressionTest::Impl::StrikeOffUnderLid() {
  std::vector<int> touching;
  for (const auto& c : scene.Contacts()) {
    if (c.clump_b == -1 - lid) touching.push_back(c.clump_a);
  }
  std::sort(touching.begin(), touching.end());
  touching.erase(std::unique(touching.begin(), touching.end()), touching.end());
  std::vector<int> gone;
  int highest = -1;
  for (int c : touching) {
    const double z = scene.clump(c).position.z();
    if (z > options.layer_thickness_m) gone.push_back(c);
    if (highest < 0 || z > scene.clump(highest).position.z()) highest = c;
  }
  if (gone.empty() && highest >= 0) gone.push_back(highest);
  if (gone.empty()) return;
  scene.RemoveClumps(gone);
  specimen.clumps_removed_by_levelling += static_cast<int>(gone.size());
}

void CompressionTest::Impl::LowerMakingFriction() {
  making_friction_scale *= kMakingFrictionStep;
  if (making_friction_scale *
          std::max(options.deposition_friction, options.deposition_wall_friction) <
      kLeastMakingFriction) {
    making_friction_scale = 0.0;
  }
  scene.SetFriction(MakingFriction(), MakingWallFriction());
}

void CompressionTest::Impl::RunLidDown() {
  const std::int64_t total = lid_steps_left;
  // The lid waits at most as long as a settle may last, then goes on regardless.
  const auto max_wait = static_cast<std::int64_t>(
      std::ceil(options.settle_max_time_s / (kChunkSteps * scene.time_step())));
  const auto stall_chunks =
      static_cast<std::int64_t>(std::ceil(kLidStallSeconds / (kChunkSteps * scene.time_step())));
  while (lid_steps_left > 0) {
    const bool over = LidPressure() > LidMaxPressure();
    const bool frictionless = making_friction_scale == 0.0;
    // At friction 0 the patience is spent once: then the lid strikes off as it goes.
    if (!over && !frictionless) lid_stall_chunks = 0;
    // A target porosity's bed is made to yield by a lower friction before anything is struck
    // off, and at friction 0 given four times as long to compact (in all) before it is; those
    // waits are not counted against settle.max_time_s.
    const bool yield = over && TargetPorosity() &&
                       (!frictionless || lid_stall_chunks < kLidFrictionlessStalls * stall_chunks);
    const bool wait = yield || (over && lid_wait_chunks < max_wait);
    if (yield) {
      if (++lid_stall_chunks >= stall_chunks && !frictionless) {
        LowerMakingFriction();
        lid_stall_chunks = 0;
      }
    } else if (wait) {
      StrikeOffUnderLid();
      ++lid_wait_chunks;
    }
    if (wait) {
      scene.SetWallVelocity(lid, Vector3d::Zero());
      StepChunk(kChunkSteps);
    } else {
      const auto n = static_cast<int>(std::min<std::int64_t>(kChunkSteps, lid_steps_left));
      scene.SetWallVelocity(lid, {0.0, 0.0, lid_velocity_m_s});
      StepChunk(n);
      lid_steps_left -= n;
    }
    lid_peak_pressure_Pa = std::max(lid_peak_pressure_Pa, LidPressure());
    Notify(1.0 - static_cast<double>(lid_steps_left) / static_cast<double>(total));
    MaybeCheckpoint();
  }
  scene.SetWallVelocity(lid, Vector3d::Zero());
  if (lid_wait_chunks >= max_wait) {
    warnings.push_back(fmt::format(
        "levelling: the lid waited {:.2g} s (settle.max_time_s) for the bed under it and was "
        "then brought to the layer regardless (peak pressure {:.3g} kPa)",
        options.settle_max_time_s,
        1e-3 * lid_peak_pressure_Pa));
  }
  EndStage(Stage::kSettleLid);
}

}  // namespace pebbledem::solver
