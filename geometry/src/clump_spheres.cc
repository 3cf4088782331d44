// The spheres of a clump: the paper's three-view circles (eqs. 2-4), the visual hull's inscribed
// spheres placed greedily, and the extremes that hold the pebble's dimensions.

#include "clump_build_parts.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <queue>

#include <fmt/format.h>

#include "pebbledem/core/error.h"

namespace pebbledem::geometry::internal {

using vision::View;

std::vector<Sphere3> ThreeViewSpheres(const Context& ctx, const ClumpBuilderOptions& o) {
  const PlacedView& front = ctx.views[static_cast<std::size_t>(View::kFront)];
  const PlacedView& left = ctx.views[static_cast<std::size_t>(View::kLeft)];
  const PlacedView& top = ctx.views[static_cast<std::size_t>(View::kTop)];
  // Eqs. (2)-(4) on the left view: the slice at X = 0, in the build frame (Y, Z).
  struct Circle {
    double y, z, r;
  };
  std::vector<Circle> slice;
  for (int i = 1; i <= o.circles_left; ++i) {
    const double x = 100.0 * i / o.circles_left;  // eq. (2)
    const double zu = left.upper(x), zl = left.lower(x);
    const double r = 0.5 * (zu - zl) * left.mm_per_unit;  // eq. (4)
    if (!(r > 0.0)) continue;                             // x = 100: the end, no circle
    const Vector2d c = left.Place(x * left.mm_per_unit, 0.5 * (zu + zl) * left.mm_per_unit);
    slice.push_back({c.x(), c.y(), r});  // eq. (3)
  }
  const double half_width = 0.5 * left.chord_mm, half_height = left.v_half;
  std::vector<Sphere3> spheres;
  for (int j = 1; j <= o.circles_front; ++j) {
    const double x_units = 100.0 * j / o.circles_front;
    const double X = front.Place(x_units * front.mm_per_unit, 0.0).x();
    double z_lo, z_hi, y_lo, y_hi;
    if (!front.RangeAt(X, z_lo, z_hi) || !top.RangeAt(X, y_lo, y_hi)) continue;
    const double sz = 0.5 * (z_hi - z_lo) / half_height;
    const double sy = 0.5 * (y_hi - y_lo) / half_width;
    const double cz = 0.5 * (z_hi + z_lo), cy = 0.5 * (y_hi + y_lo);
    for (const Circle& c : slice) {
      Sphere3 s;
      s.c = Vector3d(X, cy + c.y * sy, cz + c.z * sz);
      // The radius follows the front contour, then stays inside every silhouette.
      const Vector2d pf(s.c.x(), s.c.z()), pl(s.c.y(), s.c.z()), pt(s.c.x(), s.c.y());
      if (!Inside(front.fitted, pf) || !Inside(left.fitted, pl) || !Inside(top.fitted, pt)) {
        continue;
      }
      s.r = std::min({c.r * sz,
                      DistanceToBoundary(front.fitted, pf),
                      DistanceToBoundary(left.fitted, pl),
                      DistanceToBoundary(top.fitted, pt)});
      if (s.r > 0.5 * ctx.grid.h) spheres.push_back(s);
    }
  }
  return spheres;
}

// The spheres that reach farthest along +-X, +-Y, +-Z: they hold the pebble's dimensions.
std::vector<std::size_t> Extremes(const std::vector<Sphere3>& spheres) {
  std::vector<std::size_t> out;
  for (int axis = 0; axis < 3; ++axis) {
    for (double sign : {1.0, -1.0}) {
      std::size_t best = 0;
      for (std::size_t s = 1; s < spheres.size(); ++s) {
        const double reach = sign * spheres[s].c[axis] + spheres[s].r;
        const double best_reach = sign * spheres[best].c[axis] + spheres[best].r;
        if (reach > best_reach + 1e-12 ||
            (std::abs(reach - best_reach) <= 1e-12 && spheres[s].r > spheres[best].r)) {
          best = s;
        }
      }
      if (std::find(out.begin(), out.end(), best) == out.end()) out.push_back(best);
    }
  }
  return out;
}

// Spheres inscribed in the visual hull (each centred on a hull voxel with the radius of its
// distance to the outside), placed greedily: each the one that covers the most of the hull not
// yet covered (lazy evaluation: a candidate's gain only falls as others are placed). Returns them
// in the order placed, with the covered volume after each, and in `extremes` the six candidates
// that reach farthest along each axis (they hold the pebble's dimensions).
std::vector<Sphere3> HullSpheres(const Context& ctx,
                                 const std::vector<std::uint8_t>& hull,
                                 int max_count,
                                 std::vector<double>& covered_mm3,
                                 std::vector<Sphere3>& extremes) {
  const Grid& g = ctx.grid;
  const std::vector<double> depth = DistanceTransform(g, hull);
  // Candidates on every other voxel along each axis: an eighth of the work, and a sphere's
  // centre is still within one voxel of the best.
  std::vector<Sphere3> candidates;
  for (int k = 0; k < g.nz; k += 2) {
    for (int j = 0; j < g.ny; j += 2) {
      for (int i = 0; i < g.nx; i += 2) {
        const std::size_t idx = g.Index(i, j, k);
        if (hull[idx] && depth[idx] > 1.0) {
          candidates.push_back({g.Center(i, j, k), (depth[idx] - 0.5) * g.h});
        }
      }
    }
  }
  std::vector<Sphere3> placed;
  covered_mm3.clear();
  extremes.clear();
  if (candidates.empty()) return placed;
  for (std::size_t e : Extremes(candidates)) extremes.push_back(candidates[e]);
  std::vector<std::uint8_t> covered(g.size(), 0);
  std::size_t covered_count = 0;
  const double voxel_volume = std::pow(g.h, 3);
  // Gains counted on every other voxel along each axis (an eighth of the work), by rows: a
  // sphere meets a row of voxels in one run of them, so a row's count is two reads of its
  // prefix sums of uncovered even voxels (O(r^2) a gain, not O(r^3)). The run's ends are found
  // with the voxel test itself, so the count is the voxel-by-voxel one to the bit. Only the rows
  // of even j and k are counted on, so only theirs are kept up to date.
  const auto row_length = static_cast<std::size_t>(g.nx) + 1;
  std::vector<std::uint32_t> uncovered_before(row_length * static_cast<std::size_t>(g.ny) *
                                              static_cast<std::size_t>(g.nz));
  auto refresh_row = [&](int j, int k) {
    std::uint32_t* p = &uncovered_before[(static_cast<std::size_t>(k) * g.ny + j) * row_length];
    const std::size_t row = g.Index(0, j, k);
    p[0] = 0;
    for (int i = 0; i < g.nx; ++i) {
      p[i + 1] = p[i] + ((i % 2 == 0 && !covered[row + static_cast<std::size_t>(i)]) ? 1 : 0);
    }
  };
  for (int k = 0; k < g.nz; k += 2) {
    for (int j = 0; j < g.ny; j += 2) refresh_row(j, k);
  }
  auto place = [&](const Sphere3& s) {
    g.ForEachIn(s, [&](std::size_t v, int, int, int) {
      if (!covered[v]) {
        covered[v] = 1;
        ++covered_count;
      }
    });
    const Grid::Box b = g.BoxOf(s);
    for (int k = Grid::FirstOf(b.k0, 2); k <= b.k1; k += 2) {
      for (int j = Grid::FirstOf(b.j0, 2); j <= b.j1; j += 2) refresh_row(j, k);
    }
    placed.push_back(s);
    covered_mm3.push_back(static_cast<double>(covered_count) * voxel_volume);
  };
  auto gain_of = [&](const Sphere3& s) {
    const Grid::Box b = g.BoxOf(s);
    const double r2 = s.r * s.r;
    double dy = 0.0, dz = 0.0;  // the row's
    auto in = [&](int i) {
      const double dx = g.Offset(0, i, s.c.x());
      return (dx * dx + dy * dy) + dz * dz <= r2;
    };
    std::size_t n = 0;
    const double t = (s.c.x() - g.lo.x()) / g.h - 0.5;  // the centre, in voxel index units
    // A voxel of each row's run: the nearest to the centre is one of three around m.
    const int m = std::clamp(static_cast<int>(std::floor(t + 0.5)), b.i0, b.i1);
    for (int k = Grid::FirstOf(b.k0, 2); k <= b.k1; k += 2) {
      dz = g.Offset(2, k, s.c.z());
      for (int j = Grid::FirstOf(b.j0, 2); j <= b.j1; j += 2) {
        dy = g.Offset(1, j, s.c.y());
        int seed = -1;
        for (int i : {m, m - 1, m + 1}) {
          if (i >= b.i0 && i <= b.i1 && in(i)) {
            seed = i;
            break;
          }
        }
        if (seed < 0) continue;
        const double w = std::sqrt(std::max(0.0, r2 - dy * dy - dz * dz)) / g.h;
        int lo = std::clamp(static_cast<int>(std::ceil(t - w)), b.i0, seed);
        if (in(lo)) {
          while (lo > b.i0 && in(lo - 1)) --lo;
        } else {
          while (!in(lo)) ++lo;
        }
        int hi = std::clamp(static_cast<int>(std::floor(t + w)), seed, b.i1);
        if (in(hi)) {
          while (hi < b.i1 && in(hi + 1)) ++hi;
        } else {
          while (!in(hi)) --hi;
        }
        const std::uint32_t* p =
            &uncovered_before[(static_cast<std::size_t>(k) * g.ny + j) * row_length];
        n += p[hi + 1] - p[lo];
      }
    }
    return n;
  };
  struct Entry {
    std::size_t gain;
    std::size_t index;
    std::size_t round;  // the placement count when `gain` was computed
    bool operator<(const Entry& o) const {
      return gain != o.gain ? gain < o.gain : index > o.index;
    }
  };
  // Start from an upper bound of each gain (the voxels of the whole sphere), marked stale.
  std::priority_queue<Entry> queue;
  const double ball = 4.0 / 3.0 * std::numbers::pi / (8.0 * voxel_volume);
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    const double r = candidates[c].r + g.h;
    queue.push({static_cast<std::size_t>(ball * r * r * r) + 1, c, placed.size() + 1});
  }
  while (static_cast<int>(placed.size()) < max_count && !queue.empty()) {
    Entry top = queue.top();
    queue.pop();
    if (top.round != placed.size()) {
      top.gain = gain_of(candidates[top.index]);
      top.round = placed.size();
      queue.push(top);
      continue;
    }
    if (top.gain == 0) break;
    place(candidates[top.index]);
  }
  return placed;
}

// The visual-hull builder's spheres (also the mesh import's): inscribed in `solid`, placed
// greedily, the target count or fewer if they already hold ctx.section_volume_mm3; fills the
// count table.
std::vector<Sphere3> GreedyClump(const Context& ctx,
                                 const std::vector<std::uint8_t>& solid,
                                 const ClumpBuilderOptions& o,
                                 ClumpBuildSummary& sum,
                                 const std::string& id) {
  const int table_max =
      o.table_counts.empty() ? 0 : *std::max_element(o.table_counts.begin(), o.table_counts.end());
  std::vector<double> covered;
  std::vector<Sphere3> extremes;
  const std::vector<Sphere3> ranked =
      HullSpheres(ctx, solid, std::max(table_max, o.target_spheres), covered, extremes);
  if (ranked.empty()) throw Error(fmt::format("{}: the visual hull is empty", id));
  // A clump of n spheres: the first n greedy ones, or, from 12 spheres on, the first n - 6 and
  // the six extremal ones (which keep the dimensions; below 12 they would cost too much cover).
  auto compose = [&](int n) {
    const bool with_extremes = n >= 12 && static_cast<int>(extremes.size()) < n;
    const std::size_t greedy = std::min(
        ranked.size(),
        static_cast<std::size_t>(with_extremes ? n - static_cast<int>(extremes.size()) : n));
    std::vector<Sphere3> spheres(ranked.begin(),
                                 ranked.begin() + static_cast<std::ptrdiff_t>(greedy));
    if (with_extremes) spheres.insert(spheres.end(), extremes.begin(), extremes.end());
    return spheres;
  };
  // The clump: the target count, or fewer if they already hold the scaled-section solid's
  // volume (the hull's excess lies in its corners, which the greedy cover fills last).
  int n = o.target_spheres;
  int lo = 1, hi = o.target_spheres;
  while (lo < hi) {  // the smallest count whose union reaches the section volume
    const int mid = (lo + hi) / 2;
    if (Measure(ctx, compose(mid)).volume_mm3 >= ctx.section_volume_mm3) {
      hi = mid;
    } else {
      lo = mid + 1;
    }
  }
  if (Measure(ctx, compose(lo)).volume_mm3 >= ctx.section_volume_mm3) n = lo;
  sum.spheres_before = static_cast<int>(ranked.size() + extremes.size());
  std::vector<Sphere3> final_spheres = compose(n);
  std::vector<int> counts = o.table_counts;
  std::sort(counts.begin(), counts.end());
  for (int c : counts) {
    sum.table.push_back(Row(ctx, compose(c)));
    sum.table.back().spheres = c;
  }
  return final_spheres;
}

}  // namespace pebbledem::geometry::internal
