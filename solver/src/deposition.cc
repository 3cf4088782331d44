// Rain: clumps drawn from the library, inserted without overlap above the bed, falling.

#include "compression_driver.h"

namespace pebbledem::solver {

// One clump's template and scale, as the config's draw says.
std::pair<int, double> CompressionTest::Impl::Draw() {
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
      t, options.size_ratio * d / EquivalentDiameter(library->clumps[static_cast<std::size_t>(t)])};
}

LargestClump FindLargestClump(const CompressionTestOptions& options,
                              const clump::Library& library) {
  LargestClump largest;
  const auto consider = [&largest](std::size_t t, double d) {
    if (d > largest.diameter_m) largest = {static_cast<int>(t), d};
  };
  for (std::size_t t = 0; t < library.clumps.size(); ++t) {
    const double bounding = 2.0 * library.clumps[t].BoundingRadius();
    if (options.draw == DrawMode::kTable) {
      for (double class_mm : options.size_diameters_mm) {
        consider(t,
                 options.size_ratio * 1e-3 * class_mm / EquivalentDiameter(library.clumps[t]) *
                     bounding);
      }
    } else {
      consider(t, options.size_ratio * bounding);
    }
  }
  return largest;
}

std::string ClumpsBeyondContainer(const CompressionTestOptions& options,
                                  const clump::Library& library) {
  const LargestClump largest = FindLargestClump(options, library);
  const double narrowest = std::min(options.container_length_m, options.container_width_m);
  if (largest.template_index < 0 || largest.diameter_m < narrowest) return "";
  return fmt::format(
      "specimen.size_ratio = {}: expected less than {:.3g}, so that the largest clump the draw "
      "makes (template '{}', {:.1f} mm across) is narrower than the container "
      "(container.length_m = {}, container.width_m = {})",
      options.size_ratio,
      options.size_ratio * narrowest / largest.diameter_m,
      library.clumps[static_cast<std::size_t>(largest.template_index)].id,
      1e3 * largest.diameter_m,
      options.container_length_m,
      options.container_width_m);
}

// The largest clump the draw can produce (bounding diameter, m).
double CompressionTest::Impl::LargestClumpDiameter() const {
  return FindLargestClump(options, *library).diameter_m;
}

// The insertion layer's thickness: deposition.region_height_m, or 1.25 x the largest clump
// where that does not fit in it (large size ratios).
double CompressionTest::Impl::RegionHeight() const {
  const double largest = LargestClumpDiameter();
  return largest <= options.deposition_region_height_m ? options.deposition_region_height_m
                                                       : 1.25 * largest;
}

// Fills the insertion layer above the bed with clumps that overlap neither each other nor
// anything already there (bounding spheres), until the round's volume is rained or the layer
// is full. Returns the number inserted.
int CompressionTest::Impl::InsertBatch() {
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
    const double volume = tmpl.volume_m3 * scale * scale * scale;
    // A target porosity's mass: the clump that brings the volume nearest the target is the
    // last (the rain ends on an empty batch).
    if (options.target_porosity > 0.0 && rained_volume_m3 + 0.5 * volume > target_volume_m3) {
      break;
    }
    if (2.0 * r >= std::min(L, W) || 2.0 * r > height) {
      throw Error(
          fmt::format("clump template '{}' at scale {:.3g} is {:.1f} mm across: too large for the "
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
    rained_volume_m3 += volume;
    ++inserted;
  }
  batch_bottom_m = bottom;
  batch_start_time_s = scene.time_s();
  batch_in_air = inserted > 0;
  return inserted;
}

// The highest clump centroid: the batch has fallen when it is below the batch's layer.
double CompressionTest::Impl::HighestCentroid() const {
  double z = -std::numeric_limits<double>::infinity();
  for (int c = 0; c < scene.num_clumps(); ++c) z = std::max(z, scene.clump(c).position.z());
  return z;
}

double CompressionTest::Impl::MaxSpeed() const {
  double v = 0.0;
  for (int c = 0; c < scene.num_clumps(); ++c) v = std::max(v, scene.clump(c).velocity.norm());
  return v;
}

void CompressionTest::Impl::RunRain() {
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

}  // namespace pebbledem::solver
