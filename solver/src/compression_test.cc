#include "pebbledem/solver/compression_test.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <random>
#include <sstream>
#include <tuple>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "pebbledem/core/atomic_file.h"
#include "pebbledem/core/check.h"
#include "pebbledem/core/error.h"
#include "pebbledem/solver/micro_analysis.h"
#include "pebbledem/solver/scene.h"
#include "pebbledem/solver/vtk.h"

namespace pebbledem::solver {

namespace fs = std::filesystem;
using Eigen::Vector3d;
using nlohmann::json;

std::string StrainLabel(double strain_percent) {
  return fmt::format("{:.2f}", strain_percent);
}

namespace {

// Steps between looks at the scene outside the compression (settling criteria, progress,
// wall-clock checkpoints). Fixed, so that every decision falls on the same step in a resumed run.
constexpr int kChunkSteps = 200;
constexpr int kDriverFormatVersion = 2;
// The switch from the deposition's stiffness to the test's: this many equal ratios.
constexpr int kStiffeningSteps = 8;
constexpr int kStiffeningChunks = 2;

// Rain and the settles before the stiffening run at the deposition's stiffness (cheap steps):
// the bed rearranges after levelling there, not at the test's stiffness.
enum class Stage {
  kRain,
  kSettleSoft,
  kLevel,
  kLidDown,
  kSettleLid,
  kSettleLevelled,
  kStiffen,
  kSettleStiff,
  kCompress,
  kDone
};

std::string_view StageName(Stage s) {
  switch (s) {
    case Stage::kRain:
      return "rain";
    case Stage::kSettleSoft:
      return "settle";
    case Stage::kLevel:
      return "level";
    case Stage::kLidDown:
      return "lid down";
    case Stage::kSettleLid:
      return "settle under the lid";
    case Stage::kSettleLevelled:
      return "settle after levelling";
    case Stage::kStiffen:
      return "stiffen";
    case Stage::kSettleStiff:
      return "settle at test stiffness";
    case Stage::kCompress:
      return "compression";
    case Stage::kDone:
      return "done";
  }
  return "?";
}

double SecondsSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// Volume-equivalent diameter of a template at scale 1, m.
double EquivalentDiameter(const clump::ClumpTemplate& t) {
  return std::cbrt(6.0 * t.volume_m3 / std::numbers::pi);
}

// A rotation drawn uniformly over SO(3): a normalised quaternion of four normal deviates.
Eigen::Quaterniond RandomOrientation(std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::Quaterniond q(normal(rng), normal(rng), normal(rng), normal(rng));
  return q.normalized();
}

}  // namespace

struct CompressionTest::Impl {
  CompressionTestOptions options;
  const clump::Library* library = nullptr;
  fs::path run;
  CompressionTestHooks hooks;

  Scene scene{SceneOptions{}};
  std::mt19937_64 rng;
  Stage stage = Stage::kRain;

  // Rain.
  double target_volume_m3 = 0.0;  // of pebbles to rain in this round
  double rained_volume_m3 = 0.0;  // so far, all rounds
  int round = 0;
  double batch_start_time_s = 0.0;
  double batch_bottom_m = 0.0;  // lowest point of the batch's insertion layer
  bool batch_in_air = false;
  int pending_template = -1;  // a drawn clump still to be placed, and its scale
  double pending_scale = 1.0;
  // Settling.
  double stage_start_time_s = 0.0;
  // Levelling by the lid.
  int lid = -1;                       // its wall index while it is there
  std::int64_t lid_steps_left = 0;    // of its descent
  double lid_velocity_m_s = 0.0;      // while it moves (trimmed to land on the layer)
  std::int64_t lid_wait_chunks = 0;   // chunks it waited for the bed under it
  double lid_peak_pressure_Pa = 0.0;  // the most it carried, over the container's area
  // Validity, measured during the compression.
  int plate_pebbles = -1;        // pebbles on the plate at the validity strain
  double floor_share_max = 0.0;  // largest rise of one pebble's floor force / plate
  double floor_share_strain_percent = 0.0;
  double test_max_overlap_fraction = 0.0;
  double first_contact_penetration_m = -1.0;  // where the plate first touched a pebble
  std::vector<double> floor_force_at_rest;    // per clump, at the compression's start, N
  // Compression.
  int plate = -1;
  double plate_start_z_m = 0.0;  // bottom face of the plate at zero penetration
  std::int64_t compress_start_step = 0;
  std::int64_t compress_steps = 0;  // to the final strain
  std::int64_t record_steps = 1;    // steps per row of the curve
  std::size_t next_checkpoint = 0;  // index into options.checkpoints_percent
  std::vector<std::array<double, 12>> rows;
  std::vector<ContactForceSummary> table;

  SpecimenReport specimen;
  double dt_soft = 0.0, dt_test = 0.0;
  std::vector<std::string> warnings;
  std::vector<std::pair<std::string, double>> timings;
  std::chrono::steady_clock::time_point last_checkpoint_wall = std::chrono::steady_clock::now();
  std::int64_t last_checkpoint_step = 0;

  // Walls: floor, x = 0, x = L, y = 0, y = W (planes; the sides reach above the rim so that the
  // rain falls into the box), then the plate (a box) once the compression starts.
  static constexpr int kFloor = 0;

  // The pebbles' mean volume-equivalent diameter: over the templates (uniform draw), or the
  // mass-weighted mean of the size table's classes.
  double MeanDiameter() const {
    double d = 0.0;
    if (options.draw == DrawMode::kTable) {
      for (std::size_t i = 0; i < options.size_diameters_mm.size(); ++i) {
        d += 1e-3 * options.size_diameters_mm[i] * options.size_mass_fractions[i];
      }
      return options.size_ratio * d;
    }
    for (const auto& t : library->clumps) d += EquivalentDiameter(t);
    return options.size_ratio * d / static_cast<double>(library->clumps.size());
  }

  SceneOptions MakeSceneOptions() const {
    SceneOptions s;
    s.density_kg_m3 = options.density_kg_m3;
    s.contact.kn_N_per_m = options.kn_N_per_m;
    s.contact.ks_N_per_m = options.ks_N_per_m;
    s.contact.friction = options.deposition_friction;  // the test's from the last settle
    s.local_damping = options.local_damping;
    s.time_step_fraction = options.time_step_fraction;
    s.skin_fraction = options.skin_fraction;
    s.failure_state_path = run / "unstable_state.csv";
    return s;
  }

  // The law between pebbles and the container or the plate, at the test's stiffness.
  ContactProperties WallContact() const {
    ContactProperties wall;
    wall.kn_N_per_m = options.kn_N_per_m;
    wall.ks_N_per_m = options.ks_N_per_m;
    wall.friction = options.wall_friction;
    return wall;
  }

  void BuildEmptyScene() {
    scene = Scene(MakeSceneOptions());
    for (const auto& t : library->clumps) scene.AddTemplate(t);
    ContactProperties wall = WallContact();
    wall.friction = options.deposition_wall_friction;
    const double L = options.container_length_m, W = options.container_width_m;
    scene.AddPlane({0, 0, 0}, {0, 0, 1}, wall);
    scene.AddPlane({0, 0, 0}, {1, 0, 0}, wall);
    scene.AddPlane({L, 0, 0}, {-1, 0, 0}, wall);
    scene.AddPlane({0, 0, 0}, {0, 1, 0}, wall);
    scene.AddPlane({0, W, 0}, {0, -1, 0}, wall);
    scene.ScaleStiffness(options.deposition_stiffness_factor);
    rng.seed(options.seed);
  }

  double BulkVolume() const {
    return options.container_length_m * options.container_width_m * options.layer_thickness_m;
  }

  double HighestSphereTop() const {
    double top = 0.0;
    for (const auto& s : scene.SpherePositions()) top = std::max(top, s.z() + s.w());
    return top;
  }

  // One clump's template and scale, as the config's draw says.
  std::pair<int, double> Draw() {
    const int n = static_cast<int>(library->clumps.size());
    std::uniform_int_distribution<int> pick(0, n - 1);
    if (options.draw == DrawMode::kUniform) return {pick(rng), options.size_ratio};
    // Classes by number: mass fraction / mass of one pebble of the class (~ d^3).
    std::vector<double> weight;
    for (std::size_t i = 0; i < options.size_diameters_mm.size(); ++i) {
      const double d = options.size_diameters_mm[i];
      weight.push_back(options.size_mass_fractions[i] / (d * d * d));
    }
    std::discrete_distribution<int> cls(weight.begin(), weight.end());
    const int c = cls(rng);
    const int t = pick(rng);
    const double d = 1e-3 * options.size_diameters_mm[static_cast<std::size_t>(c)];
    return {
        t,
        options.size_ratio * d / EquivalentDiameter(library->clumps[static_cast<std::size_t>(t)])};
  }

  // The largest clump the draw can produce (bounding diameter, m).
  double LargestClumpDiameter() const {
    double d = 0.0;
    for (std::size_t t = 0; t < library->clumps.size(); ++t) {
      const double bounding = 2.0 * library->clumps[t].BoundingRadius();
      if (options.draw == DrawMode::kTable) {
        for (double class_mm : options.size_diameters_mm) {
          d = std::max(d,
                       options.size_ratio * 1e-3 * class_mm /
                           EquivalentDiameter(library->clumps[t]) * bounding);
        }
      } else {
        d = std::max(d, options.size_ratio * bounding);
      }
    }
    return d;
  }

  // The insertion layer's thickness: deposition.region_height_m, or 1.25 x the largest clump
  // where that does not fit in it (large size ratios).
  double RegionHeight() const {
    const double largest = LargestClumpDiameter();
    return largest <= options.deposition_region_height_m ? options.deposition_region_height_m
                                                         : 1.25 * largest;
  }

  // Fills the insertion layer above the bed with clumps that overlap neither each other nor
  // anything already there (bounding spheres), until the round's volume is rained or the layer
  // is full. Returns the number inserted.
  int InsertBatch() {
    const double L = options.container_length_m, W = options.container_width_m;
    const double bottom = HighestSphereTop() + options.deposition_gap_m;
    const double height = RegionHeight();
    struct Ball {
      Vector3d c;
      double r;
    };
    std::vector<Ball> placed;
    for (int c = 0; c < scene.num_clumps(); ++c) {
      const ClumpState st = scene.clump(c);
      const double r =
          st.scale * library->clumps[static_cast<std::size_t>(st.template_index)].BoundingRadius();
      if (st.position.z() + r > bottom) placed.push_back({st.position, r});
    }
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    int inserted = 0;
    while (rained_volume_m3 < target_volume_m3) {
      // A clump that found no room keeps its turn for the next batch, so that the mix rained
      // is the mix drawn (large clumps find room less often).
      if (pending_template < 0) std::tie(pending_template, pending_scale) = Draw();
      const int t = pending_template;
      const double scale = pending_scale;
      const auto& tmpl = library->clumps[static_cast<std::size_t>(t)];
      const double r = scale * tmpl.BoundingRadius();
      if (2.0 * r >= std::min(L, W) || 2.0 * r > height) {
        throw Error(fmt::format(
            "clump template '{}' at scale {:.3g} is {:.1f} mm across: too large for the "
            "container ({} x {} m)",
            tmpl.id,
            scale,
            2e3 * r,
            L,
            W));
      }
      // Up to 200 tries for this clump; if none has room, the layer is full.
      bool ok = false;
      Vector3d p;
      for (int attempt = 0; attempt < 200 && !ok; ++attempt) {
        p = {r + (L - 2 * r) * unit(rng),
             r + (W - 2 * r) * unit(rng),
             bottom + r + (height - 2 * r) * unit(rng)};
        ok = std::none_of(placed.begin(), placed.end(), [&](const Ball& b) {
          return (b.c - p).squaredNorm() < (b.r + r) * (b.r + r);
        });
      }
      const Eigen::Quaterniond q = RandomOrientation(rng);
      if (!ok) break;
      pending_template = -1;
      scene.AddClump({.template_index = t, .position = p, .orientation = q, .scale = scale});
      placed.push_back({p, r});
      rained_volume_m3 += tmpl.volume_m3 * scale * scale * scale;
      ++inserted;
    }
    batch_bottom_m = bottom;
    batch_start_time_s = scene.time_s();
    batch_in_air = inserted > 0;
    return inserted;
  }

  // The highest clump centroid: the batch has fallen when it is below the batch's layer.
  double HighestCentroid() const {
    double z = -std::numeric_limits<double>::infinity();
    for (int c = 0; c < scene.num_clumps(); ++c) z = std::max(z, scene.clump(c).position.z());
    return z;
  }

  double MaxSpeed() const {
    double v = 0.0;
    for (int c = 0; c < scene.num_clumps(); ++c) v = std::max(v, scene.clump(c).velocity.norm());
    return v;
  }

  bool Settled() const {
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
  double UnbalancedLimit() const {
    return stage == Stage::kSettleStiff ? options.settle_test_max_unbalanced_ratio
                                        : options.settle_max_unbalanced_ratio;
  }

  // Restart files are written only where a loop would start its next turn (after its
  // decisions), so that a resumed run takes the same decisions on the same steps.
  void StepChunk(int n) { scene.Step(n); }

  void Notify(double fraction) {
    if (hooks.on_chunk) hooks.on_chunk(StageName(stage), fraction, scene.step_count());
  }

  void RunRain() {
    if (!batch_in_air) {
      if (rained_volume_m3 >= target_volume_m3 || InsertBatch() == 0) {
        EndStage(Stage::kSettleSoft);
        return;
      }
    }
    // Fallen: below the layer it appeared in, or, once it has had the time to fall through
    // that layer, nothing moving faster than 0.1 m/s (it lies on a heap that rose into it).
    const double fall_time = std::sqrt(2.0 * (RegionHeight() + options.deposition_gap_m) / 9.81);
    while (batch_in_air) {
      StepChunk(kChunkSteps);
      Notify(std::min(1.0, rained_volume_m3 / target_volume_m3));
      const double elapsed = scene.time_s() - batch_start_time_s;
      const bool fallen =
          HighestCentroid() < batch_bottom_m || (elapsed > fall_time && MaxSpeed() < 0.1);
      if (fallen || elapsed > options.deposition_max_batch_time_s) {
        batch_in_air = false;
      }
      MaybeCheckpoint();
    }
  }

  // Settles until both criteria hold (checked every chunk) or the time limit passes.
  void RunSettle(Stage next) {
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
    if (stage == Stage::kSettleSoft) {
      // Rain again while the settled surface is below the layer (the guess of porosity was low).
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
      const std::vector<Eigen::Vector4d> spheres = scene.SpherePositions();
      std::vector<int> above;
      std::size_t first = 0;
      for (int c = 0; c < scene.num_clumps(); ++c) {
        const auto count = static_cast<std::size_t>(scene.clump_sphere_count(c));
        for (std::size_t k = first; k < first + count; ++k) {
          if (spheres[k].z() + spheres[k].w() > options.layer_thickness_m + 0.02 * MeanDiameter()) {
            above.push_back(c);
            break;
          }
        }
        first += count;
      }
      scene.RemoveClumps(above);
      specimen.clumps_removed_by_levelling += static_cast<int>(above.size());
    }
    if (stage == Stage::kSettleLevelled && options.levelling == Levelling::kLid) {
      // Refilled where low: a surface more than a quarter pebble below the layer is rained on
      // again and levelled again (within deposition.max_rounds).
      const double d = MeanDiameter();
      const SurfaceHeight s = MeasureSurface(
          scene.SpherePositions(), options.container_length_m, options.container_width_m, d);
      if (s.mean_m < options.layer_thickness_m - 0.25 * d) {
        if (round + 1 < options.deposition_max_rounds) {
          ++round;
          const double wanted =
              options.layer_thickness_m + options.deposition_surface_margin_diameters * d;
          target_volume_m3 = rained_volume_m3 + options.deposition_overfill * (wanted - s.mean_m) /
                                                    options.layer_thickness_m * BulkVolume() *
                                                    (1.0 - options.deposition_porosity_guess);
          EndStage(Stage::kRain);
          return;
        }
        warnings.push_back(fmt::format(
            "after levelling the surface is at {:.1f} mm, more than a quarter pebble below the "
            "layer of {:.1f} mm, and deposition.max_rounds = {} rounds of rain are spent",
            1e3 * s.mean_m,
            1e3 * options.layer_thickness_m,
            options.deposition_max_rounds));
      }
    }
    if (next == Stage::kCompress) {
      StartCompression();  // adds the plate, then the checkpoint
    } else {
      EndStage(next);
    }
  }

  void RunLevel() {
    std::vector<int> above;
    const std::vector<Eigen::Vector4d> spheres = scene.SpherePositions();  // in clump order
    std::size_t first = 0;
    for (int c = 0; c < scene.num_clumps(); ++c) {
      const auto count = static_cast<std::size_t>(scene.clump_sphere_count(c));
      double top = -std::numeric_limits<double>::infinity();
      for (std::size_t k = first; k < first + count; ++k) {
        top = std::max(top, spheres[k].z() + spheres[k].w());
      }
      first += count;
      const double height =
          options.levelling == Levelling::kTop ? top : scene.clump(c).position.z();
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
    lid_peak_pressure_Pa = 0.0;
    EndStage(Stage::kLidDown);
  }

  double LidPressure() const {
    return scene.wall_load(lid).force.z() /
           (options.container_length_m * options.container_width_m);
  }

  double LidMaxPressure() const {
    if (options.lid_max_pressure_kPa > 0.0) return 1e3 * options.lid_max_pressure_kPa;
    return options.density_kg_m3 * 0.6 * 9.81 * options.layer_thickness_m;
  }

  // The lid would press harder than its limit: the pebbles it touches that stand above the
  // layer by their centroid go (or, if none does, the one standing highest), as a screed
  // strikes off what it cannot push into the bed.
  void StrikeOffUnderLid() {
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

  void RunLidDown() {
    const std::int64_t total = lid_steps_left;
    // The lid waits at most as long as a settle may last, then goes on regardless.
    const auto max_wait = static_cast<std::int64_t>(
        std::ceil(options.settle_max_time_s / (kChunkSteps * scene.time_step())));
    while (lid_steps_left > 0) {
      const bool wait = LidPressure() > LidMaxPressure() && lid_wait_chunks < max_wait;
      if (wait) {
        StrikeOffUnderLid();
        ++lid_wait_chunks;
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

  void RunStiffen() {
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
    // The test's friction (the specimen may have been made with another), then the last settle.
    scene.SetFriction(options.friction, options.wall_friction);
    EndStage(Stage::kSettleStiff);
  }

  double PlateSpeed() const { return options.plate_speed_mm_per_min / 60000.0; }

  void StartCompression() {
    specimen =
        MeasureSpecimen(scene, options, MeanDiameter(), specimen.clumps_removed_by_levelling);
    specimen.lid_peak_pressure_kPa = 1e-3 * lid_peak_pressure_Pa;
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
    // The plate's zero: the levelled surface (the lid's height, the paper's strain =
    // penetration / layer), or the highest sphere where one stands above it (it came back up
    // a little when the lid went). Without a lid: the highest sphere under the footprint.
    const double z0 =
        options.levelling == Levelling::kLid ? std::max(options.layer_thickness_m, top) : top;
    plate_start_z_m = z0;
    specimen.plate_zero_m = z0;
    specimen.plate_gap_m = z0 - top;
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
    record_steps =
        std::max<std::int64_t>(1,
                               std::llround(options.record_every_percent / 100.0 *
                                            options.layer_thickness_m / step_penetration));
    compress_start_step = scene.step_count();
    next_checkpoint = 0;
    rows.clear();
    table.clear();
    stage = Stage::kCompress;
    WriteCheckpoint();
  }

  std::int64_t CheckpointStep(std::size_t i) const {
    const double pen = options.checkpoints_percent[i] / 100.0 * options.layer_thickness_m;
    return std::min(
        compress_steps,
        static_cast<std::int64_t>(std::llround(pen / (PlateSpeed() * scene.time_step()))));
  }

  double Penetration(std::int64_t j) const {
    return PlateSpeed() * scene.time_step() * static_cast<double>(j);
  }

  // The weight of the bed under the plate's footprint (at porosity 0.4), N: below it the
  // floor's forces are the bed's own weight more than anything the plate adds.
  double FootprintWeight() const {
    return options.density_kg_m3 * 0.6 * 9.81 * options.layer_thickness_m * options.plate_length_m *
           options.plate_width_m;
  }

  // A column from plate to floor: the largest rise of one pebble's floor force since the
  // plate started, against the plate's force now (once the plate carries more than the weight
  // of the bed under it).
  void CheckColumn(const std::vector<ContactRecord>& contacts, double plate_force_N) {
    if (!(plate_force_N > FootprintWeight())) return;
    const double share = FloorColumnShare(contacts, kFloor, floor_force_at_rest, plate_force_N);
    if (share > floor_share_max) {
      floor_share_max = share;
      floor_share_strain_percent =
          100.0 * Penetration(scene.step_count() - compress_start_step) / options.layer_thickness_m;
    }
  }

  void MicroAnalysis(double strain, double plate_force_N) {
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
      WriteSpheresVtu(run / "vtk" / fmt::format("spheres_{}.vtu", label), scene);
      WriteClumpVelocityVtp(run / "vtk" / fmt::format("velocity_{}.vtp", label), scene);
      WriteForceChainsVtp(run / "vtk" / fmt::format("force_chains_{}.vtp", label), scene, contacts);
    }
  }

  void RunCompression() {
    const double area = options.plate_length_m * options.plate_width_m;
    const double gamma_dot = PlateSpeed() / options.layer_thickness_m;
    const double d_mean = MeanDiameter();
    std::int64_t j = scene.step_count() - compress_start_step;
    if (j == 0 && next_checkpoint < options.checkpoints_percent.size() && CheckpointStep(0) == 0) {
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
                      0.0});
      WriteCurve();
    }
    while (j < compress_steps) {
      // To the next row or checkpoint, whichever comes first; rows are means over their steps.
      std::int64_t end = std::min(compress_steps, (j / record_steps + 1) * record_steps);
      if (next_checkpoint < options.checkpoints_percent.size()) {
        end = std::min(end, std::max(j + 1, CheckpointStep(next_checkpoint)));
      }
      double plate_sum = 0.0, floor_sum = 0.0;
      int plate_contacts = 0;
      const std::int64_t n = end - j;
      for (std::int64_t k = 0; k < n; ++k) {
        scene.Step(1);
        plate_sum += scene.wall_load(plate).force.z();
        floor_sum -= scene.wall_load(kFloor).force.z();
        plate_contacts = scene.wall_load(plate).contacts;
        if (first_contact_penetration_m < 0.0 && plate_contacts > 0) {
          first_contact_penetration_m = Penetration(j + k + 1);
        }
      }
      j = end;
      const double force = plate_sum / static_cast<double>(n);
      const double pressure = force / area;
      const double pen = Penetration(j);
      const double inertial = pressure > 0.0
                                  ? gamma_dot * d_mean * std::sqrt(options.density_kg_m3 / pressure)
                                  : -1.0;  // undefined without a load (written as an empty field)
      const StepStatistics st = scene.statistics();
      test_max_overlap_fraction = std::max(test_max_overlap_fraction, st.max_overlap_fraction);
      if (plate_pebbles < 0 && (100.0 * pen / options.layer_thickness_m >=
                                    options.validity_plate_pebbles_strain_percent ||
                                j >= compress_steps)) {
        const std::vector<ContactRecord> contacts = scene.Contacts();
        plate_pebbles = ClumpsOnWall(contacts, plate);
        CheckColumn(contacts, force);
      }
      rows.push_back({100.0 * pen / options.layer_thickness_m,
                      1e3 * pen,
                      1e-3 * pressure,
                      force,
                      KineticEnergy(),
                      st.UnbalancedForceRatio(),
                      static_cast<double>(st.active_contacts),
                      static_cast<double>(plate_contacts),
                      inertial,
                      floor_sum / static_cast<double>(n),
                      scene.time_s(),
                      static_cast<double>(j)});
      if (next_checkpoint < options.checkpoints_percent.size() &&
          j >= CheckpointStep(next_checkpoint)) {
        MicroAnalysis(options.checkpoints_percent[next_checkpoint], force);
        ++next_checkpoint;
        WriteCurve();
        WriteCheckpoint();
      }
      Notify(static_cast<double>(j) / static_cast<double>(compress_steps));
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

  double KineticEnergy() const {
    const EnergyReport e = scene.Energy();
    return e.kinetic_translational + e.kinetic_rotational;
  }

  void WriteCurve() const {
    WriteFileAtomically(run / "pressure_strain.csv", [this](std::ostream& out) {
      out << "strain_percent,penetration_mm,pressure_kPa,plate_force_N,kinetic_energy_J,"
             "unbalanced_force_ratio,contacts,plate_contacts,inertial_number,floor_force_N,"
             "time_s,step\n";
      for (const auto& r : rows) {
        const std::string inertial = r[8] >= 0.0 ? fmt::format("{:.6g}", r[8]) : std::string();
        out << fmt::format(
            "{:.6f},{:.6f},{:.9g},{:.9g},{:.9g},{:.6g},{:.0f},{:.0f},{},{:.9g},"
            "{:.9g},{:.0f}\n",
            r[0],
            r[1],
            r[2],
            r[3],
            r[4],
            r[5],
            r[6],
            r[7],
            inertial,
            r[9],
            r[10],
            r[11]);
      }
    });
  }

  void EndStage(Stage next) {
    stage = next;
    stage_start_time_s = scene.time_s();
    if (next != Stage::kDone) WriteCheckpoint();
  }

  // --- restart files -------------------------------------------------------------------------

  fs::path CheckpointDir() const { return run / "checkpoint"; }

  json DriverState() const {
    std::ostringstream rng_state;
    rng_state << rng;
    json j;
    j["format_version"] = kDriverFormatVersion;
    j["library"] = LibraryFingerprint();
    j["options"] = OptionsFingerprint();
    j["stage"] = static_cast<int>(stage);
    j["rng"] = rng_state.str();
    j["target_volume_m3"] = target_volume_m3;
    j["rained_volume_m3"] = rained_volume_m3;
    j["round"] = round;
    j["batch_start_time_s"] = batch_start_time_s;
    j["batch_bottom_m"] = batch_bottom_m;
    j["batch_in_air"] = batch_in_air;
    j["pending_template"] = pending_template;
    j["pending_scale"] = pending_scale;
    j["stage_start_time_s"] = stage_start_time_s;
    j["lid"] = lid;
    j["lid_steps_left"] = lid_steps_left;
    j["lid_velocity_m_s"] = lid_velocity_m_s;
    j["lid_wait_chunks"] = lid_wait_chunks;
    j["lid_peak_pressure_Pa"] = lid_peak_pressure_Pa;
    j["plate_pebbles"] = plate_pebbles;
    j["floor_share_max"] = floor_share_max;
    j["floor_share_strain_percent"] = floor_share_strain_percent;
    j["test_max_overlap_fraction"] = test_max_overlap_fraction;
    j["first_contact_penetration_m"] = first_contact_penetration_m;
    j["floor_force_at_rest"] = floor_force_at_rest;
    j["plate"] = plate;
    j["plate_start_z_m"] = plate_start_z_m;
    j["compress_start_step"] = compress_start_step;
    j["compress_steps"] = compress_steps;
    j["record_steps"] = record_steps;
    j["next_checkpoint"] = next_checkpoint;
    // Row by row (gcc 12 warns of a null dereference inside nlohmann's array-of-arrays path).
    json rows_json = json::array();
    for (const auto& r : rows) {
      json row = json::array();
      for (double x : r) row.push_back(x);
      rows_json.push_back(std::move(row));
    }
    j["rows"] = std::move(rows_json);
    json t = json::array();
    for (const auto& s : table) t.push_back(ToJson(s));
    j["table"] = t;
    j["specimen"] = ToJson(specimen);
    j["dt_soft"] = dt_soft;
    j["dt_test"] = dt_test;
    j["warnings"] = warnings;
    return j;
  }

  void LoadDriverState(const json& j, const fs::path& file) {
    if (j.value("format_version", 0) != kDriverFormatVersion) {
      throw Error::BadField(
          file.string(), "format_version", fmt::format("expected {}", kDriverFormatVersion));
    }
    if (j.at("library") != LibraryFingerprint()) {
      throw Error::BadField(file.string(),
                            "library",
                            "the checkpoint was written for another clump library (templates "
                            "differ); resume with the library the run started with");
    }
    if (j.at("options") != OptionsFingerprint()) {
      throw Error::BadField(file.string(),
                            "options",
                            "the checkpoint was written with another configuration; resume "
                            "with the run's own config.toml");
    }
    const int stage_number = j.at("stage").get<int>();
    if (stage_number < 0 || stage_number > static_cast<int>(Stage::kDone)) {
      throw Error::BadField(file.string(),
                            "stage",
                            fmt::format("{}: expected a stage number in [0, {}]",
                                        stage_number,
                                        static_cast<int>(Stage::kDone)));
    }
    stage = static_cast<Stage>(stage_number);
    std::istringstream rng_state(j.at("rng").get<std::string>());
    rng_state >> rng;
    target_volume_m3 = j.at("target_volume_m3");
    rained_volume_m3 = j.at("rained_volume_m3");
    round = j.at("round");
    batch_start_time_s = j.at("batch_start_time_s");
    batch_bottom_m = j.at("batch_bottom_m");
    batch_in_air = j.at("batch_in_air");
    pending_template = j.at("pending_template");
    pending_scale = j.at("pending_scale");
    stage_start_time_s = j.at("stage_start_time_s");
    lid = j.at("lid");
    lid_steps_left = j.at("lid_steps_left");
    lid_velocity_m_s = j.at("lid_velocity_m_s");
    lid_wait_chunks = j.at("lid_wait_chunks");
    lid_peak_pressure_Pa = j.at("lid_peak_pressure_Pa");
    plate_pebbles = j.at("plate_pebbles");
    floor_share_max = j.at("floor_share_max");
    floor_share_strain_percent = j.at("floor_share_strain_percent");
    test_max_overlap_fraction = j.at("test_max_overlap_fraction");
    first_contact_penetration_m = j.at("first_contact_penetration_m");
    floor_force_at_rest = j.at("floor_force_at_rest").get<std::vector<double>>();
    plate = j.at("plate");
    plate_start_z_m = j.at("plate_start_z_m");
    compress_start_step = j.at("compress_start_step");
    compress_steps = j.at("compress_steps");
    record_steps = j.at("record_steps");
    next_checkpoint = j.at("next_checkpoint");
    rows = j.at("rows").get<std::vector<std::array<double, 12>>>();
    table.clear();
    for (const auto& t : j.at("table")) table.push_back(ContactForceSummaryFromJson(t));
    specimen = SpecimenFromJson(j.at("specimen"));
    dt_soft = j.at("dt_soft");
    dt_test = j.at("dt_test");
    warnings = j.at("warnings").get<std::vector<std::string>>();
  }

  json LibraryFingerprint() const {
    json ids = json::array();
    for (const auto& t : library->clumps) {
      ids.push_back({t.id, t.spheres.size(), t.volume_m3});
    }
    return ids;
  }

  json OptionsFingerprint() const {
    // Everything that decides the physics; the checkpoint cadence and outputs may change.
    const auto& o = options;
    return json{o.seed,
                o.container_length_m,
                o.container_width_m,
                o.container_height_m,
                o.layer_thickness_m,
                o.size_ratio,
                static_cast<int>(o.draw),
                static_cast<int>(o.levelling),
                o.lid_speed_m_s,
                o.lid_max_pressure_kPa,
                o.deposition_surface_margin_diameters,
                o.validity_plate_pebbles_strain_percent,
                o.size_diameters_mm,
                o.size_mass_fractions,
                o.plate_length_m,
                o.plate_width_m,
                o.plate_thickness_m,
                o.plate_speed_mm_per_min,
                o.final_strain_percent,
                o.density_kg_m3,
                o.kn_N_per_m,
                o.ks_N_per_m,
                o.friction,
                o.wall_friction,
                o.local_damping,
                o.deposition_friction,
                o.deposition_wall_friction,
                o.deposition_stiffness_factor,
                o.deposition_region_height_m,
                o.deposition_gap_m,
                o.deposition_porosity_guess,
                o.deposition_overfill,
                o.deposition_max_rounds,
                o.deposition_max_batch_time_s,
                o.settle_max_unbalanced_ratio,
                o.settle_test_max_unbalanced_ratio,
                o.settle_max_kinetic_energy_J_per_kg,
                o.settle_max_time_s,
                o.checkpoints_percent,
                o.record_every_percent,
                o.time_step_fraction,
                o.skin_fraction};
  }

  // Scene and driver state go into a new folder that replaces the old one by renames, so a kill
  // at any moment leaves one complete checkpoint (checkpoint/ or, between the renames,
  // checkpoint.old/).
  void WriteCheckpoint() {
    const fs::path dir = CheckpointDir();
    const fs::path fresh = run / "checkpoint.new";
    const fs::path old = run / "checkpoint.old";
    fs::remove_all(fresh);
    fs::create_directories(fresh);
    scene.WriteCheckpoint(fresh / "scene.bin");
    WriteTextAtomically(fresh / "driver.json", DriverState().dump(1));
    fs::remove_all(old);
    if (fs::exists(dir)) fs::rename(dir, old);
    fs::rename(fresh, dir);
    fs::remove_all(old);
    last_checkpoint_wall = std::chrono::steady_clock::now();
    last_checkpoint_step = scene.step_count();
  }

  void MaybeCheckpoint() {
    const bool by_steps =
        options.checkpoint_every_steps > 0 &&
        scene.step_count() - last_checkpoint_step >= options.checkpoint_every_steps;
    if (by_steps || SecondsSince(last_checkpoint_wall) >= options.checkpoint_interval_s) {
      WriteCheckpoint();
    }
  }

  void ReadCheckpoint() {
    fs::path dir = CheckpointDir();
    if (!fs::exists(dir / "driver.json") && fs::exists(run / "checkpoint.old" / "driver.json")) {
      dir = run / "checkpoint.old";
    }
    const fs::path driver = dir / "driver.json";
    std::ifstream in(driver);
    if (!in) {
      throw Error::BadFile(run.string(),
                           "holds no restart files (checkpoint/driver.json): "
                           "nothing to resume");
    }
    json j;
    try {
      j = json::parse(in);
    } catch (const json::exception& e) {
      throw Error::BadFile(driver.string(), fmt::format("not valid JSON: {}", e.what()));
    }
    LoadDriverState(j, driver);
    scene = Scene::ReadCheckpoint(dir / "scene.bin", MakeSceneOptions());
    last_checkpoint_step = scene.step_count();
  }

  CompressionTestSummary Summary() const {
    CompressionTestSummary s;
    s.specimen = specimen;
    // The inertial number of the second half of the test, from its mean pressure (rows are
    // noisy: one row with the plate momentarily free would read as a fast flow).
    double pressure_sum = 0.0;
    int second_half = 0;
    for (const auto& r : rows) {
      s.peak_pressure_kPa = std::max(s.peak_pressure_kPa, r[2]);
      if (r[0] >= 0.5 * options.final_strain_percent) {
        pressure_sum += 1e3 * r[2];
        ++second_half;
      }
    }
    if (!rows.empty()) s.final_pressure_kPa = rows.back()[2];
    const double mean_pressure = second_half > 0 ? pressure_sum / second_half : 0.0;
    s.inertial_number = mean_pressure > 0.0
                            ? PlateSpeed() / options.layer_thickness_m * MeanDiameter() *
                                  std::sqrt(options.density_kg_m3 / mean_pressure)
                            : std::numeric_limits<double>::infinity();
    s.quasi_static = s.inertial_number <= options.max_inertial_number;
    s.time_step_deposition_s = dt_soft;
    s.time_step_test_s = dt_test;
    s.steps = scene.step_count();
    s.warnings = warnings;
    if (!s.quasi_static) {
      s.warnings.push_back(fmt::format(
          "the test was not quasi-static: inertial number {:.3g} over the second half, at a "
          "mean pressure of {:.3g} kPa and {} mm/min (limit compression.max_inertial_number = "
          "{}); the curve carries inertia as well as the bed's resistance: lower "
          "plate.speed_mm_per_min",
          s.inertial_number,
          1e-3 * mean_pressure,
          options.plate_speed_mm_per_min,
          options.max_inertial_number));
    }
    s.timings_s = timings;
    s.plate_pebbles = plate_pebbles;
    s.floor_pebble_share_max = floor_share_max;
    s.floor_pebble_share_strain_percent = floor_share_strain_percent;
    s.max_overlap_fraction = test_max_overlap_fraction;
    s.first_contact_penetration_mm =
        first_contact_penetration_m >= 0.0 ? 1e3 * first_contact_penetration_m : -1.0;
    const auto& o = options;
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
      s.invalid_reasons.push_back(fmt::format(
          "overlaps reached {:.3g} of the smaller radius during the test "
          "(validity.max_overlap_fraction = {}): the springs are too soft for this load",
          test_max_overlap_fraction,
          o.validity_max_overlap_fraction));
    }
    if (!s.quasi_static) {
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
        o.levelling == Levelling::kLid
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
        fmt::format("pebble-wall and pebble-plate friction {} (fixed: not moved by "
                    "material.friction), stiffness as between pebbles",
                    o.wall_friction),
        fmt::format("the specimen was made with friction {} between pebbles and {} at the walls; "
                    "the test's ({}, {}) was set before the last settle",
                    o.deposition_friction,
                    o.deposition_wall_friction,
                    o.friction,
                    o.wall_friction),
        o.levelling == Levelling::kLid
            ? fmt::format("the plate's zero is the levelled surface, the layer height {} m (or "
                          "the highest sphere under the footprint where it stands higher: {:.2f} "
                          "mm above the layer here); the first contact came {:.2f} mm below the "
                          "zero; strain = penetration / layer thickness",
                          o.layer_thickness_m,
                          1e3 * (plate_start_z_m - o.layer_thickness_m),
                          s.first_contact_penetration_mm)
            : "the plate starts with its bottom face on the highest sphere under its footprint; "
              "strain = penetration / layer thickness (the configured one)",
        fmt::format("validity: at least {} pebbles on the plate at {} % strain; no pebble whose "
                    "floor force rises by more than {} of the plate force (a column); overlaps "
                    "under {} of the smaller radius; inertial number under {}",
                    o.validity_min_plate_pebbles,
                    o.validity_plate_pebbles_strain_percent,
                    o.validity_max_floor_pebble_share,
                    o.validity_max_overlap_fraction,
                    o.max_inertial_number),
        fmt::format("pressure is the mean vertical plate force over each row's {} steps, divided "
                    "by the plate area",
                    record_steps),
        "contact statistics count every sphere-sphere contact between different clumps "
        "(walls and plate excluded)",
        fmt::format("inertial number I = (v / layer) d_mean sqrt(density / pressure), d_mean = "
                    "{:.4g} m, volume-equivalent",
                    MeanDiameter()),
    };
    return s;
  }
};

CompressionTest::CompressionTest(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
CompressionTest::~CompressionTest() = default;
CompressionTest::CompressionTest(CompressionTest&&) noexcept = default;
CompressionTest& CompressionTest::operator=(CompressionTest&&) noexcept = default;

CompressionTest::CompressionTest(const CompressionTestOptions& options,
                                 const clump::Library& library,
                                 fs::path run_folder,
                                 CompressionTestHooks hooks)
    : impl_(std::make_unique<Impl>()) {
  if (library.clumps.empty()) {
    throw Error::BadFile(library.folder.string(), "holds no readable clump template");
  }
  Impl& m = *impl_;
  m.options = options;
  m.library = &library;
  m.run = std::move(run_folder);
  m.hooks = std::move(hooks);
  fs::create_directories(m.run);
  m.BuildEmptyScene();
  m.target_volume_m3 =
      m.options.deposition_overfill * m.BulkVolume() * (1.0 - m.options.deposition_porosity_guess);
}

CompressionTest CompressionTest::Resume(const CompressionTestOptions& options,
                                        const clump::Library& library,
                                        fs::path run_folder,
                                        CompressionTestHooks hooks) {
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  impl->library = &library;
  impl->run = std::move(run_folder);
  impl->hooks = std::move(hooks);
  impl->ReadCheckpoint();
  return CompressionTest(std::move(impl));
}

bool CompressionTest::HasCheckpoint(const fs::path& run_folder) {
  return fs::exists(run_folder / "checkpoint" / "driver.json") ||
         fs::exists(run_folder / "checkpoint.old" / "driver.json");
}

CompressionTestSummary CompressionTest::Run() {
  Impl& m = *impl_;
  // A new run's restart files before its first step: a run stopped at any step, even before
  // its first stage ends, resumes (from the start) and gives the bits of one never stopped.
  if (m.scene.step_count() == 0 && m.stage == Stage::kRain && m.scene.num_clumps() == 0) {
    m.WriteCheckpoint();
  }
  while (m.stage != Stage::kDone) {
    const auto start = std::chrono::steady_clock::now();
    const Stage stage = m.stage;
    switch (stage) {
      case Stage::kRain:
        if (m.dt_soft == 0.0 && m.scene.num_clumps() == 0) {
          m.InsertBatch();
          m.dt_soft = m.options.time_step_fraction * m.scene.CriticalTimeStep();
          m.scene.SetTimeStep(m.dt_soft);
        }
        m.RunRain();
        break;
      case Stage::kSettleSoft:
        m.RunSettle(Stage::kLevel);
        break;
      case Stage::kLevel:
        m.RunLevel();
        break;
      case Stage::kLidDown:
        m.RunLidDown();
        break;
      case Stage::kSettleLid:
        m.RunSettle(Stage::kSettleLevelled);
        break;
      case Stage::kSettleLevelled:
        m.RunSettle(Stage::kStiffen);
        break;
      case Stage::kStiffen:
        m.RunStiffen();
        break;
      case Stage::kSettleStiff:
        m.RunSettle(Stage::kCompress);
        break;
      case Stage::kCompress:
        m.RunCompression();
        break;
      case Stage::kDone:
        break;
    }
    // One entry per stage, in the order they first ran: the rounds of rain and levelling add
    // to their stage's time.
    const std::string name(StageName(stage));
    const auto same = std::find_if(
        m.timings.begin(), m.timings.end(), [&name](const auto& t) { return t.first == name; });
    if (same != m.timings.end()) {
      same->second += SecondsSince(start);
    } else {
      m.timings.emplace_back(name, SecondsSince(start));
    }
  }
  const CompressionTestSummary summary = m.Summary();
  WriteTextAtomically(m.run / "specimen.json", ToJson(summary.specimen).dump(2) + "\n");
  return summary;
}

}  // namespace pebbledem::solver
