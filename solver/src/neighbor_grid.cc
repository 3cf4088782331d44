#include "neighbor_grid.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace pebbledem::solver::internal {

void NeighborGrid::Build(const std::vector<Eigen::Vector3d>& positions, double cell_size) {
  const int n = static_cast<int>(positions.size());
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(0.0), hi = Eigen::Vector3d::Constant(0.0);
  if (n > 0) {
    lo = positions[0];
    hi = positions[0];
    for (const auto& p : positions) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  }
  cell_ = cell_size;
  const double max_cells = 8.0 * n + 64.0;
  for (;;) {
    const Eigen::Vector3d extent = (hi - lo) / cell_;
    const double cells =
        (std::floor(extent.x()) + 1) * (std::floor(extent.y()) + 1) * (std::floor(extent.z()) + 1);
    if (cells <= max_cells) break;
    cell_ *= 1.5;
  }
  origin_ = lo;
  nx_ = static_cast<int>(std::floor((hi.x() - lo.x()) / cell_)) + 1;
  ny_ = static_cast<int>(std::floor((hi.y() - lo.y()) / cell_)) + 1;
  nz_ = static_cast<int>(std::floor((hi.z() - lo.z()) / cell_)) + 1;
  const int ncells = nx_ * ny_ * nz_;

  cell_of_.resize(static_cast<std::size_t>(n));
  cell_start_.assign(static_cast<std::size_t>(ncells) + 1, 0);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d rel = (positions[static_cast<std::size_t>(i)] - origin_) / cell_;
    const int ix = std::min(nx_ - 1, static_cast<int>(rel.x()));
    const int iy = std::min(ny_ - 1, static_cast<int>(rel.y()));
    const int iz = std::min(nz_ - 1, static_cast<int>(rel.z()));
    const int cell = (iz * ny_ + iy) * nx_ + ix;
    cell_of_[static_cast<std::size_t>(i)] = cell;
    ++cell_start_[static_cast<std::size_t>(cell) + 1];
  }
  std::partial_sum(cell_start_.begin(), cell_start_.end(), cell_start_.begin());
  items_.resize(static_cast<std::size_t>(n));
  std::vector<int> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (int i = 0; i < n; ++i) {
    items_[static_cast<std::size_t>(
        fill[static_cast<std::size_t>(cell_of_[static_cast<std::size_t>(i)])]++)] = i;
  }
}

void NeighborGrid::CandidatePairs(const std::vector<Eigen::Vector3d>& positions,
                                  const std::vector<double>& radii,
                                  const std::vector<int>& clump_of,
                                  double skin,
                                  std::vector<int>& out_a,
                                  std::vector<int>& out_b) const {
  const int n = static_cast<int>(positions.size());
  // Visits every candidate b > a of sphere a; two passes (count, then fill) keep the output
  // order independent of the thread count.
  auto visit = [&](int a, auto&& emit) {
    const int cell = cell_of_[static_cast<std::size_t>(a)];
    const int ix = cell % nx_;
    const int iy = (cell / nx_) % ny_;
    const int iz = cell / (nx_ * ny_);
    const Eigen::Vector3d& pa = positions[static_cast<std::size_t>(a)];
    const double ra = radii[static_cast<std::size_t>(a)];
    const int ca = clump_of[static_cast<std::size_t>(a)];
    for (int z = std::max(0, iz - 1); z <= std::min(nz_ - 1, iz + 1); ++z) {
      for (int y = std::max(0, iy - 1); y <= std::min(ny_ - 1, iy + 1); ++y) {
        for (int x = std::max(0, ix - 1); x <= std::min(nx_ - 1, ix + 1); ++x) {
          const int c = (z * ny_ + y) * nx_ + x;
          for (int e = cell_start_[static_cast<std::size_t>(c)];
               e < cell_start_[static_cast<std::size_t>(c) + 1];
               ++e) {
            const int b = items_[static_cast<std::size_t>(e)];
            if (b <= a || clump_of[static_cast<std::size_t>(b)] == ca) continue;
            const double reach = ra + radii[static_cast<std::size_t>(b)] + skin;
            if ((positions[static_cast<std::size_t>(b)] - pa).squaredNorm() < reach * reach)
              emit(b);
          }
        }
      }
    }
  };
  std::vector<int> count(static_cast<std::size_t>(n) + 1, 0);
#pragma omp parallel for schedule(dynamic, 256) if (n > 2048)
  for (int a = 0; a < n; ++a) {
    int k = 0;
    visit(a, [&k](int) { ++k; });
    count[static_cast<std::size_t>(a) + 1] = k;
  }
  std::partial_sum(count.begin(), count.end(), count.begin());
  out_a.resize(static_cast<std::size_t>(count.back()));
  out_b.resize(static_cast<std::size_t>(count.back()));
#pragma omp parallel for schedule(dynamic, 256) if (n > 2048)
  for (int a = 0; a < n; ++a) {
    int k = count[static_cast<std::size_t>(a)];
    visit(a, [&](int b) {
      out_a[static_cast<std::size_t>(k)] = a;
      out_b[static_cast<std::size_t>(k)] = b;
      ++k;
    });
    std::sort(out_b.begin() + count[static_cast<std::size_t>(a)], out_b.begin() + k);
  }
}

std::size_t NeighborGrid::MemoryBytes() const {
  return (cell_of_.capacity() + cell_start_.capacity() + items_.capacity()) * sizeof(int);
}

}  // namespace pebbledem::solver::internal
