// What every builder ends with: the template in its principal frame with the union's exact mass
// properties, the first validation figures, and the parts of the detail JSON.

#include "clump_build_parts.h"

#include <cstdint>

#include <nlohmann/json.hpp>

namespace pebbledem::geometry::internal {

using vision::View;

clump::ClumpTemplate MakeTemplate(const std::string& id,
                                  const std::string& builder,
                                  const std::vector<Sphere3>& spheres,
                                  UnionMassProperties& mass) {
  std::vector<Eigen::Vector4d> balls;
  for (const Sphere3& s : spheres) balls.emplace_back(s.c.x(), s.c.y(), s.c.z(), s.r);
  mass = ComputeUnionMassProperties(balls);
  const Vector3d centroid = mass.centroid;
  const Eigen::Matrix3d& axes = mass.principal_axes;
  const Vector3d moments = mass.principal_moments;
  const double volume = mass.volume;

  clump::ClumpTemplate c;
  c.id = id;
  c.builder = builder;
  Vector3d lo = Vector3d::Constant(1e300), hi = Vector3d::Constant(-1e300);
  for (const Sphere3& s : spheres) {
    const Vector3d body = axes.transpose() * (s.c - centroid);
    c.spheres.push_back({body * 1e-3, s.r * 1e-3});
    lo = lo.cwiseMin(body - Vector3d::Constant(s.r));
    hi = hi.cwiseMax(body + Vector3d::Constant(s.r));
  }
  c.dimensions_mm = {hi.x() - lo.x(), hi.y() - lo.y(), hi.z() - lo.z()};
  c.volume_m3 = volume * 1e-9;
  c.inertia_over_density_m5 = moments * 1e-15;
  return c;
}

// The steps every builder ends with: the figures of merit of the final spheres, the template in
// its principal frame with the union's exact mass properties, the first validation figures, and
// the visual hull's surface in the body frame (for the Hausdorff distance, validation.h).
void Finish(const Context& ctx,
            const std::string& id,
            const std::string& builder_name,
            const std::vector<Sphere3>& final_spheres,
            const std::vector<std::uint8_t>& hull,
            ClumpBuild& out,
            UnionMassProperties& mass) {
  ClumpBuildSummary& sum = out.summary;
  sum.spheres_after = static_cast<int>(final_spheres.size());
  const Measures m = Measure(ctx, final_spheres);
  sum.iou = m.iou;
  for (const Sphere3& sp : final_spheres)
    sum.spheres_mm.emplace_back(sp.c.x(), sp.c.y(), sp.c.z(), sp.r);
  sum.hull_volume_mm3 = ctx.hull_volume_mm3;
  sum.section_volume_mm3 = ctx.section_volume_mm3;
  out.clump = MakeTemplate(id, builder_name, final_spheres, mass);
  sum.volume_mm3 = mass.volume;
  sum.centroid_mm = mass.centroid;
  sum.principal_axes = mass.principal_axes;
  clump::Validation val;
  val.silhouette_iou_front = m.iou[0];
  val.silhouette_iou_left = m.iou[1];
  val.silhouette_iou_top = m.iou[2];
  val.volume_error_vs_visual_hull = mass.volume / ctx.hull_volume_mm3 - 1.0;
  out.clump.validation = val;
  const Eigen::Matrix3d to_body = mass.principal_axes.transpose();
  sum.visual_hull_surface_mm =
      Transformed(VoxelSurface(ctx.grid, hull), to_body, -to_body * mass.centroid);
}

nlohmann::ordered_json CountTableJson(const std::vector<CountRow>& rows) {
  nlohmann::ordered_json table = nlohmann::ordered_json::array();
  for (const CountRow& r : rows) {
    table.push_back(
        {{"spheres", r.spheres},
         {"volume_mm3", r.volume_mm3},
         {"volume_error_vs_visual_hull", r.volume_error_vs_hull},
         {"volume_error_vs_scaled_sections", r.volume_error_vs_section},
         {"silhouette_iou", {{"front", r.iou[0]}, {"left", r.iou[1]}, {"top", r.iou[2]}}}});
  }
  return table;
}

nlohmann::ordered_json MassPropertiesJson(const UnionMassProperties& mass) {
  auto row = [](const Eigen::Matrix3d& m, int r) {
    return std::vector<double>{m(r, 0), m(r, 1), m(r, 2)};
  };
  return {
      {"method", "exact slices: union-of-discs moments by Green's theorem, Gauss-Legendre along Z"},
      {"relative_error_estimate", mass.relative_error},
      {"centroid_build_frame_mm", {mass.centroid.x(), mass.centroid.y(), mass.centroid.z()}},
      {"inertia_over_density_build_frame_mm5",
       {row(mass.inertia, 0), row(mass.inertia, 1), row(mass.inertia, 2)}},
      {"principal_axes_build_frame",
       {row(mass.principal_axes.transpose(), 0),
        row(mass.principal_axes.transpose(), 1),
        row(mass.principal_axes.transpose(), 2)}}};
}

nlohmann::ordered_json FitJson(const HalfContourFit& h) {
  const auto a = h.fit.polynomial.Paper();
  const auto& b = h.fit.polynomial.scaled();
  return {{"a", std::vector<double>(a.begin(), a.end())},
          {"b_scaled", std::vector<double>(b.begin(), b.end())},
          {"rmse_units", h.fit.rmse_units},
          {"rmse_mm", h.rmse_mm},
          {"inlier_rmse_units", h.fit.inlier_rmse_units},
          {"outliers", h.fit.outliers},
          {"follows", h.fit.follows}};
}

}  // namespace pebbledem::geometry::internal
