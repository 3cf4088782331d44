#pragma once
// Mass properties of a union of spheres (never the sum of the spheres), divided by density.
//
// Method: the union is cut into slices normal to Z. A slice is a union of discs whose area and
// first and second area moments are exact (Green's theorem on the arcs of each circle that no
// other disc covers, each arc integrated by Gauss-Legendre to round-off). The slice moments are
// then integrated along Z by composite Gauss-Legendre between breakpoints placed wherever the
// slice's topology can change (each sphere's top and bottom, each pair's intersection circle's
// extent), doubling the panels until two successive results agree to the requested tolerance.
// That difference is the stated error estimate.

#include <vector>

#include <Eigen/Core>

namespace pebbledem::geometry {

struct UnionMassProperties {
  double volume = 0.0;  // length^3 in the spheres' units
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();            // about the centroid, over density
  Eigen::Vector3d principal_moments = Eigen::Vector3d::Zero();  // ordered as the axes below
  // Columns: principal axes, right-handed, each the one closest to the input frame's X, Y, Z.
  Eigen::Matrix3d principal_axes = Eigen::Matrix3d::Identity();
  // max(|dV| / V, |dI| / |I|) between the last two refinements: the stated accuracy.
  double relative_error = 0.0;
  int panels = 0;  // Gauss-Legendre panels per Z interval at the end
};

// Spheres as (x, y, z, r), any length unit. Throws pebbledem::Error for no sphere or a
// non-positive radius. `tolerance` is the relative accuracy sought.
UnionMassProperties ComputeUnionMassProperties(const std::vector<Eigen::Vector4d>& spheres,
                                               double tolerance = 1e-6);

}  // namespace pebbledem::geometry
