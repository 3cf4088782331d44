#pragma once
// Three scaled views (the vision stage's PebbleContours) to a multi-sphere clump template.
//
// Both builders share the first steps: eq. (1) is fitted to each view's upper and lower curve
// (contour_fit.h); the fitted outlines are placed in one body frame (X length, Y width, Z height,
// each view centred on its extents) with the flips that make the views agree (below); and the
// result is streamlined and measured the same way.
//
// kThreeView, the paper's section 2.1: circles fill the left view by eqs. (2)-(4); that slice of
// spheres at X = 0 is replicated at the abscissae of the front view's circles, each copy scaled
// so its height follows the front contour at that X (radii and Z) and its width the top contour
// (Y). The paper leaves open how a circle's radius follows both contours; here it follows the
// front one (its height), and is then cut to the largest circle about the same centre that stays
// inside each of the three silhouettes, so no projection spills over its view (without the cut
// the end slices overshoot the length by up to a tenth). Redundant spheres are then dropped and
// the rest reduced to the target count (streamlining).
//
// kVisualHull, not in the paper: the visual hull of the three fitted silhouettes on a voxel grid,
// its Euclidean distance transform, and spheres placed greedily, largest inscribed first, each
// centred on the deepest voxel not yet covered, until the target count or until the spheres hold
// the volume of the paper's scaled-section solid (the hull itself overestimates a rounded pebble:
// by 12 % for an ellipsoid, the tricylinder ratio).
//
// Views and directions: a photo does not say which end is which once a view is turned upright.
// The front view fixes +X and +Z. The top view's X sense is the one whose width profile along X
// best matches the front view's height profile (a pebble is thick where it is wide); +Y is the top
// view's upward. The left view's Y sense is matched against the top view's length profile along
// Y, its Z sense against the front view's length profile along Z. A mirrored photograph gives the
// same clump.

#include <array>
#include <optional>

#include <Eigen/Core>
#include <string>
#include <string_view>
#include <vector>

#include "pebbledem/clump/clump.h"
#include "pebbledem/core/enum_names.h"
#include "pebbledem/geometry/contour_fit.h"
#include "pebbledem/geometry/mesh.h"
#include "pebbledem/vision/contour_types.h"

namespace pebbledem::geometry {

enum class Builder { kThreeView, kVisualHull };
inline constexpr EnumNames<Builder, 2> kBuilderNames{
    "clump builder",
    {{{Builder::kThreeView, "three-view"}, {Builder::kVisualHull, "visual-hull"}}}};
std::string_view ToString(Builder builder);        // "three-view", "visual-hull"
Builder BuilderFromString(std::string_view name);  // throws pebbledem::Error

struct ClumpBuilderOptions {
  Builder builder = Builder::kThreeView;
  ContourFitOptions fit;
  int circles_front = 24;   // n of eq. (2) in the front view: slices along X (n - 1 of them)
  int circles_left = 12;    // n of eq. (2) in the left view: spheres per slice (n - 1)
  int target_spheres = 40;  // the streamlined count (both builders)
  // Streamlining stops before the union has lost more than this share of its volume.
  double volume_tolerance = 0.03;
  int voxels_along_length = 120;  // resolution of the hull, the union's mass properties, IoU
  std::vector<int> table_counts = {5, 10, 20, 40, 80};  // rows of the count-versus-error table

  void Validate() const;  // throws pebbledem::Error naming the field and bound
};

struct HalfContourFit {
  ContourFit fit;
  double rmse_mm = 0.0;
};

struct ViewFits {
  HalfContourFit upper;
  HalfContourFit lower;
};

struct CountRow {
  int spheres = 0;
  double volume_mm3 = 0.0;
  double volume_error_vs_hull = 0.0;     // (V - V_hull) / V_hull
  double volume_error_vs_section = 0.0;  // against the scaled-section solid's volume
  std::array<double, 3> iou{};           // front, left, top
};

struct ClumpBuildSummary {
  Builder builder = Builder::kThreeView;
  std::array<ViewFits, 3> fits;  // indexed by vision::View
  bool top_x_flipped = false;    // the top view's X runs against the front view's
  bool left_y_flipped = false;   // the left view's Y runs against the top view's
  bool left_z_flipped = false;   // the left view's Z runs against the front view's
  int spheres_before = 0;        // before streamlining
  int spheres_after = 0;
  double volume_mm3 = 0.0;          // the union of the spheres
  double hull_volume_mm3 = 0.0;     // the visual hull of the fitted silhouettes
  double section_volume_mm3 = 0.0;  // the scaled-section solid (the paper's construction)
  std::array<double, 3> iou{};      // clump projection vs the view's detected silhouette
  std::vector<CountRow> table;      // sphere count against volume error and IoU
  std::vector<std::string> flags;   // half-contours the polynomial does not follow
  // For drawing: the detected silhouettes in the build frame (front X-Z, left Y-Z, top X-Y, mm)
  // and the clump's spheres there (x, y, z, r in mm), before the move to the principal frame.
  std::array<std::vector<Eigen::Vector2d>, 3> silhouettes_mm;
  std::vector<Eigen::Vector4d> spheres_mm;
  // The body frame in the build frame: the union's centroid (mm) and principal axes (columns).
  Eigen::Vector3d centroid_mm = Eigen::Vector3d::Zero();
  Eigen::Matrix3d principal_axes = Eigen::Matrix3d::Identity();
  // Target surfaces in the body frame, mm, for validation.h: the visual hull's voxel faces, and
  // for a mesh import the imported surface with its volume.
  TriangleMesh visual_hull_surface_mm;
  TriangleMesh truth_surface_mm;
  std::optional<double> truth_volume_mm3;

  std::string BriefReport() const;
};

struct ClumpBuild {
  clump::ClumpTemplate clump;
  ClumpBuildSummary summary;
};

// Throws pebbledem::Error for contours that cannot make a clump (a view with no width).
ClumpBuild BuildClump(const vision::PebbleContours& contours, const ClumpBuilderOptions& options);

// A clump from a closed triangle mesh in mm (a 3D scan of a pebble, say), with the visual-hull
// builder's sphere placement inscribed in the solid itself: the mesh is moved to its own
// centroid and principal axes (X the longest), voxelised at options.voxels_along_length, and
// filled with options.target_spheres spheres; its three orthographic silhouettes and their
// visual hull give the same validation figures as photographs do, and the mesh is the truth.
// `source` names the file in messages. Throws pebbledem::Error for a mesh that is not closed
// or has no volume.
ClumpBuild BuildClumpFromMesh(const TriangleMesh& mesh_mm,
                              const std::string& id,
                              const std::string& source,
                              const ClumpBuilderOptions& options);

// An SVG figure of a built clump: for each view, the detected silhouette (outline) and the
// spheres' projections (discs), with the view's IoU, so a person checks a clump at a glance.
std::string ClumpFigureSvg(const ClumpBuild& build);

}  // namespace pebbledem::geometry
