#pragma once
// Scenes shared by the solver's fast and slow tests.

#include <cmath>

#include "pebbledem/clump/clump.h"
#include "pebbledem/solver/compression_config.h"
#include "pebbledem/solver/scene.h"

namespace pebbledem::solver {

using Eigen::Vector3d;

// Touching spheres of radius r at (+-r, 0, 0): the union is the sum, so these are exact.
inline clump::ClumpTemplate Dumbbell(double r) {
  clump::ClumpTemplate t = clump::MakeSingleSphere("dumbbell", r);
  const double v1 = t.volume_m3;
  t.spheres = {{Vector3d(-r, 0, 0), r}, {Vector3d(r, 0, 0), r}};
  t.volume_m3 = 2 * v1;
  t.inertia_over_density_m5 = Vector3d(0.8 * v1 * r * r, 2.8 * v1 * r * r, 2.8 * v1 * r * r);
  return t;
}

// Clumps in a lattice above a box of four walls and a floor, at rest or thrown at `speed`.
inline Scene DroppedBed(const SceneOptions& o,
                        const clump::ClumpTemplate& tmpl,
                        int per_side,
                        int layers,
                        double speed = 0.0) {
  Scene scene(o);
  const double half = 0.05;
  scene.AddPlane(Vector3d::Zero(), Vector3d::UnitZ());
  scene.AddPlane(Vector3d(-half, 0, 0), Vector3d::UnitX());
  scene.AddPlane(Vector3d(half, 0, 0), -Vector3d::UnitX());
  scene.AddPlane(Vector3d(0, -half, 0), Vector3d::UnitY());
  scene.AddPlane(Vector3d(0, half, 0), -Vector3d::UnitY());
  const int t = scene.AddTemplate(tmpl);
  const double pitch = 2.0 * half / per_side;
  const double reach = tmpl.BoundingRadius();
  int n = 0;
  for (int k = 0; k < layers; ++k) {
    for (int j = 0; j < per_side; ++j) {
      for (int i = 0; i < per_side; ++i, ++n) {
        const Eigen::Quaterniond q(
            Eigen::AngleAxisd(0.7 * n, Vector3d(1, 0.3 * n, 0.5).normalized()));
        scene.AddClump({.template_index = t,
                        .position = Vector3d(-half + pitch * (i + 0.5 + 0.003 * (n % 7)),
                                             -half + pitch * (j + 0.5),
                                             reach + 0.002 + k * (2 * reach + 0.004)),
                        .orientation = q,
                        .velocity = speed * Vector3d(std::sin(n), std::cos(n), -1.0)});
      }
    }
  }
  return scene;
}

// A ball and two dumbbells of touching spheres (exact mass properties), 9-18 mm long.
inline clump::Library SmallLibrary() {
  clump::Library lib;
  lib.folder = "in-memory";
  lib.clumps.push_back(clump::MakeSingleSphere("ball", 0.005));
  clump::ClumpTemplate d = Dumbbell(0.0045);
  d.id = "dumbbell";
  lib.clumps.push_back(d);
  clump::ClumpTemplate t = Dumbbell(0.004);
  t.id = "dumbbell-small";
  lib.clumps.push_back(t);
  return lib;
}

// The compression tests' small bed of SmallLibrary(): a box of 80 x 70 mm, a layer of 35 mm.
inline CompressionTestOptions SmallBed() {
  CompressionTestOptions o;
  o.library = "in-memory";
  o.seed = 11;
  o.container_length_m = 0.08;
  o.container_width_m = 0.07;
  o.container_height_m = 0.07;
  o.layer_thickness_m = 0.035;
  o.plate_length_m = 0.05;
  o.plate_width_m = 0.045;
  o.plate_thickness_m = 0.005;
  // Deeper than the paper's 5.65 %: the pebbles here are a third of the layer, and the plate
  // must go past the seating on the few highest ones.
  o.final_strain_percent = 15.0;
  o.checkpoints_percent = {0.0, 5.0, 10.0, 15.0};
  // Ten times softer than the paper's springs (same kn : ks): a longer step, a test in seconds.
  o.kn_N_per_m = 4.8e5;
  o.ks_N_per_m = 2.4e6;
  o.plate_speed_mm_per_min = 3000.0;
  o.deposition_region_height_m = 0.03;
  o.record_every_percent = 0.05;
  o.write_vtk = false;
  return o;
}

}  // namespace pebbledem::solver
