#pragma once
// The clump builders' shared parts, private to the geometry library. The build is split by job:
//   clump_builder.cc     the options, BuildClump (views placed, matched, the hull, a builder, the
//                        detail JSON)
//   clump_rasters.cc     2D polygons on boolean grids: inside, distance, area, fill, IoU
//   clump_views.cc       a view's fitted curves and detected outline placed in the build frame,
//                        and the matching of the views' profiles (which to mirror)
//   clump_voxels.cc      the voxel grid's distance transform and a voxel solid's surface
//   clump_measures.cc    a sphere set's figures of merit: volume, IoU in each view, count rows
//   clump_spheres.cc     the spheres: the paper's three-view circles (eqs. 2-4), the visual
//                        hull's inscribed spheres placed greedily, the extremes kept
//   clump_finish.cc      the template in its principal frame, mass properties, detail JSON parts
//   clump_from_mesh.cc   a clump from a closed mesh (a 3D scan)
//   clump_figure.cc      the SVG figure of a clump beside its views

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "pebbledem/clump/clump.h"
#include "pebbledem/geometry/clump_builder.h"
#include "pebbledem/geometry/contour_fit.h"
#include "pebbledem/geometry/mass_properties.h"
#include "pebbledem/geometry/mesh.h"

namespace pebbledem::geometry::internal {

using Eigen::Vector2d;
using Eigen::Vector3d;

struct Sphere3 {
  Vector3d c;  // mm, build frame
  double r = 0.0;
};

using Polygon = std::vector<Vector2d>;

// A boolean grid over a rectangle, cell centres at lo + (i + 0.5) * cell.
struct Raster {
  Vector2d lo = Vector2d::Zero();
  double cell = 1.0;
  int nx = 0, ny = 0;
  std::vector<std::uint8_t> cells;

  Raster() = default;
  Raster(Vector2d lo_, Vector2d hi, double cell_) : lo(lo_), cell(cell_) {
    nx = static_cast<int>(std::ceil((hi.x() - lo.x()) / cell));
    ny = static_cast<int>(std::ceil((hi.y() - lo.y()) / cell));
    cells.assign(static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny), 0);
  }
  Vector2d Center(int ix, int iy) const { return lo + Vector2d(ix + 0.5, iy + 0.5) * cell; }
  // |Center(ix, iy) - c|^2 in scalars, to the bit (the hot loops run without Eigen's
  // expressions, which the sanitizers' -O1 build leaves as calls).
  double SquaredDistance(int ix, int iy, const Vector2d& c) const {
    const double dx = (lo.x() + (ix + 0.5) * cell) - c.x();
    const double dy = (lo.y() + (iy + 0.5) * cell) - c.y();
    return dx * dx + dy * dy;
  }
  std::uint8_t& at(int ix, int iy) {
    return cells[static_cast<std::size_t>(iy) * static_cast<std::size_t>(nx) +
                 static_cast<std::size_t>(ix)];
  }
  std::uint8_t at(int ix, int iy) const {
    return cells[static_cast<std::size_t>(iy) * static_cast<std::size_t>(nx) +
                 static_cast<std::size_t>(ix)];
  }
  bool Contains(const Vector2d& p) const {
    const int ix = static_cast<int>(std::floor((p.x() - lo.x()) / cell));
    const int iy = static_cast<int>(std::floor((p.y() - lo.y()) / cell));
    return ix >= 0 && iy >= 0 && ix < nx && iy < ny && at(ix, iy);
  }
  // Extent of the filled cells across the grid at coordinate `u` along axis 0 (x) or 1 (y).
  double Thickness(int axis, double u) const {
    const int i = static_cast<int>(std::floor((u - lo[axis]) / cell));
    const int n_along = axis == 0 ? nx : ny, n_across = axis == 0 ? ny : nx;
    if (i < 0 || i >= n_along) return 0.0;
    int count = 0;
    for (int k = 0; k < n_across; ++k) count += axis == 0 ? at(i, k) : at(k, i);
    return count * cell;
  }
};

// One view's fitted curves and detected outline, placed in the build frame: a local point (h
// along the chord, v across it, mm) maps to (sh (h - hc), sv (v - vc)) in the view's plane of the
// build frame (front: X, Z; left: Y, Z; top: X, Y).
struct PlacedView {
  ContourPolynomial upper, lower;  // normalised units
  double mm_per_unit = 1.0;
  double hc = 0.0, vc = 0.0;
  int sh = 1, sv = 1;
  Polygon fitted;    // build-frame plane, mm
  Polygon detected;  // likewise
  double chord_mm = 0.0;
  double v_half = 0.0;  // half the fitted outline's extent across the chord

  Vector2d Place(double h, double v) const { return {sh * (h - hc), sv * (v - vc)}; }
  // The fitted outline's range across the chord at the plane's first coordinate `u`: (lo, hi) in
  // the build frame, or an empty range outside the chord.
  bool RangeAt(double u, double& lo, double& hi) const {
    const double h = hc + sh * u;
    const double x = h / mm_per_unit;
    if (x <= 0.0 || x >= 100.0) return false;
    const double a = sv * (upper(x) * mm_per_unit - vc), b = sv * (lower(x) * mm_per_unit - vc);
    lo = std::min(a, b);
    hi = std::max(a, b);
    return hi > lo;
  }
  void Rebuild(const vision::ViewContour& view) {
    fitted.clear();
    constexpr int kSteps = 240;
    for (int k = 0; k <= kSteps; ++k) {
      const double x = 100.0 * k / kSteps;
      fitted.push_back(Place(x * mm_per_unit, upper(x) * mm_per_unit));
    }
    for (int k = kSteps - 1; k >= 1; --k) {
      const double x = 100.0 * k / kSteps;
      fitted.push_back(Place(x * mm_per_unit, lower(x) * mm_per_unit));
    }
    // The detected outline in the chord frame of the vision stage (contour.h).
    const double angle = view.rotation_deg * std::numbers::pi / 180.0;
    const Vector2d axis(std::cos(angle), std::sin(angle)), up(axis.y(), -axis.x());
    const double s0 = view.chord_start_px.dot(axis), chord_px = view.chord_px();
    const double t0 = view.chord_start_px.dot(up), t1 = view.chord_end_px.dot(up);
    detected.clear();
    for (const Vector2d& p : view.outline_px) {
      const double x = p.dot(axis) - s0;
      const double z = p.dot(up) - (t0 + (t1 - t0) * x / chord_px);
      detected.push_back(Place(x * view.mm_per_pixel, z * view.mm_per_pixel));
    }
  }
};

struct Grid {
  Vector3d lo = Vector3d::Zero();
  double h = 1.0;  // voxel edge, mm
  int nx = 0, ny = 0, nz = 0;
  std::size_t size() const {
    return static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny) *
           static_cast<std::size_t>(nz);
  }
  std::size_t Index(int i, int j, int k) const {
    return (static_cast<std::size_t>(k) * static_cast<std::size_t>(ny) +
            static_cast<std::size_t>(j)) *
               static_cast<std::size_t>(nx) +
           static_cast<std::size_t>(i);
  }
  Vector3d Center(int i, int j, int k) const {
    return lo + Vector3d(i + 0.5, j + 0.5, k + 0.5) * h;
  }
  // One coordinate of a voxel centre less c's: Center(i, j, k)[axis] - c, to the bit.
  double Offset(int axis, int index, double c) const { return (lo[axis] + (index + 0.5) * h) - c; }
  // The voxels a sphere's bounding box covers, clipped to the grid.
  struct Box {
    int i0, i1, j0, j1, k0, k1;
  };
  Box BoxOf(const Sphere3& s) const {
    return {std::max(0, static_cast<int>(std::floor((s.c.x() - s.r - lo.x()) / h))),
            std::min(nx - 1, static_cast<int>(std::floor((s.c.x() + s.r - lo.x()) / h))),
            std::max(0, static_cast<int>(std::floor((s.c.y() - s.r - lo.y()) / h))),
            std::min(ny - 1, static_cast<int>(std::floor((s.c.y() + s.r - lo.y()) / h))),
            std::max(0, static_cast<int>(std::floor((s.c.z() - s.r - lo.z()) / h))),
            std::min(nz - 1, static_cast<int>(std::floor((s.c.z() + s.r - lo.z()) / h)))};
  }
  // The first index from v on that a stride visits (even ones for a stride of 2).
  static int FirstOf(int v, int stride) { return stride > 1 ? v + (v % stride) : v; }
  // Calls f(index, i, j, k) for every voxel whose centre is inside the sphere (every `stride`-th
  // along each axis, from even indices, when stride > 1).
  template <class F>
  void ForEachIn(const Sphere3& s, F&& f, int stride = 1) const {
    const Box b = BoxOf(s);
    const double r2 = s.r * s.r;
    for (int k = FirstOf(b.k0, stride); k <= b.k1; k += stride) {
      const double dz = Offset(2, k, s.c.z());
      for (int j = FirstOf(b.j0, stride); j <= b.j1; j += stride) {
        const double dy = Offset(1, j, s.c.y());
        for (int i = FirstOf(b.i0, stride); i <= b.i1; i += stride) {
          const double dx = Offset(0, i, s.c.x());
          // (Center - c).squaredNorm()'s order of sums.
          if ((dx * dx + dy * dy) + dz * dz <= r2) f(Index(i, j, k), i, j, k);
        }
      }
    }
  }
};

// Coverage of the voxels by a set of spheres, with the one owner of singly covered voxels, so
// that each sphere's unique volume (what the union loses without it) updates in O(its voxels).
class Coverage {
 public:
  Coverage(const Grid& grid, const std::vector<Sphere3>& spheres)
      : grid_(grid),
        spheres_(spheres),
        count_(grid.size(), 0),
        owner_sum_(grid.size(), 0),
        unique_(spheres.size(), 0),
        alive_(spheres.size(), 1),
        protected_(spheres.size(), 0) {
    for (std::size_t s = 0; s < spheres_.size(); ++s) {
      grid_.ForEachIn(spheres_[s], [&](std::size_t idx, int, int, int) {
        ++count_[idx];
        owner_sum_[idx] += s;
      });
    }
    for (std::size_t idx = 0; idx < count_.size(); ++idx) {
      if (count_[idx] == 1) ++unique_[owner_sum_[idx]];
    }
    covered_ = static_cast<std::size_t>(
        std::count_if(count_.begin(), count_.end(), [](std::uint32_t c) { return c > 0; }));
  }
  std::size_t alive() const { return alive_count_; }
  std::size_t covered() const { return covered_; }
  // The live sphere the union misses least (ties: the smaller, then the later one).
  std::size_t Cheapest() const {
    std::size_t best = spheres_.size();
    const bool protect = alive() > 12;  // below that, the extremes cost too much cover
    for (int pass = 0; pass < 2 && best == spheres_.size(); ++pass) {
      for (std::size_t s = 0; s < spheres_.size(); ++s) {
        if (!alive_[s] || (pass == 0 && protect && protected_[s])) continue;
        if (best == spheres_.size() || unique_[s] < unique_[best] ||
            (unique_[s] == unique_[best] && spheres_[s].r <= spheres_[best].r)) {
          best = s;
        }
      }
    }
    return best;
  }
  std::size_t unique(std::size_t s) const { return unique_[s]; }
  // A protected sphere is removed only when nothing else is left to remove, or below 12 spheres.
  void Protect(std::size_t s) { protected_[s] = 1; }
  void Remove(std::size_t s) {
    alive_[s] = 0;
    --alive_count_;
    grid_.ForEachIn(spheres_[s], [&](std::size_t idx, int, int, int) {
      --count_[idx];
      owner_sum_[idx] -= s;
      if (count_[idx] == 1) ++unique_[owner_sum_[idx]];
      if (count_[idx] == 0) --covered_;
    });
  }
  std::vector<Sphere3> Alive() const {
    std::vector<Sphere3> out;
    for (std::size_t s = 0; s < spheres_.size(); ++s) {
      if (alive_[s]) out.push_back(spheres_[s]);
    }
    return out;
  }

 private:
  const Grid& grid_;
  const std::vector<Sphere3>& spheres_;
  std::vector<std::uint32_t> count_;
  std::vector<std::size_t> owner_sum_;
  std::vector<std::size_t> unique_;
  std::vector<std::uint8_t> alive_;
  std::vector<std::uint8_t> protected_;
  std::size_t alive_count_ = spheres_.size();
  std::size_t covered_ = 0;
};

struct Measures {
  double volume_mm3 = 0.0;
  std::array<double, 3> iou{};
};

struct Context {
  std::array<PlacedView, 3> views;
  std::array<Raster, 3> detected;  // per view, on the IoU grid
  Grid grid;
  double hull_volume_mm3 = 0.0;
  double section_volume_mm3 = 0.0;
};

// Indices of the build frame's axes shown by each view: (horizontal, vertical).
constexpr std::array<std::array<int, 2>, 3> kViewAxes = {{{0, 2}, {1, 2}, {0, 1}}};

// clump_rasters.cc
bool Inside(const Polygon& poly, const Vector2d& p);
double DistanceToBoundary(const Polygon& poly, const Vector2d& p);
double Area(const Polygon& poly);
void Fill(Raster& raster, const Polygon& poly);
double Iou(const Raster& a, const Raster& b);
Raster RasterOf(const Polygon& poly, double cell, double margin);

// clump_views.cc
HalfContourFit FitHalf(const std::vector<double>& x,
                       const std::vector<double>& z,
                       double mm_per_unit,
                       const ContourFitOptions& options);
PlacedView PlaceView(const vision::ViewContour& v,
                     const ContourFitOptions& options,
                     ViewFits& fits);
double ProfileMismatch(
    const Raster& a, int axis_a, const Raster& b, int axis_b, double half, bool flip);
bool ShouldFlip(const Raster& a, int axis_a, const Raster& b, int axis_b, double half);

// clump_voxels.cc
std::vector<double> DistanceTransform(const Grid& g, const std::vector<std::uint8_t>& inside);
TriangleMesh VoxelSurface(const Grid& g, const std::vector<std::uint8_t>& solid);

// clump_measures.cc
Measures Measure(const Context& ctx, const std::vector<Sphere3>& spheres);
CountRow Row(const Context& ctx, const std::vector<Sphere3>& spheres);

// clump_spheres.cc
std::vector<Sphere3> ThreeViewSpheres(const Context& ctx, const ClumpBuilderOptions& o);
std::vector<std::size_t> Extremes(const std::vector<Sphere3>& spheres);
std::vector<Sphere3> HullSpheres(const Context& ctx,
                                 const std::vector<std::uint8_t>& hull,
                                 int max_count,
                                 std::vector<double>& covered_mm3,
                                 std::vector<Sphere3>& extremes);
std::vector<Sphere3> GreedyClump(const Context& ctx,
                                 const std::vector<std::uint8_t>& solid,
                                 const ClumpBuilderOptions& o,
                                 ClumpBuildSummary& sum,
                                 const std::string& id);

// clump_finish.cc
clump::ClumpTemplate MakeTemplate(const std::string& id,
                                  const std::string& builder,
                                  const std::vector<Sphere3>& spheres,
                                  UnionMassProperties& mass);
void Finish(const Context& ctx,
            const std::string& id,
            const std::string& builder_name,
            const std::vector<Sphere3>& final_spheres,
            const std::vector<std::uint8_t>& hull,
            ClumpBuild& out,
            UnionMassProperties& mass);
nlohmann::ordered_json CountTableJson(const std::vector<CountRow>& rows);
nlohmann::ordered_json MassPropertiesJson(const UnionMassProperties& mass);
nlohmann::ordered_json FitJson(const HalfContourFit& h);

}  // namespace pebbledem::geometry::internal
