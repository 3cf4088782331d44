// Settling to equilibrium, raining again while the surface is low, refilling after the lid,
// and the stiffening to the test's springs.

#include <cmath>

#include "compression_driver.h"

namespace pebbledem::solver {

bool CompressionTest::Impl::Settled() const {
  const StepStatistics st = scene.statistics();
  const EnergyReport e = scene.Energy();
  double mass = 0.0;
  for (int c = 0; c < scene.num_clumps(); ++c) mass += scene.clump(c).mass_kg;
  const double ke = (e.kinetic_translational + e.kinetic_rotational) / mass;
  return st.UnbalancedForceRatio() < UnbalancedLimit() &&
         ke < options.settle_max_kinetic_energy_J_per_kg;
}

// The settle before the plate moves is held to the test's equilibrium (PFC practice: a mean
// ratio of 1e-4 to 1e-5), the others to the looser limit that ends a stage of the making.
double CompressionTest::Impl::UnbalancedLimit() const {
  return stage == Stage::kSettleStiff ? options.settle_test_max_unbalanced_ratio
                                      : options.settle_max_unbalanced_ratio;
}

// Settles until both criteria hold (checked every chunk) or the time limit passes.
void CompressionTest::Impl::RunSettle(Stage next) {
  // An empty bed never settles (its clock does not move): a layer thinner than the pebbles, all
  // struck off by the levelling, is the configuration's fault and is said so.
  if (scene.num_clumps() == 0) {
    throw Error(fmt::format(
        "{}: the bed holds no pebble (the levelling removed every one: the layer, {:.1f} mm, "
        "is thinner than the pebbles, {:.1f} mm across); raise specimen.layer_thickness_m",
        StageName(stage),
        1e3 * options.layer_thickness_m,
        1e3 * MeanDiameter()));
  }
  while (true) {
    StepChunk(kChunkSteps);
    if (lid >= 0) lid_peak_pressure_Pa = std::max(lid_peak_pressure_Pa, LidPressure());
    const double elapsed = scene.time_s() - stage_start_time_s;
    Notify(std::min(1.0, elapsed / options.settle_max_time_s));
    if (Settled()) break;
    if (elapsed > options.settle_max_time_s) {
      const StepStatistics st = scene.statistics();
      warnings.push_back(fmt::format(
          "{}: not settled after settle.max_time_s = {} s (unbalanced-force ratio {:.3g}, "
          "limit {}); the run goes on",
          StageName(stage),
          options.settle_max_time_s,
          st.UnbalancedForceRatio(),
          UnbalancedLimit()));
      break;
    }
    MaybeCheckpoint();
  }
  if (stage == Stage::kSettleSoft && !TargetPorosity()) {
    // Rain again while the settled surface is below the layer (the guess of porosity was low);
    // a target porosity's mass is rained once, whole.
    const SurfaceHeight s = MeasureSurface(scene.SpherePositions(),
                                           options.container_length_m,
                                           options.container_width_m,
                                           MeanDiameter());
    // The lid needs pebbles everywhere under it: the surface a margin above the layer.
    const double wanted = options.layer_thickness_m +
                          (options.levelling == Levelling::kLid
                               ? options.deposition_surface_margin_diameters * MeanDiameter()
                               : 0.0);
    if (s.mean_m < wanted && round + 1 < options.deposition_max_rounds) {
      ++round;
      const double deficit = (wanted - s.mean_m) / options.layer_thickness_m * BulkVolume() *
                             (1.0 - options.deposition_porosity_guess);
      target_volume_m3 = rained_volume_m3 + options.deposition_overfill * deficit;
      EndStage(Stage::kRain);
      return;
    }
    if (s.mean_m < wanted) {
      warnings.push_back(fmt::format(
          "after {} rounds of rain the surface is at {:.1f} mm, below the {:.1f} mm wanted "
          "before levelling (layer {:.1f} mm); raise deposition.overfill or "
          "deposition.max_rounds",
          round + 1,
          1e3 * s.mean_m,
          1e3 * wanted,
          1e3 * options.layer_thickness_m));
    }
  }
  if (stage == Stage::kSettleLid) {
    // The lid has done its work: taken away, the bed settles free. A clump standing above it
    // (squeezed through it while it pressed) is struck off.
    scene.RemoveWall(lid);
    lid = -1;
    const std::vector<double> tops = ClumpTops();
    std::vector<int> above;
    for (int c = 0; c < scene.num_clumps(); ++c) {
      if (tops[static_cast<std::size_t>(c)] > options.layer_thickness_m + 0.02 * MeanDiameter()) {
        above.push_back(c);
      }
    }
    scene.RemoveClumps(above);
    specimen.clumps_removed_by_levelling += static_cast<int>(above.size());
  }
  if (stage == Stage::kSettleLevelled && options.levelling == Levelling::kLid) {
    const double d = MeanDiameter();
    const SurfaceHeight s = MeasureSurface(
        scene.SpherePositions(), options.container_length_m, options.container_width_m, d);
    if (TargetPorosity()) {
      // A target's mass is not rained again: a surface more than half a pebble below the layer
      // (the lid's own roughness leaves it 0.15 to 0.3 d below on the test beds) is a bed that
      // packs denser than the target at the friction it was made at, filling the layer only so
      // high, and the run says so.
      if (s.mean_m < options.layer_thickness_m - 0.5 * d) {
        warnings.push_back(fmt::format(
            "specimen.target_porosity = {}: after levelling the surface is at {:.1f} mm, more "
            "than half a pebble below the layer of {:.1f} mm: at friction {:.3g} the bed packs "
            "denser than the target and its pebbles fill the layer only so high; lower "
            "specimen.target_porosity (more pebbles) or raise deposition.friction (a looser "
            "rain)",
            options.target_porosity,
            1e3 * s.mean_m,
            1e3 * options.layer_thickness_m,
            MakingFriction()));
      }
    } else {
      // Refilled where low: a surface more than a quarter pebble below the layer is rained on
      // again and levelled again (within deposition.max_rounds), unless the last round raised
      // it by less than a tenth of a pebble: then the surface stands this low under the lid by
      // the pebbles' own roughness (the mean over cells of a diameter of the highest top; 0.3
      // to 0.5 d below the lid on the test beds), and another round would only spend the time
      // again.
      const double gain = levelled_surface_m < 0.0 ? d : s.mean_m - levelled_surface_m;
      levelled_surface_m = s.mean_m;
      if (s.mean_m < options.layer_thickness_m - 0.25 * d) {
        if (gain >= 0.1 * d && round + 1 < options.deposition_max_rounds) {
          ++round;
          const double wanted =
              options.layer_thickness_m + options.deposition_surface_margin_diameters * d;
          target_volume_m3 = rained_volume_m3 + options.deposition_overfill * (wanted - s.mean_m) /
                                                    options.layer_thickness_m * BulkVolume() *
                                                    (1.0 - options.deposition_porosity_guess);
          EndStage(Stage::kRain);
          return;
        }
        warnings.push_back(
            gain < 0.1 * d
                ? fmt::format("after levelling the surface is at {:.1f} mm, more than a quarter "
                              "pebble below the layer of {:.1f} mm; the last round of rain and "
                              "levelling {} it by {:.2f} mm (a rise under a tenth of a pebble, "
                              "{:.1f} mm), so no more are rained: the lid's surface is this rough",
                              1e3 * s.mean_m,
                              1e3 * options.layer_thickness_m,
                              gain >= 0.0 ? "raised" : "lowered",
                              1e3 * std::abs(gain),
                              1e2 * d)
                : fmt::format("after levelling the surface is at {:.1f} mm, more than a quarter "
                              "pebble below the layer of {:.1f} mm, and deposition.max_rounds = {} "
                              "rounds of rain are spent",
                              1e3 * s.mean_m,
                              1e3 * options.layer_thickness_m,
                              options.deposition_max_rounds));
      }
    }
  }
  if (next == Stage::kCompress) {
    StartCompression();  // adds the plate, then the checkpoint
  } else {
    EndStage(next);
  }
}

void CompressionTest::Impl::RunStiffen() {
  // The test's stiffness, in kStiffeningSteps equal ratios with kStiffeningChunks chunks of
  // steps after each: a single jump would turn the soft overlaps into forces 1 / factor times
  // the weight and throw the bed apart.
  const double ratio = std::pow(1.0 / options.deposition_stiffness_factor,
                                1.0 / static_cast<double>(kStiffeningSteps));
  for (int i = 0; i < kStiffeningSteps; ++i) {
    scene.ScaleStiffness(ratio);  // after the last: the configured stiffness to ~1e-15
    scene.SetTimeStep(options.time_step_fraction * scene.CriticalTimeStep());
    for (int k = 0; k < kStiffeningChunks; ++k) scene.Step(kChunkSteps);
    Notify(static_cast<double>(i + 1) / kStiffeningSteps);
  }
  dt_test = scene.time_step();
  // The specimen is made: saved for other tests to press (FromSpecimen), then the test's
  // friction (the specimen may have been made with another) and the last settle.
  stage = Stage::kSettleStiff;
  stage_start_time_s = scene.time_s();
  SaveSpecimen();
  scene.SetFriction(options.friction, options.wall_friction);
  WriteCheckpoint();
}

}  // namespace pebbledem::solver
