// Every use of CGAL in pebbledem, in one translation unit (CGAL is header-only and slow to
// compile). The public API speaks in plain Eigen data (mesh.h).
#include <CGAL/AABB_face_graph_triangle_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Polyhedron_3.h>
#include <CGAL/Side_of_triangle_mesh.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Count_stop_predicate.h>
#include <CGAL/Surface_mesh_simplification/edge_collapse.h>
#include <CGAL/Union_of_balls_3.h>
#include <CGAL/boost/graph/helpers.h>
#include <CGAL/convex_hull_3.h>
#include <CGAL/mesh_union_of_balls_3.h>
#include <CGAL/subdivide_union_of_balls_mesh_3.h>
#include <list>

#include "pebbledem/core/error.h"
#include "pebbledem/geometry/mesh.h"

namespace pebbledem::geometry {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using SurfaceMesh = CGAL::Surface_mesh<Point>;
namespace PMP = CGAL::Polygon_mesh_processing;
using Primitive = CGAL::AABB_face_graph_triangle_primitive<SurfaceMesh>;
using AabbTree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;
using SoupPrimitive =
    CGAL::AABB_triangle_primitive<Kernel, std::vector<Kernel::Triangle_3>::const_iterator>;
using SoupTree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, SoupPrimitive>>;

// The mesh as a CGAL surface mesh; false when the triangles do not make an oriented 2-manifold
// (an edge shared by more than two triangles, inconsistent orientation, a repeated vertex).
bool ToSurfaceMesh(const TriangleMesh& mesh, SurfaceMesh& out) {
  std::vector<Point> points;
  points.reserve(mesh.vertices.size());
  for (const Eigen::Vector3d& v : mesh.vertices) points.emplace_back(v.x(), v.y(), v.z());
  std::vector<std::vector<std::size_t>> polygons;
  polygons.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles) {
    for (int i : t) {
      if (i < 0 || static_cast<std::size_t>(i) >= points.size()) return false;
    }
    polygons.push_back({static_cast<std::size_t>(t[0]),
                        static_cast<std::size_t>(t[1]),
                        static_cast<std::size_t>(t[2])});
  }
  if (!PMP::is_polygon_soup_a_polygon_mesh(polygons)) return false;
  PMP::polygon_soup_to_polygon_mesh(points, polygons, out);
  return true;
}

TriangleMesh FromPolyhedron(const CGAL::Polyhedron_3<Kernel>& p) {
  TriangleMesh out;
  std::map<CGAL::Polyhedron_3<Kernel>::Vertex_const_handle, int> index;
  for (auto v = p.vertices_begin(); v != p.vertices_end(); ++v) {
    index[v] = static_cast<int>(out.vertices.size());
    out.vertices.emplace_back(CGAL::to_double(v->point().x()),
                              CGAL::to_double(v->point().y()),
                              CGAL::to_double(v->point().z()));
  }
  for (auto f = p.facets_begin(); f != p.facets_end(); ++f) {
    auto h = f->facet_begin();
    std::vector<int> corners;
    do {
      corners.push_back(index.at(h->vertex()));
    } while (++h != f->facet_begin());
    for (std::size_t k = 1; k + 1 < corners.size(); ++k) {
      out.triangles.push_back({corners[0], corners[k], corners[k + 1]});
    }
  }
  return out;
}

// The sample points of a surface: its vertices.
std::vector<Point> Samples(const TriangleMesh& m) {
  std::vector<Point> s;
  s.reserve(m.vertices.size());
  for (const Eigen::Vector3d& v : m.vertices) s.emplace_back(v.x(), v.y(), v.z());
  return s;
}

// The largest distance from the sample points of `from` to the triangles of `to` (a triangle
// soup is enough for distances).
double OneSided(const TriangleMesh& from, const TriangleMesh& to) {
  std::vector<Kernel::Triangle_3> triangles;
  triangles.reserve(to.triangles.size());
  auto point = [&](int i) {
    const Eigen::Vector3d& v = to.vertices[static_cast<std::size_t>(i)];
    return Point(v.x(), v.y(), v.z());
  };
  for (const auto& t : to.triangles) triangles.emplace_back(point(t[0]), point(t[1]), point(t[2]));
  SoupTree tree(triangles.begin(), triangles.end());
  tree.accelerate_distance_queries();
  double worst = 0.0;
  for (const Point& p : Samples(from)) worst = std::max(worst, tree.squared_distance(p));
  return std::sqrt(worst);
}

}  // namespace

TriangleMesh MeshUnionOfSpheres(const std::vector<Eigen::Vector4d>& spheres, int subdivisions) {
  if (spheres.empty()) throw Error("union-of-spheres mesh: no sphere");
  using Traits = CGAL::Skin_surface_traits_3<Kernel>;
  using Union = CGAL::Union_of_balls_3<Traits>;
  std::list<Union::Weighted_point> balls;
  for (const Eigen::Vector4d& s : spheres) {
    balls.emplace_back(Union::Weighted_point::Point(s[0], s[1], s[2]), s[3] * s[3]);
  }
  Union union_of_balls(balls.begin(), balls.end());
  CGAL::Polyhedron_3<Kernel> polyhedron;
  CGAL::mesh_union_of_balls_3(union_of_balls, polyhedron);
  if (subdivisions > 0)
    CGAL::subdivide_union_of_balls_mesh_3(union_of_balls, polyhedron, subdivisions);
  return FromPolyhedron(polyhedron);
}

TriangleMesh DecimateMesh(const TriangleMesh& mesh, int max_triangles) {
  if (static_cast<int>(mesh.triangles.size()) <= max_triangles) return mesh;
  SurfaceMesh sm;
  if (!ToSurfaceMesh(mesh, sm) || !CGAL::is_closed(sm)) {
    throw Error("mesh decimation: expected a closed, manifold triangle mesh");
  }
  namespace SMS = CGAL::Surface_mesh_simplification;
  // Lindstrom and Turk's cost and placement (CGAL's default: the collapsed edge's point keeps
  // the volume and the boundary, and the cheapest goes first) until the mesh has
  // `max_triangles` (a closed mesh has 3/2 edges per triangle).
  SMS::Count_stop_predicate<SurfaceMesh> stop(static_cast<std::size_t>(max_triangles) * 3 / 2);
  SMS::edge_collapse(sm, stop);
  sm.collect_garbage();
  TriangleMesh out;
  out.vertices.reserve(sm.number_of_vertices());
  for (const auto v : sm.vertices()) {
    const Point& p = sm.point(v);
    out.vertices.emplace_back(p.x(), p.y(), p.z());
  }
  for (const auto f : sm.faces()) {
    std::array<int, 3> t{};
    int k = 0;
    for (const auto v : CGAL::vertices_around_face(sm.halfedge(f), sm)) {
      t[static_cast<std::size_t>(k++)] = static_cast<int>(v.idx());
    }
    out.triangles.push_back(t);
  }
  return out;
}

Eigen::AlignedBox3d BoundingBox(const TriangleMesh& mesh) {
  if (mesh.vertices.empty()) return {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  Eigen::AlignedBox3d box;  // empty
  for (const Eigen::Vector3d& v : mesh.vertices) box.extend(v);
  return box;
}

MeshProperties MeasureMesh(const TriangleMesh& mesh) {
  MeshProperties p;
  if (mesh.vertices.empty()) return p;
  const Eigen::AlignedBox3d box = BoundingBox(mesh);
  p.lo = box.min();
  p.hi = box.max();
  SurfaceMesh sm;
  if (!ToSurfaceMesh(mesh, sm) || sm.number_of_faces() == 0) return p;
  p.area = PMP::area(sm);
  p.closed = CGAL::is_closed(sm);
  if (p.closed) {
    p.self_intersecting = PMP::does_self_intersect(sm);
    const double signed_volume = PMP::volume(sm);
    p.outward = signed_volume > 0.0;
    p.volume = std::abs(signed_volume);
  }
  std::vector<Point> points;
  for (const Eigen::Vector3d& v : mesh.vertices) points.emplace_back(v.x(), v.y(), v.z());
  if (points.size() >= 4) {
    SurfaceMesh hull;
    CGAL::convex_hull_3(points.begin(), points.end(), hull);
    if (CGAL::is_closed(hull) && hull.number_of_faces() > 0)
      p.convex_hull_volume = std::abs(PMP::volume(hull));
  }
  return p;
}

double ApproximateHausdorffDistance(const TriangleMesh& a, const TriangleMesh& b) {
  if (a.triangles.empty() || b.triangles.empty()) {
    throw Error("Hausdorff distance: a mesh has no triangle");
  }
  return std::max(OneSided(a, b), OneSided(b, a));
}

std::vector<bool> InsideMesh(const TriangleMesh& closed_mesh,
                             const std::vector<Eigen::Vector3d>& points) {
  SurfaceMesh sm;
  if (!ToSurfaceMesh(closed_mesh, sm) || !CGAL::is_closed(sm)) {
    throw Error("inside test: the mesh is not a closed 2-manifold");
  }
  CGAL::Side_of_triangle_mesh<SurfaceMesh, Kernel> side(sm);
  std::vector<bool> inside(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    inside[i] = side(Point(points[i].x(), points[i].y(), points[i].z())) == CGAL::ON_BOUNDED_SIDE;
  }
  return inside;
}

std::vector<std::uint8_t> InsideGrid(
    const TriangleMesh& closed_mesh, const Eigen::Vector3d& lo, double h, int nx, int ny, int nz) {
  SurfaceMesh sm;
  if (!ToSurfaceMesh(closed_mesh, sm) || !CGAL::is_closed(sm)) {
    throw Error("inside test: the mesh is not a closed 2-manifold");
  }
  AabbTree tree(faces(sm).first, faces(sm).second, sm);
  CGAL::Side_of_triangle_mesh<SurfaceMesh, Kernel> side(sm);
  std::vector<std::uint8_t> inside(
      static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny) * static_cast<std::size_t>(nz),
      0);
  const double x0 = lo.x() - h, x1 = lo.x() + (nx + 1) * h;
  std::vector<double> hits;
  for (int k = 0; k < nz; ++k) {
    for (int j = 0; j < ny; ++j) {
      const double y = lo.y() + (j + 0.5) * h, z = lo.z() + (k + 0.5) * h;
      const std::size_t row = (static_cast<std::size_t>(k) * static_cast<std::size_t>(ny) +
                               static_cast<std::size_t>(j)) *
                              static_cast<std::size_t>(nx);
      hits.clear();
      std::vector<AabbTree::Intersection_and_primitive_id<Kernel::Segment_3>::Type> found;
      tree.all_intersections(Kernel::Segment_3(Point(x0, y, z), Point(x1, y, z)),
                             std::back_inserter(found));
      bool degenerate = false;
      for (const auto& f : found) {
        if (const Point* p = boost::get<Point>(&f.first)) {
          hits.push_back(p->x());
        } else {
          degenerate = true;  // the row runs within a triangle's plane
        }
      }
      std::sort(hits.begin(), hits.end());
      // A ray through an edge or a vertex meets each triangle there: one crossing.
      std::vector<double> crossings;
      for (double x : hits) {
        if (crossings.empty() || x - crossings.back() > 1e-9 * h) crossings.push_back(x);
      }
      if (degenerate || crossings.size() % 2 != 0) {
        for (int i = 0; i < nx; ++i) {
          const Point p(lo.x() + (i + 0.5) * h, y, z);
          inside[row + static_cast<std::size_t>(i)] = side(p) == CGAL::ON_BOUNDED_SIDE ? 1 : 0;
        }
        continue;
      }
      for (std::size_t c = 0; c + 1 < crossings.size(); c += 2) {
        const int i0 = std::max(0, static_cast<int>(std::ceil((crossings[c] - lo.x()) / h - 0.5)));
        const int i1 =
            std::min(nx - 1, static_cast<int>(std::floor((crossings[c + 1] - lo.x()) / h - 0.5)));
        for (int i = i0; i <= i1; ++i) inside[row + static_cast<std::size_t>(i)] = 1;
      }
    }
  }
  return inside;
}

TriangleMesh Transformed(const TriangleMesh& mesh,
                         const Eigen::Matrix3d& rotation,
                         const Eigen::Vector3d& translation) {
  TriangleMesh out = mesh;
  for (Eigen::Vector3d& v : out.vertices) v = rotation * v + translation;
  return out;
}

}  // namespace pebbledem::geometry
