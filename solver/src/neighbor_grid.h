#pragma once
// The broad phase of the Verlet list, by clumps: each clump's bounding sphere (about its
// position, enclosing its spheres) is binned into cubic cells at least one clump-pair reach
// wide, so the clumps a clump can touch lie in its own and the 26 neighbouring cells; the spheres
// of two clumps whose bounding spheres come within the skin are compared only where each sphere
// comes within the skin of the other clump's bounding sphere. A bed of single spheres is the
// usual sphere grid. Cost linear in the number of clumps and in the spheres near each contact.

#include <cstddef>
#include <vector>

#include <Eigen/Core>

namespace pebbledem::solver::internal {

// The clumps and spheres the broad phase reads: clump c's spheres are [sphere_begin[c],
// sphere_begin[c + 1]), in clump order.
struct BroadPhaseInput {
  const std::vector<Eigen::Vector3d>& clump_position;
  const std::vector<int>& sphere_begin;  // clumps + 1
  const std::vector<Eigen::Vector3d>& sphere_position;
  const std::vector<double>& sphere_radius;
  // Per clump, a bound on its bounding radius about its position (its spheres' farthest
  // surface): the template's, scaled, with room for round-off; the pairs are those of the exact
  // bounding radius, since every test on it only prunes.
  const std::vector<double>& clump_reach;
  // Per clump, its half of the Verlet skin: two clumps' spheres are candidates where their
  // surfaces are closer than the sum of the two clumps' halves.
  const std::vector<double>& clump_half_skin;
};

class NeighborGrid {
 public:
  // Every pair (a, b), a < b, of spheres of different clumps whose surfaces are closer than
  // their clumps' half skins together, sorted by a then b, into `out_a`, `out_b`: the same list
  // for any thread count.
  void CandidatePairs(const BroadPhaseInput& in, std::vector<int>& out_a, std::vector<int>& out_b);

  std::size_t MemoryBytes() const;

 private:
  // Bins `positions` into cells of at least `cell_size` (enlarged if the box would need more
  // than a few cells per clump, as when one clump flies far from the rest).
  void Build(const std::vector<Eigen::Vector3d>& positions, double cell_size);

  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  double cell_ = 1.0;
  int nx_ = 1, ny_ = 1, nz_ = 1;
  std::vector<int> cell_of_;     // per clump
  std::vector<int> cell_start_;  // per cell + 1, into items_
  std::vector<int> items_;       // clump indices, grouped by cell
  // Per chunk of clumps, its pairs in order (kept between builds for their capacity).
  std::vector<std::vector<long long>> chunk_pairs_;
};

}  // namespace pebbledem::solver::internal
