// A clump from a closed mesh (a 3D scan): its exact solid moments, its views as the three
// silhouettes, the visual-hull builder on its voxels.

#include "pebbledem/geometry/clump_builder.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include <fmt/format.h>
#include <Eigen/Eigenvalues>
#include <nlohmann/json.hpp>

#include "clump_build_parts.h"
#include "pebbledem/core/error.h"
#include "pebbledem/geometry/mass_properties.h"
#include "pebbledem/geometry/mesh.h"

namespace pebbledem::geometry {
using Eigen::Vector2d;
using Eigen::Vector3d;
using internal::Context;
using internal::CountTableJson;
using internal::Extremes;
using internal::Finish;
using internal::GreedyClump;
using internal::kViewAxes;
using internal::MassPropertiesJson;
using internal::Measure;
using internal::Raster;
using internal::Sphere3;
using vision::View;

namespace {

// Volume, centroid and second moments of a closed mesh's solid, by the divergence theorem: the
// signed tetrahedra from the origin to each triangle (Tonon's closed forms).
struct SolidMoments {
  double volume = 0.0;
  Vector3d centroid = Vector3d::Zero();
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  // about the centroid, over density
};

SolidMoments MomentsOfClosedMesh(const TriangleMesh& mesh) {
  double v = 0.0;
  Vector3d first = Vector3d::Zero();
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();
  for (const auto& t : mesh.triangles) {
    const Vector3d& a = mesh.vertices[static_cast<std::size_t>(t[0])];
    const Vector3d& b = mesh.vertices[static_cast<std::size_t>(t[1])];
    const Vector3d& c = mesh.vertices[static_cast<std::size_t>(t[2])];
    const double det = a.dot(b.cross(c));
    const Vector3d sum = a + b + c;
    v += det / 6.0;
    first += det / 24.0 * sum;
    second += det / 120.0 *
              (a * a.transpose() + b * b.transpose() + c * c.transpose() + sum * sum.transpose());
  }
  if (v < 0.0) {  // inward-facing triangles
    v = -v;
    first = -first;
    second = -second;
  }
  SolidMoments m;
  m.volume = v;
  if (!(v > 0.0)) return m;
  m.centroid = first / v;
  const Eigen::Matrix3d m2 = second - v * m.centroid * m.centroid.transpose();
  m.inertia = Eigen::Matrix3d::Identity() * m2.trace() - m2;
  return m;
}

// Fills the raster cells whose centres lie in the projection of a triangle (a, b: 2D corners).
void FillTriangle(Raster& r, const Vector2d& a, const Vector2d& b, const Vector2d& c) {
  const Vector2d lo = a.cwiseMin(b).cwiseMin(c), hi = a.cwiseMax(b).cwiseMax(c);
  const int x0 = std::max(0, static_cast<int>(std::floor((lo.x() - r.lo.x()) / r.cell - 0.5)));
  const int x1 = std::min(r.nx - 1, static_cast<int>(std::ceil((hi.x() - r.lo.x()) / r.cell)));
  const int y0 = std::max(0, static_cast<int>(std::floor((lo.y() - r.lo.y()) / r.cell - 0.5)));
  const int y1 = std::min(r.ny - 1, static_cast<int>(std::ceil((hi.y() - r.lo.y()) / r.cell)));
  auto edge = [](const Vector2d& p, const Vector2d& q, const Vector2d& x) {
    return (q.x() - p.x()) * (x.y() - p.y()) - (q.y() - p.y()) * (x.x() - p.x());
  };
  const double area = edge(a, b, c);
  if (area == 0.0) return;  // seen edge-on
  for (int iy = y0; iy <= y1; ++iy) {
    for (int ix = x0; ix <= x1; ++ix) {
      const Vector2d p = r.Center(ix, iy);
      const double w0 = edge(b, c, p) / area, w1 = edge(c, a, p) / area, w2 = edge(a, b, p) / area;
      if (w0 >= 0.0 && w1 >= 0.0 && w2 >= 0.0) r.at(ix, iy) = 1;
    }
  }
}

}  // namespace

ClumpBuild BuildClumpFromMesh(const TriangleMesh& input,
                              const std::string& id,
                              const std::string& source,
                              const ClumpBuilderOptions& o) {
  o.Validate();
  const MeshProperties props = MeasureMesh(input);
  if (!props.closed) {
    throw Error::BadFile(source,
                         fmt::format("the mesh ({} vertices, {} triangles) is not closed: expected "
                                     "a closed, manifold surface (a watertight scan), every edge "
                                     "shared by exactly two triangles",
                                     input.vertices.size(),
                                     input.triangles.size()));
  }
  const SolidMoments solid = MomentsOfClosedMesh(input);
  const double extent = (props.hi - props.lo).norm();
  if (!(solid.volume > 1e-9 * extent * extent * extent)) {
    throw Error::BadFile(source, "the mesh encloses no volume: expected a solid");
  }
  ClumpBuild out;
  ClumpBuildSummary& sum = out.summary;
  sum.builder = Builder::kVisualHull;
  if (props.self_intersecting) {
    sum.flags.push_back("the mesh intersects itself: the inside test may misjudge some voxels");
  }
  // Its principal frame: X along the smallest moment (the length), Z along the largest.
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(solid.inertia);
  Eigen::Matrix3d axes = eig.eigenvectors();  // ascending moments: X, Y, Z
  if (axes.determinant() < 0) axes.col(2) = -axes.col(2);
  const Eigen::Matrix3d to_frame = axes.transpose();
  const TriangleMesh mesh = Transformed(input, to_frame, -to_frame * solid.centroid);
  // Only its box is needed here: the mesh was measured and checked above.
  const Eigen::AlignedBox3d placed = BoundingBox(mesh);
  const Vector3d size = placed.sizes();
  const double h = size.x() / o.voxels_along_length;

  Context ctx;
  ctx.grid.h = h;
  ctx.grid.lo = placed.min() - Vector3d::Constant(3 * h);
  ctx.grid.nx = static_cast<int>(std::ceil((size.x() + 6 * h) / h));
  ctx.grid.ny = static_cast<int>(std::ceil((size.y() + 6 * h) / h));
  ctx.grid.nz = static_cast<int>(std::ceil((size.z() + 6 * h) / h));
  // The three silhouettes: the projected triangles, on the IoU rasters.
  for (std::size_t k = 0; k < 3; ++k) {
    const auto [a, b] = kViewAxes[k];
    const Vector2d lo(ctx.grid.lo[a], ctx.grid.lo[b]);
    const Vector2d hi(lo.x() + ctx.grid.h * (a == 0 ? ctx.grid.nx : ctx.grid.ny),
                      lo.y() + ctx.grid.h * (b == 1 ? ctx.grid.ny : ctx.grid.nz));
    ctx.detected[k] = Raster(lo, hi, h / 2.0);
    for (const auto& t : mesh.triangles) {
      const Vector3d& p = mesh.vertices[static_cast<std::size_t>(t[0])];
      const Vector3d& q = mesh.vertices[static_cast<std::size_t>(t[1])];
      const Vector3d& r = mesh.vertices[static_cast<std::size_t>(t[2])];
      FillTriangle(ctx.detected[k], {p[a], p[b]}, {q[a], q[b]}, {r[a], r[b]});
    }
  }
  // The solid on the voxel grid, and the visual hull of its silhouettes.
  const std::vector<std::uint8_t> inside =
      InsideGrid(mesh, ctx.grid.lo, h, ctx.grid.nx, ctx.grid.ny, ctx.grid.nz);
  std::vector<std::uint8_t> hull(ctx.grid.size(), 0);
  std::size_t hull_count = 0;
  for (int k = 0; k < ctx.grid.nz; ++k) {
    for (int j = 0; j < ctx.grid.ny; ++j) {
      for (int i = 0; i < ctx.grid.nx; ++i) {
        const Vector3d p = ctx.grid.Center(i, j, k);
        if (ctx.detected[0].Contains({p.x(), p.z()}) && ctx.detected[1].Contains({p.y(), p.z()}) &&
            ctx.detected[2].Contains({p.x(), p.y()})) {
          hull[ctx.grid.Index(i, j, k)] = 1;
          ++hull_count;
        }
      }
    }
  }
  ctx.hull_volume_mm3 = static_cast<double>(hull_count) * std::pow(h, 3);
  ctx.section_volume_mm3 = solid.volume;  // the truth: the greedy cover stops short of it
  std::vector<Sphere3> final_spheres = GreedyClump(ctx, inside, o, sum, id);
  // Volume matching: inscribed spheres leave the solid's edges and corners empty (6 % of an
  // ellipsoid with 80 spheres). Every sphere but the extremal ones (which hold the dimensions)
  // grows by one factor, found by bisection on the voxel volume, until the union holds the
  // solid's volume, each no further than the solid's bounding box; the factor is recorded.
  double inflation = 1.0;
  {
    const std::vector<std::size_t> extremes = Extremes(final_spheres);
    auto inflated = [&](double f) {
      std::vector<Sphere3> grown = final_spheres;
      for (std::size_t i = 0; i < grown.size(); ++i) {
        if (std::find(extremes.begin(), extremes.end(), i) != extremes.end()) continue;
        const Vector3d room = (placed.max() - grown[i].c).cwiseMin(grown[i].c - placed.min());
        grown[i].r = std::min(grown[i].r * f, std::max(grown[i].r, room.minCoeff()));
      }
      return grown;
    };
    if (Measure(ctx, final_spheres).volume_mm3 < solid.volume) {
      double lo = 1.0, hi = 1.25;
      for (int step = 0; step < 14; ++step) {
        const double mid = 0.5 * (lo + hi);
        (Measure(ctx, inflated(mid)).volume_mm3 < solid.volume ? lo : hi) = mid;
      }
      inflation = 0.5 * (lo + hi);
      final_spheres = inflated(inflation);
    }
  }
  UnionMassProperties mass;
  Finish(ctx, id, "mesh-import", final_spheres, hull, out, mass);
  sum.truth_volume_mm3 = solid.volume;
  const Eigen::Matrix3d to_body = mass.principal_axes.transpose();
  sum.truth_surface_mm = Transformed(mesh, to_body, -to_body * mass.centroid);

  nlohmann::ordered_json d;
  d["builder"] = "mesh-import";
  d["source"] = {{"mesh", source},
                 {"vertices", input.vertices.size()},
                 {"triangles", input.triangles.size()},
                 {"volume_mm3", solid.volume},
                 {"self_intersecting", props.self_intersecting},
                 {"dimensions_mm_along_principal_axes", {size.x(), size.y(), size.z()}}};
  d["options"] = {{"target_spheres", o.target_spheres},
                  {"voxels_along_length", o.voxels_along_length}};
  d["volume_matching_radius_factor"] = inflation;
  d["spheres_before_streamlining"] = sum.spheres_before;
  d["spheres"] = sum.spheres_after;
  d["flags"] = sum.flags;
  d["mass_properties"] = MassPropertiesJson(mass);
  d["volume_mm3"] = sum.volume_mm3;
  d["visual_hull_volume_mm3"] = sum.hull_volume_mm3;
  d["count_table"] = CountTableJson(sum.table);
  out.clump.details_json = d.dump();
  return out;
}

}  // namespace pebbledem::geometry
