#include "neighbor_grid.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace pebbledem::solver::internal {

namespace {

constexpr int kClumpsPerChunk = 32;  // fixed, so the pair order does not follow the threads

// The pruning tests compare sums of lengths; this slack keeps a pair that round-off would put a
// hair outside its clump's bounding sphere (the exact test decides it).
constexpr double kSlack = 1e-12;

}  // namespace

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

void NeighborGrid::CandidatePairs(const BroadPhaseInput& in,
                                  std::vector<int>& out_a,
                                  std::vector<int>& out_b) {
  const auto& centre = in.clump_position;
  const auto& pos = in.sphere_position;
  const auto& radius = in.sphere_radius;
  const auto begin = [&](int c) { return in.sphere_begin[static_cast<std::size_t>(c)]; };
  const int nc = static_cast<int>(centre.size());

  const auto& reach = in.clump_reach;
  const auto& half_skin = in.clump_half_skin;
  const double reach_max = nc > 0 ? *std::max_element(reach.begin(), reach.end()) : 0.0;
  const double half_max = nc > 0 ? *std::max_element(half_skin.begin(), half_skin.end()) : 0.0;
  Build(centre, 2.0 * (reach_max + half_max));

  const int chunks = (nc + kClumpsPerChunk - 1) / kClumpsPerChunk;
  chunk_pairs_.resize(static_cast<std::size_t>(chunks));
#pragma omp parallel for schedule(dynamic, 1) if (nc > 2 * kClumpsPerChunk)
  for (int chunk = 0; chunk < chunks; ++chunk) {
    std::vector<long long>& pairs = chunk_pairs_[static_cast<std::size_t>(chunk)];
    pairs.clear();
    std::vector<int> near_a, near_b;  // the spheres of A near B, and of B near A
    const int last = std::min(nc, (chunk + 1) * kClumpsPerChunk);
    for (int ca = chunk * kClumpsPerChunk; ca < last; ++ca) {
      const std::size_t first_pair = pairs.size();
      const Eigen::Vector3d& xa = centre[static_cast<std::size_t>(ca)];
      const double ra_clump = reach[static_cast<std::size_t>(ca)];
      const double ha = half_skin[static_cast<std::size_t>(ca)];
      const int cell = cell_of_[static_cast<std::size_t>(ca)];
      const int ix = cell % nx_;
      const int iy = (cell / nx_) % ny_;
      const int iz = cell / (nx_ * ny_);
      for (int z = std::max(0, iz - 1); z <= std::min(nz_ - 1, iz + 1); ++z) {
        for (int y = std::max(0, iy - 1); y <= std::min(ny_ - 1, iy + 1); ++y) {
          for (int x = std::max(0, ix - 1); x <= std::min(nx_ - 1, ix + 1); ++x) {
            const int c = (z * ny_ + y) * nx_ + x;
            for (int e = cell_start_[static_cast<std::size_t>(c)];
                 e < cell_start_[static_cast<std::size_t>(c) + 1];
                 ++e) {
              const int cb = items_[static_cast<std::size_t>(e)];
              if (cb <= ca) continue;
              const Eigen::Vector3d& xb = centre[static_cast<std::size_t>(cb)];
              const double rb_clump = reach[static_cast<std::size_t>(cb)];
              const double skin = ha + half_skin[static_cast<std::size_t>(cb)];
              const double clump_reach = ra_clump + rb_clump + skin + kSlack;
              if ((xb - xa).squaredNorm() >= clump_reach * clump_reach) continue;
              near_a.clear();
              near_b.clear();
              for (int s = begin(ca); s < begin(ca + 1); ++s) {
                const std::size_t k = static_cast<std::size_t>(s);
                const double r = radius[k] + rb_clump + skin + kSlack;
                if ((pos[k] - xb).squaredNorm() < r * r) near_a.push_back(s);
              }
              if (near_a.empty()) continue;
              for (int s = begin(cb); s < begin(cb + 1); ++s) {
                const std::size_t k = static_cast<std::size_t>(s);
                const double r = radius[k] + ra_clump + skin + kSlack;
                if ((pos[k] - xa).squaredNorm() < r * r) near_b.push_back(s);
              }
              for (int a : near_a) {
                const Eigen::Vector3d& pa = pos[static_cast<std::size_t>(a)];
                const double rad_a = radius[static_cast<std::size_t>(a)];
                for (int b : near_b) {
                  const double r = rad_a + radius[static_cast<std::size_t>(b)] + skin;
                  if ((pos[static_cast<std::size_t>(b)] - pa).squaredNorm() < r * r) {
                    pairs.push_back((static_cast<long long>(a) << 32) | b);
                  }
                }
              }
            }
          }
        }
      }
      // Clump A's spheres come before every later clump's, so sorting A's pairs by (a, b)
      // keeps the whole list sorted.
      std::sort(pairs.begin() + static_cast<std::ptrdiff_t>(first_pair), pairs.end());
    }
  }
  std::size_t total = 0;
  for (const auto& pairs : chunk_pairs_) total += pairs.size();
  out_a.resize(total);
  out_b.resize(total);
  std::size_t k = 0;
  for (const auto& pairs : chunk_pairs_) {
    for (long long key : pairs) {
      out_a[k] = static_cast<int>(key >> 32);
      out_b[k] = static_cast<int>(key & 0xffffffffLL);
      ++k;
    }
  }
}

std::size_t NeighborGrid::MemoryBytes() const {
  std::size_t pairs = 0;
  for (const auto& p : chunk_pairs_) pairs += p.capacity();
  return (cell_of_.capacity() + cell_start_.capacity() + items_.capacity()) * sizeof(int) +
         pairs * sizeof(long long);
}

}  // namespace pebbledem::solver::internal
