#pragma once
// Cell binning for the Verlet list: spheres are sorted into cubic cells at least one
// interaction range wide, so each sphere's candidates lie in its own and the 26 neighbouring
// cells. Cost linear in the number of spheres.

#include <cstddef>
#include <vector>

#include <Eigen/Core>

namespace pebbledem::solver::internal {

class NeighborGrid {
 public:
  // Bins `positions` into cells of at least `cell_size` (enlarged if the box would need more
  // than a few cells per sphere, as when one sphere flies far from the rest).
  void Build(const std::vector<Eigen::Vector3d>& positions, double cell_size);

  // Every pair (a, b), a < b, of spheres of different clumps whose surfaces are closer than
  // `skin`, sorted by a then b, into `out_a`, `out_b`.
  void CandidatePairs(const std::vector<Eigen::Vector3d>& positions,
                      const std::vector<double>& radii,
                      const std::vector<int>& clump_of,
                      double skin,
                      std::vector<int>& out_a,
                      std::vector<int>& out_b) const;

  std::size_t MemoryBytes() const;

 private:
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  double cell_ = 1.0;
  int nx_ = 1, ny_ = 1, nz_ = 1;
  std::vector<int> cell_of_;     // per sphere
  std::vector<int> cell_start_;  // per cell + 1, into items_
  std::vector<int> items_;       // sphere indices, grouped by cell
};

}  // namespace pebbledem::solver::internal
