// The voxel grid's Euclidean distance transform, and the surface of a voxel solid.

#include "clump_build_parts.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>

namespace pebbledem::geometry::internal {

using vision::View;

namespace {

// 1D squared Euclidean distance transform of a sampled function: the lower envelope of the
// parabolas (q - p)^2 + f(p) (Felzenszwalb & Huttenlocher 2012).
void Edt1d(const std::vector<double>& f,
           std::vector<double>& d,
           std::vector<int>& v,
           std::vector<double>& z) {
  const int n = static_cast<int>(f.size());
  constexpr double kInf = 1e30;
  auto at = [](const auto& a, int i) { return a[static_cast<std::size_t>(i)]; };
  auto intersection = [&](int q, int p) {
    return ((at(f, q) + q * q) - (at(f, p) + p * p)) / (2.0 * (q - p));
  };
  int k = 0;
  v[0] = 0;
  z[0] = -kInf;
  z[1] = kInf;
  for (int q = 1; q < n; ++q) {
    double s = intersection(q, at(v, k));
    while (s <= at(z, k)) {
      --k;
      s = intersection(q, at(v, k));
    }
    ++k;
    v[static_cast<std::size_t>(k)] = q;
    z[static_cast<std::size_t>(k)] = s;
    z[static_cast<std::size_t>(k) + 1] = kInf;
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (at(z, k + 1) < q) ++k;
    const int p = at(v, k);
    d[static_cast<std::size_t>(q)] = (q - p) * (q - p) + at(f, p);
  }
}

}  // namespace

// Distance (voxels) from each voxel centre to the nearest outside voxel centre.
std::vector<double> DistanceTransform(const Grid& g, const std::vector<std::uint8_t>& inside) {
  std::vector<double> dist(g.size());
  for (std::size_t i = 0; i < g.size(); ++i) dist[i] = inside[i] ? 1e20 : 0.0;
  const int n_max = std::max({g.nx, g.ny, g.nz});
  std::vector<double> f(static_cast<std::size_t>(n_max)), d(static_cast<std::size_t>(n_max)),
      z(static_cast<std::size_t>(n_max) + 1);
  std::vector<int> v(static_cast<std::size_t>(n_max));
  auto pass = [&](int n, auto index_of, int outer_a, int outer_b) {
    f.resize(static_cast<std::size_t>(n));
    d.resize(static_cast<std::size_t>(n));
    for (int a = 0; a < outer_a; ++a) {
      for (int b = 0; b < outer_b; ++b) {
        for (int q = 0; q < n; ++q) f[static_cast<std::size_t>(q)] = dist[index_of(q, a, b)];
        Edt1d(f, d, v, z);
        for (int q = 0; q < n; ++q) dist[index_of(q, a, b)] = d[static_cast<std::size_t>(q)];
      }
    }
  };
  pass(
      g.nx, [&](int q, int a, int b) { return g.Index(q, a, b); }, g.ny, g.nz);
  pass(
      g.ny, [&](int q, int a, int b) { return g.Index(a, q, b); }, g.nx, g.nz);
  pass(
      g.nz, [&](int q, int a, int b) { return g.Index(a, b, q); }, g.nx, g.ny);
  for (double& x : dist) x = std::sqrt(x);
  return dist;
}

// The surface of a voxel solid: a square per face between a solid voxel and an empty one (or
// the grid's edge), as two triangles. Build frame, mm.
TriangleMesh VoxelSurface(const Grid& g, const std::vector<std::uint8_t>& solid) {
  TriangleMesh out;
  std::map<std::array<int, 3>, int> corner_index;
  auto at = [&](int i, int j, int k) {
    if (i < 0 || j < 0 || k < 0 || i >= g.nx || j >= g.ny || k >= g.nz) return false;
    return solid[g.Index(i, j, k)] != 0;
  };
  for (int k = 0; k < g.nz; ++k) {
    for (int j = 0; j < g.ny; ++j) {
      for (int i = 0; i < g.nx; ++i) {
        if (!at(i, j, k)) continue;
        const Vector3d c = g.Center(i, j, k);
        for (int axis = 0; axis < 3; ++axis) {
          for (int side : {-1, 1}) {
            Eigen::Vector3i n = Eigen::Vector3i::Zero();
            n[axis] = side;
            if (at(i + n.x(), j + n.y(), k + n.z())) continue;
            Vector3d u = Vector3d::Zero(), w = Vector3d::Zero(), f = Vector3d::Zero();
            f[axis] = 0.5 * side * g.h;
            u[(axis + 1) % 3] = 0.5 * g.h;
            w[(axis + 2) % 3] = 0.5 * g.h;
            const std::array<Vector3d, 4> corners = {Vector3d(c + f - u - w),
                                                     Vector3d(c + f + u - w),
                                                     Vector3d(c + f + u + w),
                                                     Vector3d(c + f - u + w)};
            std::array<int, 4> id{};
            for (std::size_t q = 0; q < 4; ++q) {
              // Grid corners are shared between faces: one vertex each.
              const Eigen::Vector3i key =
                  ((corners[q] - g.lo) / g.h).array().round().cast<int>().matrix();
              const auto [it, added] =
                  corner_index.try_emplace(std::array<int, 3>{key.x(), key.y(), key.z()},
                                           static_cast<int>(out.vertices.size()));
              if (added) out.vertices.push_back(corners[q]);
              id[q] = it->second;
            }
            out.triangles.push_back({id[0], id[1], id[2]});
            out.triangles.push_back({id[0], id[2], id[3]});
          }
        }
      }
    }
  }
  return out;
}

}  // namespace pebbledem::geometry::internal
