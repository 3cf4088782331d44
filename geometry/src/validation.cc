#include "pebbledem/geometry/validation.h"

#include <cmath>
#include <numbers>
#include <optional>

#include <fmt/format.h>

#include "pebbledem/core/error.h"

namespace pebbledem::geometry {

namespace {

// The checks, each in one place: JudgeValidation's flags and ValidateClump's warnings.
bool IouPasses(double iou, const ValidationOptions& o) {
  return iou >= o.min_silhouette_iou;
}
bool HullPasses(double error, const ValidationOptions& o) {
  return error <= o.max_volume_excess_vs_visual_hull &&
         error >= -o.max_volume_deficit_vs_visual_hull;
}
bool TruthPasses(double error, const ValidationOptions& o) {
  return std::abs(error) <= o.max_volume_error_vs_truth;
}
bool HausdorffPasses(const std::optional<double>& distance_mm, double over_length, double length) {
  return !distance_mm || *distance_mm <= over_length * length;
}
bool MeshVolumePasses(double error, const ValidationOptions& o) {
  return std::abs(error) <= o.max_mesh_volume_error;
}
double MeshVolumeError(const clump::ClumpTemplate& c, const clump::MeshCheck& mesh) {
  return mesh.volume_m3 / c.volume_m3 - 1.0;
}

}  // namespace

ValidationVerdict JudgeValidation(const clump::ClumpTemplate& c, const ValidationOptions& o) {
  ValidationVerdict verdict;
  if (!c.validation) return verdict;
  const clump::Validation& v = *c.validation;
  verdict.silhouette_iou = IouPasses(v.silhouette_iou_front, o) &&
                           IouPasses(v.silhouette_iou_left, o) &&
                           IouPasses(v.silhouette_iou_top, o);
  verdict.visual_hull = HullPasses(v.volume_error_vs_visual_hull, o);
  verdict.truth = !v.volume_error_vs_truth || TruthPasses(*v.volume_error_vs_truth, o);
  const double length = c.dimensions_mm.length;
  verdict.hausdorff =
      HausdorffPasses(
          v.hausdorff_to_visual_hull_mm, o.max_hausdorff_to_visual_hull_over_length, length) &&
      HausdorffPasses(v.hausdorff_to_truth_mm, o.max_hausdorff_to_truth_over_length, length);
  const clump::MeshCheck mesh = v.mesh.value_or(clump::MeshCheck{});
  verdict.mesh =
      mesh.closed && !mesh.self_intersecting && MeshVolumePasses(MeshVolumeError(c, mesh), o);
  return verdict;
}

void ValidationOptions::Validate() const {
  auto check = [](bool ok, const char* field, double value, const char* expected) {
    if (!ok) {
      throw Error(fmt::format("validation option {} = {}: expected {}", field, value, expected));
    }
  };
  check(mesh_subdivisions >= 0 && mesh_subdivisions <= 4,
        "mesh_subdivisions",
        mesh_subdivisions,
        "an integer in [0, 4]");
  check(min_silhouette_iou >= 0.0 && min_silhouette_iou <= 1.0,
        "min_silhouette_iou",
        min_silhouette_iou,
        "a number in [0, 1]");
  for (const auto& [field, value] :
       {std::pair{"max_volume_excess_vs_visual_hull", max_volume_excess_vs_visual_hull},
        std::pair{"max_volume_deficit_vs_visual_hull", max_volume_deficit_vs_visual_hull},
        std::pair{"max_volume_error_vs_truth", max_volume_error_vs_truth},
        std::pair{"max_hausdorff_to_visual_hull_over_length",
                  max_hausdorff_to_visual_hull_over_length},
        std::pair{"max_hausdorff_to_truth_over_length", max_hausdorff_to_truth_over_length},
        std::pair{"max_mesh_volume_error", max_mesh_volume_error}}) {
    check(value > 0.0, field, value, "a number > 0");
  }
}

TriangleMesh ValidateClump(ClumpBuild& build,
                           const ValidationOptions& o,
                           std::optional<double> truth_volume_mm3) {
  o.Validate();
  clump::ClumpTemplate& c = build.clump;
  if (!c.validation) c.validation = clump::Validation{};
  clump::Validation& v = *c.validation;
  v.warnings.clear();
  auto warn = [&](std::string line) { v.warnings.push_back(std::move(line)); };

  std::vector<Eigen::Vector4d> spheres_mm;
  for (const clump::Sphere& s : c.spheres) {
    spheres_mm.emplace_back(
        s.center.x() * 1e3, s.center.y() * 1e3, s.center.z() * 1e3, s.radius * 1e3);
  }
  const TriangleMesh mesh_mm = MeshUnionOfSpheres(spheres_mm, o.mesh_subdivisions);
  const MeshProperties p = MeasureMesh(mesh_mm);
  clump::MeshCheck check;
  check.vertices = static_cast<int>(mesh_mm.vertices.size());
  check.triangles = static_cast<int>(mesh_mm.triangles.size());
  check.closed = p.closed;
  check.self_intersecting = p.self_intersecting;
  check.volume_m3 = p.volume * 1e-9;
  check.area_m2 = p.area * 1e-6;
  v.mesh = check;
  if (!p.closed) warn("the union-of-spheres mesh is not closed");
  if (p.self_intersecting) warn("the union-of-spheres mesh intersects itself");
  const double volume_mm3 = c.volume_m3 * 1e9;
  const double mesh_error = MeshVolumeError(c, check);
  if (!MeshVolumePasses(mesh_error, o)) {
    warn(fmt::format("mesh volume {:+.2f} % against the union's exact volume (limit {:.0f} %)",
                     100.0 * mesh_error,
                     100.0 * o.max_mesh_volume_error));
  }

  // Shape: Wadell's sphericity from the exact volume and the mesh's area (a little low: the
  // inscribed mesh's area is under the union's), convexity from the mesh and its hull.
  clump::ShapeDescriptors shape;
  const clump::DimensionsMm& d = c.dimensions_mm;
  shape.elongation = d.width / d.length;
  shape.flatness = d.height / d.width;
  shape.sphericity =
      p.area > 0.0 ? std::cbrt(std::numbers::pi) * std::pow(6.0 * volume_mm3, 2.0 / 3.0) / p.area
                   : 0.0;
  shape.convexity = p.convex_hull_volume > 0.0 ? p.volume / p.convex_hull_volume : 0.0;
  v.shape = shape;

  for (const auto& [name, iou] : {std::pair{"front", v.silhouette_iou_front},
                                  std::pair{"left", v.silhouette_iou_left},
                                  std::pair{"top", v.silhouette_iou_top}}) {
    if (!IouPasses(iou, o)) {
      warn(fmt::format("silhouette IoU {:.3f} ({}) < {:.2f}", iou, name, o.min_silhouette_iou));
    }
  }
  const double e = v.volume_error_vs_visual_hull;
  if (!HullPasses(e, o)) {
    warn(fmt::format("volume {:+.1f} % against the visual hull (expected {:+.0f} % to {:+.0f} %)",
                     100.0 * e,
                     -100.0 * o.max_volume_deficit_vs_visual_hull,
                     100.0 * o.max_volume_excess_vs_visual_hull));
  }
  if (!truth_volume_mm3) truth_volume_mm3 = build.summary.truth_volume_mm3;
  if (truth_volume_mm3) {
    v.volume_error_vs_truth = volume_mm3 / *truth_volume_mm3 - 1.0;
    if (!TruthPasses(*v.volume_error_vs_truth, o)) {
      warn(fmt::format("volume {:+.1f} % against the true solid (limit {:.0f} %)",
                       100.0 * *v.volume_error_vs_truth,
                       100.0 * o.max_volume_error_vs_truth));
    }
  } else {
    v.volume_error_vs_truth.reset();
  }
  v.hausdorff_to_visual_hull_mm.reset();
  v.hausdorff_to_truth_mm.reset();
  if (!build.summary.visual_hull_surface_mm.triangles.empty()) {
    v.hausdorff_to_visual_hull_mm =
        ApproximateHausdorffDistance(mesh_mm, build.summary.visual_hull_surface_mm);
    const double limit = o.max_hausdorff_to_visual_hull_over_length * d.length;
    if (!HausdorffPasses(
            v.hausdorff_to_visual_hull_mm, o.max_hausdorff_to_visual_hull_over_length, d.length)) {
      warn(fmt::format("Hausdorff distance {:.2f} mm to the visual hull > {:.2f} mm",
                       *v.hausdorff_to_visual_hull_mm,
                       limit));
    }
  }
  if (!build.summary.truth_surface_mm.triangles.empty()) {
    v.hausdorff_to_truth_mm = ApproximateHausdorffDistance(mesh_mm, build.summary.truth_surface_mm);
    const double limit = o.max_hausdorff_to_truth_over_length * d.length;
    if (!HausdorffPasses(v.hausdorff_to_truth_mm, o.max_hausdorff_to_truth_over_length, d.length)) {
      warn(fmt::format("Hausdorff distance {:.2f} mm to the imported mesh > {:.2f} mm",
                       *v.hausdorff_to_truth_mm,
                       limit));
    }
  }
  v.status = v.warnings.empty() ? "pass" : "warn";
  return Transformed(mesh_mm, Eigen::Matrix3d::Identity() * 1e-3, Eigen::Vector3d::Zero());
}

}  // namespace pebbledem::geometry
