#pragma once
// Validation of a built clump against its target shape, with pass/warn thresholds: the CGAL
// mesh of the union of its spheres (closed, free of self-intersection, its volume against the
// union's exact volume), shape descriptors, the volume against the visual hull and against the
// truth where known, silhouette IoU per view, and the Hausdorff distance from the clump's
// surface to the visual hull's (and to an imported mesh).

#include <optional>
#include <string>

#include "pebbledem/clump/clump.h"
#include "pebbledem/geometry/clump_builder.h"
#include "pebbledem/geometry/mesh.h"

namespace pebbledem::geometry {

struct ValidationOptions {
  int mesh_subdivisions = 2;  // CGAL union-of-balls refinements (2: ~28k triangles per pebble)
  double min_silhouette_iou = 0.95;  // every view
  // The clump against the visual hull of its silhouettes. The hull holds more than a rounded
  // pebble (12 % more for an ellipsoid): a clump well under it is expected, one over it is not.
  double max_volume_excess_vs_visual_hull = 0.02;
  double max_volume_deficit_vs_visual_hull = 0.25;
  double max_volume_error_vs_truth = 0.05;  // |V / V_true - 1|, where the truth is known
  // Hausdorff distance over the clump's length. To the visual hull it includes the hull's own
  // corners (about 0.07 L for an ellipsoid seen along its axes).
  double max_hausdorff_to_visual_hull_over_length = 0.12;
  double max_hausdorff_to_truth_over_length = 0.05;
  // The mesh's volume against the union's exact volume (an inscribed mesh is a little under).
  double max_mesh_volume_error = 0.03;

  void Validate() const;  // throws pebbledem::Error naming the field and bound
};

// Each check's verdict on a validated clump (ValidateClump's figures) against `options`: the one
// judgement that ValidateClump's warnings and the library's validation.csv flags both state.
struct ValidationVerdict {
  bool silhouette_iou = true;  // every view's IoU at least min_silhouette_iou
  bool visual_hull = true;     // the volume within the excess and deficit against the hull
  bool truth = true;           // |volume error| against the truth within its limit (or no truth)
  bool hausdorff = true;       // to the visual hull and to an imported mesh, where measured
  bool mesh = true;            // closed, not self-intersecting, its volume within its limit
};
ValidationVerdict JudgeValidation(const clump::ClumpTemplate& clump,
                                  const ValidationOptions& options);

// Meshes the clump's union of spheres in its body frame (metres), measures and checks it, and
// fills build.clump.validation: mesh, shape, Hausdorff distances, volume against the truth
// (`truth_volume_mm3`, or the summary's for a mesh import), status and warnings. Returns the
// mesh, for export.
TriangleMesh ValidateClump(ClumpBuild& build,
                           const ValidationOptions& options,
                           std::optional<double> truth_volume_mm3 = std::nullopt);

}  // namespace pebbledem::geometry
