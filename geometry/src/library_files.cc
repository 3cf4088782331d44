// The library's files other than the clumps' own: clumps.csv, count_table.csv, the validation
// tables, the meshes and the page's preview meshes (library_build.h).
#include <algorithm>
#include <cmath>
#include <exception>
#include <sstream>

#include <fmt/format.h>

#include "pebbledem/core/atomic_file.h"
#include "pebbledem/core/error.h"
#include "pebbledem/core/parallel.h"
#include "pebbledem/geometry/library_build.h"

namespace pebbledem::geometry {
namespace fs = std::filesystem;

namespace {

std::string Flag(bool pass) {
  return pass ? "pass" : "warn";
}

std::string Optional(const std::optional<double>& v, const char* format) {
  return v ? fmt::format(fmt::runtime(format), *v) : "";
}

std::string Quoted(const std::vector<std::string>& lines) {
  std::string joined;
  for (const std::string& l : lines) joined += (joined.empty() ? "" : "; ") + l;
  std::string out = "\"";
  for (char ch : joined) out += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return out + "\"";
}

}  // namespace

double UnitScale(const std::string& unit) {
  if (unit == "m") return 1.0;
  if (unit == "mm") return 1000.0;
  throw Error(fmt::format("--unit {}: expected m or mm", unit));
}

std::string ClumpsCsv(const std::vector<clump::ClumpTemplate>& clumps) {
  std::ostringstream out;
  out << "id,builder,spheres,length_mm,width_mm,height_mm,volume_mm3,iou_front,iou_left,iou_top,"
         "volume_error_vs_visual_hull\n";
  for (const auto& c : clumps) {
    const clump::Validation v = c.validation.value_or(clump::Validation{});
    out << fmt::format("{},{},{},{:.3f},{:.3f},{:.3f},{:.1f},{:.4f},{:.4f},{:.4f},{:.4f}\n",
                       c.id,
                       c.builder,
                       c.spheres.size(),
                       c.dimensions_mm.length,
                       c.dimensions_mm.width,
                       c.dimensions_mm.height,
                       c.volume_m3 * 1e9,
                       v.silhouette_iou_front,
                       v.silhouette_iou_left,
                       v.silhouette_iou_top,
                       v.volume_error_vs_visual_hull);
  }
  return out.str();
}

std::string CountTableCsv(const std::vector<ClumpBuild>& builds) {
  std::ostringstream out;
  out << "id,builder,spheres,volume_mm3,volume_error_vs_visual_hull,"
         "volume_error_vs_scaled_sections,iou_front,iou_left,iou_top\n";
  for (const auto& b : builds) {
    for (const auto& r : b.summary.table) {
      out << fmt::format("{},{},{},{:.1f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f}\n",
                         b.clump.id,
                         ToString(b.summary.builder),
                         r.spheres,
                         r.volume_mm3,
                         r.volume_error_vs_hull,
                         r.volume_error_vs_section,
                         r.iou[0],
                         r.iou[1],
                         r.iou[2]);
    }
  }
  return out.str();
}

void WriteValidationTables(const fs::path& folder,
                           const std::vector<clump::ClumpTemplate>& clumps,
                           const ValidationOptions& o) {
  std::ostringstream out;
  out << "id,builder,status,iou_front,iou_left,iou_top,iou_flag,volume_error_vs_visual_hull,"
         "visual_hull_flag,volume_error_vs_truth,truth_flag,hausdorff_to_visual_hull_mm,"
         "hausdorff_to_truth_mm,hausdorff_flag,mesh_closed,mesh_self_intersecting,"
         "mesh_volume_error,mesh_flag,mesh_triangles,elongation,flatness,sphericity,convexity,"
         "warnings\n";
  for (const clump::ClumpTemplate& c : clumps) {
    if (!c.validation) continue;
    const clump::Validation& v = *c.validation;
    const ValidationVerdict verdict = JudgeValidation(c, o);
    const double e = v.volume_error_vs_visual_hull;
    const clump::MeshCheck mesh = v.mesh.value_or(clump::MeshCheck{});
    const double mesh_error = mesh.volume_m3 / c.volume_m3 - 1.0;
    const clump::ShapeDescriptors shape = v.shape.value_or(clump::ShapeDescriptors{});
    out << fmt::format(
        "{},{},{},{:.4f},{:.4f},{:.4f},{},{:.4f},{},{},{},{},{},{},{},{},{:.4f},{},{},{:.4f},{:.4f}"
        ","
        "{:.4f},{:.4f},{}\n",
        c.id,
        c.builder,
        v.status.empty() ? "unjudged" : v.status,
        v.silhouette_iou_front,
        v.silhouette_iou_left,
        v.silhouette_iou_top,
        Flag(verdict.silhouette_iou),
        e,
        Flag(verdict.visual_hull),
        Optional(v.volume_error_vs_truth, "{:.4f}"),
        v.volume_error_vs_truth ? Flag(verdict.truth) : "",
        Optional(v.hausdorff_to_visual_hull_mm, "{:.3f}"),
        Optional(v.hausdorff_to_truth_mm, "{:.3f}"),
        Flag(verdict.hausdorff),
        mesh.closed ? "yes" : "no",
        mesh.self_intersecting ? "yes" : "no",
        mesh_error,
        Flag(verdict.mesh),
        mesh.triangles,
        shape.elongation,
        shape.flatness,
        shape.sphericity,
        shape.convexity,
        Quoted(v.warnings));
  }
  WriteTextAtomically(folder / "validation.csv", out.str());
  const std::string thresholds = fmt::format(
      "check,limit,meaning\n"
      "iou_flag,{},every view's silhouette IoU at least this\n"
      "visual_hull_flag,{:+},volume error against the visual hull at least this\n"
      "visual_hull_flag,{:+},volume error against the visual hull at most this\n"
      "truth_flag,{},|volume error| against the true solid at most this\n"
      "hausdorff_flag,{},Hausdorff distance to the visual hull at most this x length\n"
      "hausdorff_flag,{},Hausdorff distance to an imported mesh at most this x length\n"
      "mesh_flag,{},closed; no self-intersection; |mesh volume / union volume - 1| at most this\n",
      o.min_silhouette_iou,
      -o.max_volume_deficit_vs_visual_hull,
      o.max_volume_excess_vs_visual_hull,
      o.max_volume_error_vs_truth,
      o.max_hausdorff_to_visual_hull_over_length,
      o.max_hausdorff_to_truth_over_length,
      o.max_mesh_volume_error);
  WriteTextAtomically(folder / "validation_thresholds.csv", thresholds);
}

void WriteLibraryMeshes(const fs::path& folder,
                        MeshFormat format,
                        const std::vector<std::string>& ids,
                        const std::vector<TriangleMesh>& meshes_m,
                        const std::string& unit,
                        std::size_t first_each) {
  const double scale = UnitScale(unit);
  std::vector<SceneShape> shapes;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    SceneShape shape;
    shape.name = ids[i];
    shape.mesh =
        Transformed(meshes_m[i], Eigen::Matrix3d::Identity() * scale, Eigen::Vector3d::Zero());
    if (i >= first_each) {
      WriteScene(folder / (ids[i] + std::string(Extension(format))), format, {shape}, unit);
    }
    shapes.push_back(std::move(shape));
  }
  // A tenth of the largest clump between neighbours.
  double largest = 0.0;
  for (const auto& s : shapes) {
    for (const auto& v : s.mesh.vertices) largest = std::max(largest, v.norm());
  }
  LayOutOnGrid(shapes, 0.4 * largest);
  WriteScene(folder / ("library" + std::string(Extension(format))), format, shapes, unit);
}

std::vector<std::string> WritePreviewMeshes(const fs::path& folder,
                                            const std::vector<std::string>& ids,
                                            const std::vector<TriangleMesh>& meshes_m,
                                            int threads) {
  std::vector<TriangleMesh> previews(ids.size());
  std::vector<std::string> refusals(ids.size());
  ParallelForEach(ids.size(), threads, [&](std::size_t i) {
    try {
      previews[i] = DecimateMesh(meshes_m[i], kPreviewTriangles);
    } catch (const std::exception& e) {  // pebbledem's refusal, or a CGAL precondition
      refusals[i] = fmt::format("{}: the page's mesh is the full one ({})", ids[i], e.what());
      previews[i] = meshes_m[i];
    }
  });
  for (std::size_t i = 0; i < ids.size(); ++i) {
    SceneShape shape;
    shape.name = ids[i];
    shape.mesh = std::move(previews[i]);
    WriteScene(folder / (ids[i] + ".glb"), MeshFormat::kGlb, {shape}, "m");
  }
  std::vector<std::string> warnings;
  for (std::string& r : refusals) {
    if (!r.empty()) warnings.push_back(std::move(r));
  }
  return warnings;
}

}  // namespace pebbledem::geometry
