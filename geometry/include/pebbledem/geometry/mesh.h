#pragma once
// Triangle meshes as plain data, and what CGAL measures on them (src/mesh_cgal.cc, the one
// translation unit that includes CGAL): the mesh of a union of spheres, the checks a closed
// solid must pass, volume, area, convex hull, and the distance between two surfaces.

#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace pebbledem::geometry {

struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<int, 3>> triangles;  // counter-clockwise seen from outside
};

// A closed, manifold triangle mesh of the union of the spheres (x, y, z, r), from CGAL's
// union-of-balls mesher (Skin_surface_3) refined `subdivisions` times (each about quadruples the
// triangles and quarters the volume deficit: -2.7 % at 1, -0.7 % at 2 for a 40-sphere pebble).
TriangleMesh MeshUnionOfSpheres(const std::vector<Eigen::Vector4d>& spheres, int subdivisions = 2);

// The mesh with at most `max_triangles`, by CGAL's edge collapse with Lindstrom and Turk's
// volume-preserving cost and placement (triangles merged where the surface is flat, kept where
// it curves); the mesh itself where it has no more. Throws pebbledem::Error for a mesh that is not
// closed and manifold.
TriangleMesh DecimateMesh(const TriangleMesh& mesh, int max_triangles);

struct MeshProperties {
  bool closed = false;             // every edge shared by exactly two triangles
  bool self_intersecting = false;  // any two non-adjacent triangles intersect
  bool outward = false;            // the triangles face outward (a positive signed volume)
  double volume = 0.0;             // enclosed (signed by orientation if not closed: 0)
  double area = 0.0;
  double convex_hull_volume = 0.0;                                             // of the vertices
  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();  // bounding box
};

// The smallest axis-aligned box holding every vertex (lo, hi); both zero for no vertex.
Eigen::AlignedBox3d BoundingBox(const TriangleMesh& mesh);

// Measures a mesh with CGAL's polygon mesh processing; an empty or non-manifold mesh reports
// closed = false and no volume.
MeshProperties MeasureMesh(const TriangleMesh& mesh);

// Symmetric Hausdorff distance, approximated by the vertices of each surface against the other
// surface (exact point-to-triangle distances through an AABB tree). It can fall short of the
// true distance by at most the longest edge of either mesh.
double ApproximateHausdorffDistance(const TriangleMesh& a, const TriangleMesh& b);

// Whether each point lies inside a closed mesh (CGAL's Side_of_triangle_mesh).
std::vector<bool> InsideMesh(const TriangleMesh& closed_mesh,
                             const std::vector<Eigen::Vector3d>& points);

// Whether each voxel centre lo + (i + 1/2, j + 1/2, k + 1/2) h of an nx x ny x nz grid lies
// inside a closed mesh, index (k ny + j) nx + i: one ray along X per row, crossings by parity
// (an AABB tree); a row whose crossings do not pair up is decided point by point.
std::vector<std::uint8_t> InsideGrid(
    const TriangleMesh& closed_mesh, const Eigen::Vector3d& lo, double h, int nx, int ny, int nz);

// The mesh with every vertex mapped by x -> rotation * x + translation.
TriangleMesh Transformed(const TriangleMesh& mesh,
                         const Eigen::Matrix3d& rotation,
                         const Eigen::Vector3d& translation);

}  // namespace pebbledem::geometry
