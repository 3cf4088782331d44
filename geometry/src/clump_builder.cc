#include "pebbledem/geometry/clump_builder.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <numbers>
#include <numeric>
#include <queue>

#include <fmt/format.h>
#include <Eigen/Eigenvalues>
#include <nlohmann/json.hpp>

#include "pebbledem/core/check.h"
#include "pebbledem/core/error.h"
#include "pebbledem/geometry/mass_properties.h"
#include "pebbledem/geometry/mesh.h"

namespace pebbledem::geometry {
using Eigen::Vector2d;
using Eigen::Vector3d;
using vision::View;

std::string_view ToString(Builder builder) {
  switch (builder) {
    case Builder::kThreeView:
      return "three-view";
    case Builder::kVisualHull:
      return "visual-hull";
  }
  return "?";
}

Builder BuilderFromString(std::string_view name) {
  for (Builder b : {Builder::kThreeView, Builder::kVisualHull}) {
    if (ToString(b) == name) return b;
  }
  throw Error(fmt::format(
      "unknown clump builder \"{}\": expected \"three-view\" or \"visual-hull\"", name));
}

void ClumpBuilderOptions::Validate() const {
  fit.Validate();
  auto check = [](bool ok, const char* field, double value, const char* expected) {
    if (!ok)
      throw Error::BadValue("clump builder options", field, fmt::format("{}", value), expected);
  };
  check(circles_front >= 3 && circles_front <= 200, "circles_front", circles_front, "3 to 200");
  check(circles_left >= 3 && circles_left <= 200, "circles_left", circles_left, "3 to 200");
  check(
      target_spheres >= 1 && target_spheres <= 5000, "target_spheres", target_spheres, "1 to 5000");
  check(volume_tolerance >= 0.0 && volume_tolerance < 0.5,
        "volume_tolerance",
        volume_tolerance,
        "in [0, 0.5)");
  check(voxels_along_length >= 20 && voxels_along_length <= 600,
        "voxels_along_length",
        voxels_along_length,
        "20 to 600");
  for (int c : table_counts) check(c >= 1 && c <= 5000, "table_counts", c, "counts of 1 to 5000");
}

std::string ClumpBuildSummary::BriefReport() const {
  return fmt::format(
      "{}: {} spheres (from {}), volume {:.0f} mm3 ({:+.1f} % vs visual hull, {:+.1f} % vs "
      "scaled sections), silhouette IoU front {:.3f} left {:.3f} top {:.3f}{}",
      ToString(builder),
      spheres_after,
      spheres_before,
      volume_mm3,
      100.0 * (volume_mm3 / hull_volume_mm3 - 1.0),
      100.0 * (volume_mm3 / section_volume_mm3 - 1.0),
      iou[0],
      iou[1],
      iou[2],
      flags.empty() ? "" : fmt::format(", {} flagged fits", flags.size()));
}

namespace {

struct Sphere3 {
  Vector3d c;  // mm, build frame
  double r = 0.0;
};

// --- 2D helpers ---------------------------------------------------------------------------------

using Polygon = std::vector<Vector2d>;

bool Inside(const Polygon& poly, const Vector2d& p) {
  bool in = false;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const Vector2d& a = poly[i];
    const Vector2d& b = poly[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) &&
        p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x()) {
      in = !in;
    }
  }
  return in;
}

double DistanceToBoundary(const Polygon& poly, const Vector2d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const Vector2d ab = poly[i] - poly[j];
    const double t =
        std::clamp((p - poly[j]).dot(ab) / std::max(ab.squaredNorm(), 1e-300), 0.0, 1.0);
    best = std::min(best, (poly[j] + t * ab - p).norm());
  }
  return best;
}

double Area(const Polygon& poly) {
  double twice = 0.0;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    twice += poly[j].x() * poly[i].y() - poly[i].x() * poly[j].y();
  }
  return std::abs(twice) / 2.0;
}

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

// Even-odd scanline fill of a polygon at the cell centres.
void Fill(Raster& raster, const Polygon& poly) {
  std::vector<double> xs;
  for (int iy = 0; iy < raster.ny; ++iy) {
    const double y = raster.lo.y() + (iy + 0.5) * raster.cell;
    xs.clear();
    for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
      const Vector2d& a = poly[i];
      const Vector2d& b = poly[j];
      if ((a.y() > y) != (b.y() > y)) {
        xs.push_back(a.x() + (y - a.y()) * (b.x() - a.x()) / (b.y() - a.y()));
      }
    }
    std::sort(xs.begin(), xs.end());
    for (std::size_t k = 0; k + 1 < xs.size(); k += 2) {
      const int x0 =
          std::max(0, static_cast<int>(std::ceil((xs[k] - raster.lo.x()) / raster.cell - 0.5)));
      const int x1 =
          std::min(raster.nx - 1,
                   static_cast<int>(std::floor((xs[k + 1] - raster.lo.x()) / raster.cell - 0.5)));
      for (int ix = x0; ix <= x1; ++ix) raster.at(ix, iy) = 1;
    }
  }
}

double Iou(const Raster& a, const Raster& b) {
  PEBBLEDEM_CHECK(a.cells.size() == b.cells.size(), "IoU of rasters on the same grid");
  std::size_t inter = 0, uni = 0;
  for (std::size_t i = 0; i < a.cells.size(); ++i) {
    inter += a.cells[i] && b.cells[i];
    uni += a.cells[i] || b.cells[i];
  }
  return uni ? static_cast<double>(inter) / static_cast<double>(uni) : 0.0;
}

// --- a view in the build frame ------------------------------------------------------------------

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

HalfContourFit FitHalf(const std::vector<double>& x,
                       const std::vector<double>& z,
                       double mm_per_unit,
                       const ContourFitOptions& options) {
  HalfContourFit h;
  h.fit = FitContour(x, z, options);
  h.rmse_mm = h.fit.rmse_units * mm_per_unit;
  return h;
}

PlacedView PlaceView(const vision::ViewContour& v,
                     const ContourFitOptions& options,
                     ViewFits& fits) {
  fits.upper = FitHalf(v.x, v.z_upper, v.mm_per_unit(), options);
  fits.lower = FitHalf(v.x, v.z_lower, v.mm_per_unit(), options);
  PlacedView p;
  p.upper = fits.upper.fit.polynomial;
  p.lower = fits.lower.fit.polynomial;
  p.mm_per_unit = v.mm_per_unit();
  p.chord_mm = 100.0 * p.mm_per_unit;
  p.hc = p.chord_mm / 2.0;
  double lo = 1e300, hi = -1e300;
  for (int k = 0; k <= 400; ++k) {
    const double x = k / 4.0;
    lo = std::min({lo, p.upper(x), p.lower(x)});
    hi = std::max({hi, p.upper(x), p.lower(x)});
  }
  p.vc = 0.5 * (lo + hi) * p.mm_per_unit;
  p.v_half = 0.5 * (hi - lo) * p.mm_per_unit;
  if (!(p.v_half > 0.0)) {
    throw Error(fmt::format("{} view: the fitted outline has no height", ToString(v.view)));
  }
  p.Rebuild(v);
  return p;
}

Raster RasterOf(const Polygon& poly, double cell, double margin) {
  Vector2d lo = poly.front(), hi = poly.front();
  for (const Vector2d& p : poly) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  Raster r(lo - Vector2d::Constant(margin), hi + Vector2d::Constant(margin), cell);
  Fill(r, poly);
  return r;
}

// Mean squared difference of two thickness profiles, each scaled to its maximum, sampled over
// [-half, half]; `flip` mirrors the second.
double ProfileMismatch(
    const Raster& a, int axis_a, const Raster& b, int axis_b, double half, bool flip) {
  constexpr int kSamples = 120;
  std::vector<double> pa(kSamples), pb(kSamples);
  for (int k = 0; k < kSamples; ++k) {
    const double u = -half + 2.0 * half * (k + 0.5) / kSamples;
    pa[static_cast<std::size_t>(k)] = a.Thickness(axis_a, u);
    pb[static_cast<std::size_t>(k)] = b.Thickness(axis_b, flip ? -u : u);
  }
  const double ma = *std::max_element(pa.begin(), pa.end());
  const double mb = *std::max_element(pb.begin(), pb.end());
  if (ma <= 0.0 || mb <= 0.0) return 0.0;
  double sum = 0.0;
  for (int k = 0; k < kSamples; ++k) {
    const double d = pa[static_cast<std::size_t>(k)] / ma - pb[static_cast<std::size_t>(k)] / mb;
    sum += d * d;
  }
  return sum / kSamples;
}

// True where mirroring the second profile matches the first clearly better.
bool ShouldFlip(const Raster& a, int axis_a, const Raster& b, int axis_b, double half) {
  const double straight = ProfileMismatch(a, axis_a, b, axis_b, half, false);
  const double mirrored = ProfileMismatch(a, axis_a, b, axis_b, half, true);
  return mirrored < straight - 1e-4;
}

// --- voxels -------------------------------------------------------------------------------------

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

// --- streamlining -------------------------------------------------------------------------------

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

// --- figures of merit ---------------------------------------------------------------------------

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

Measures Measure(const Context& ctx, const std::vector<Sphere3>& spheres) {
  Measures m;
  std::vector<std::uint8_t> in(ctx.grid.size(), 0);
  for (const Sphere3& s : spheres) {
    ctx.grid.ForEachIn(s, [&](std::size_t idx, int, int, int) { in[idx] = 1; });
  }
  m.volume_mm3 = static_cast<double>(std::count(in.begin(), in.end(), 1)) * std::pow(ctx.grid.h, 3);
  for (int v = 0; v < 3; ++v) {
    Raster projection = ctx.detected[static_cast<std::size_t>(v)];
    std::fill(projection.cells.begin(), projection.cells.end(), 0);
    const auto [a, b] = kViewAxes[static_cast<std::size_t>(v)];
    for (const Sphere3& s : spheres) {
      const Vector2d c(s.c[a], s.c[b]);
      const int x0 =
          std::max(0, static_cast<int>((c.x() - s.r - projection.lo.x()) / projection.cell));
      const int x1 = std::min(
          projection.nx - 1, static_cast<int>((c.x() + s.r - projection.lo.x()) / projection.cell));
      const int y0 =
          std::max(0, static_cast<int>((c.y() - s.r - projection.lo.y()) / projection.cell));
      const int y1 = std::min(
          projection.ny - 1, static_cast<int>((c.y() + s.r - projection.lo.y()) / projection.cell));
      for (int iy = y0; iy <= y1; ++iy) {
        for (int ix = x0; ix <= x1; ++ix) {
          if (projection.SquaredDistance(ix, iy, c) <= s.r * s.r) projection.at(ix, iy) = 1;
        }
      }
    }
    m.iou[static_cast<std::size_t>(v)] = Iou(projection, ctx.detected[static_cast<std::size_t>(v)]);
  }
  return m;
}

CountRow Row(const Context& ctx, const std::vector<Sphere3>& spheres) {
  const Measures m = Measure(ctx, spheres);
  CountRow row;
  row.spheres = static_cast<int>(spheres.size());
  row.volume_mm3 = m.volume_mm3;
  row.volume_error_vs_hull = m.volume_mm3 / ctx.hull_volume_mm3 - 1.0;
  row.volume_error_vs_section = m.volume_mm3 / ctx.section_volume_mm3 - 1.0;
  row.iou = m.iou;
  return row;
}

// --- the builders -------------------------------------------------------------------------------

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

// --- mass properties and the template -----------------------------------------------------------

clump::ClumpTemplate MakeTemplate(const std::string& id,
                                  const std::string& builder,
                                  const std::vector<Sphere3>& spheres,
                                  UnionMassProperties& mass) {
  std::vector<Eigen::Vector4d> balls;
  for (const Sphere3& s : spheres) balls.emplace_back(s.c.x(), s.c.y(), s.c.z(), s.r);
  mass = ComputeUnionMassProperties(balls);
  const Vector3d centroid = mass.centroid;
  const Eigen::Matrix3d& axes = mass.principal_axes;
  const Vector3d moments = mass.principal_moments;
  const double volume = mass.volume;

  clump::ClumpTemplate c;
  c.id = id;
  c.builder = builder;
  Vector3d lo = Vector3d::Constant(1e300), hi = Vector3d::Constant(-1e300);
  for (const Sphere3& s : spheres) {
    const Vector3d body = axes.transpose() * (s.c - centroid);
    c.spheres.push_back({body * 1e-3, s.r * 1e-3});
    lo = lo.cwiseMin(body - Vector3d::Constant(s.r));
    hi = hi.cwiseMax(body + Vector3d::Constant(s.r));
  }
  c.dimensions_mm = {hi.x() - lo.x(), hi.y() - lo.y(), hi.z() - lo.z()};
  c.volume_m3 = volume * 1e-9;
  c.inertia_over_density_m5 = moments * 1e-15;
  return c;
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

// The steps every builder ends with: the figures of merit of the final spheres, the template in
// its principal frame with the union's exact mass properties, the first validation figures, and
// the visual hull's surface in the body frame (for the Hausdorff distance, validation.h).
void Finish(const Context& ctx,
            const std::string& id,
            const std::string& builder_name,
            const std::vector<Sphere3>& final_spheres,
            const std::vector<std::uint8_t>& hull,
            ClumpBuild& out,
            UnionMassProperties& mass) {
  ClumpBuildSummary& sum = out.summary;
  sum.spheres_after = static_cast<int>(final_spheres.size());
  const Measures m = Measure(ctx, final_spheres);
  sum.iou = m.iou;
  for (const Sphere3& sp : final_spheres)
    sum.spheres_mm.emplace_back(sp.c.x(), sp.c.y(), sp.c.z(), sp.r);
  sum.hull_volume_mm3 = ctx.hull_volume_mm3;
  sum.section_volume_mm3 = ctx.section_volume_mm3;
  out.clump = MakeTemplate(id, builder_name, final_spheres, mass);
  sum.volume_mm3 = mass.volume;
  sum.centroid_mm = mass.centroid;
  sum.principal_axes = mass.principal_axes;
  clump::Validation val;
  val.silhouette_iou_front = m.iou[0];
  val.silhouette_iou_left = m.iou[1];
  val.silhouette_iou_top = m.iou[2];
  val.volume_error_vs_visual_hull = mass.volume / ctx.hull_volume_mm3 - 1.0;
  out.clump.validation = val;
  const Eigen::Matrix3d to_body = mass.principal_axes.transpose();
  sum.visual_hull_surface_mm =
      Transformed(VoxelSurface(ctx.grid, hull), to_body, -to_body * mass.centroid);
}

nlohmann::ordered_json CountTableJson(const std::vector<CountRow>& rows) {
  nlohmann::ordered_json table = nlohmann::ordered_json::array();
  for (const CountRow& r : rows) {
    table.push_back(
        {{"spheres", r.spheres},
         {"volume_mm3", r.volume_mm3},
         {"volume_error_vs_visual_hull", r.volume_error_vs_hull},
         {"volume_error_vs_scaled_sections", r.volume_error_vs_section},
         {"silhouette_iou", {{"front", r.iou[0]}, {"left", r.iou[1]}, {"top", r.iou[2]}}}});
  }
  return table;
}

nlohmann::ordered_json MassPropertiesJson(const UnionMassProperties& mass) {
  auto row = [](const Eigen::Matrix3d& m, int r) {
    return std::vector<double>{m(r, 0), m(r, 1), m(r, 2)};
  };
  return {
      {"method", "exact slices: union-of-discs moments by Green's theorem, Gauss-Legendre along Z"},
      {"relative_error_estimate", mass.relative_error},
      {"centroid_build_frame_mm", {mass.centroid.x(), mass.centroid.y(), mass.centroid.z()}},
      {"inertia_over_density_build_frame_mm5",
       {row(mass.inertia, 0), row(mass.inertia, 1), row(mass.inertia, 2)}},
      {"principal_axes_build_frame",
       {row(mass.principal_axes.transpose(), 0),
        row(mass.principal_axes.transpose(), 1),
        row(mass.principal_axes.transpose(), 2)}}};
}

nlohmann::ordered_json FitJson(const HalfContourFit& h) {
  const auto a = h.fit.polynomial.Paper();
  const auto& b = h.fit.polynomial.scaled();
  return {{"a", std::vector<double>(a.begin(), a.end())},
          {"b_scaled", std::vector<double>(b.begin(), b.end())},
          {"rmse_units", h.fit.rmse_units},
          {"rmse_mm", h.rmse_mm},
          {"inlier_rmse_units", h.fit.inlier_rmse_units},
          {"outliers", h.fit.outliers},
          {"follows", h.fit.follows}};
}

}  // namespace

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

ClumpBuild BuildClump(const vision::PebbleContours& contours, const ClumpBuilderOptions& o) {
  o.Validate();
  ClumpBuild out;
  ClumpBuildSummary& sum = out.summary;
  sum.builder = o.builder;
  Context ctx;
  for (View v : vision::kAllViews) {
    const auto k = static_cast<std::size_t>(v);
    ctx.views[k] = PlaceView(contours.views[k], o.fit, sum.fits[k]);
    for (const auto* half : {&sum.fits[k].upper, &sum.fits[k].lower}) {
      if (!half->fit.follows) {
        sum.flags.push_back(
            fmt::format("{} {} curve: eq. (1) does not follow it (RMSE {:.2f} "
                        "units, {:.3f} mm)",
                        ToString(v),
                        half == &sum.fits[k].upper ? "upper" : "lower",
                        half->fit.rmse_units,
                        half->rmse_mm));
      }
    }
  }
  PlacedView& front = ctx.views[static_cast<std::size_t>(View::kFront)];
  PlacedView& left = ctx.views[static_cast<std::size_t>(View::kLeft)];
  PlacedView& top = ctx.views[static_cast<std::size_t>(View::kTop)];
  const double length = std::max(front.chord_mm, top.chord_mm);
  const double h = length / o.voxels_along_length;

  // Directions: match profiles (see the header).
  {
    const double cell = h / 2.0;
    const Raster rf = RasterOf(front.fitted, cell, 2 * cell);
    const Raster rt = RasterOf(top.fitted, cell, 2 * cell);
    const Raster rl = RasterOf(left.fitted, cell, 2 * cell);
    sum.top_x_flipped = ShouldFlip(rf, 0, rt, 0, 0.5 * length);
    sum.left_y_flipped = ShouldFlip(rt, 1, rl, 0, 0.5 * left.chord_mm);
    sum.left_z_flipped = ShouldFlip(rf, 1, rl, 1, front.v_half);
    if (sum.top_x_flipped) top.sh = -1;
    if (sum.left_y_flipped) left.sh = -1;
    if (sum.left_z_flipped) left.sv = -1;
    for (View v : vision::kAllViews) {
      ctx.views[static_cast<std::size_t>(v)].Rebuild(contours.views[static_cast<std::size_t>(v)]);
    }
  }

  // The voxel grid over the three views' extents.
  const double half_x = 0.5 * length + 3 * h;
  const double half_y = std::max(0.5 * left.chord_mm, top.v_half) + 3 * h;
  const double half_z = std::max(front.v_half, left.v_half) + 3 * h;
  ctx.grid.h = h;
  ctx.grid.lo = Vector3d(-half_x, -half_y, -half_z);
  ctx.grid.nx = static_cast<int>(std::ceil(2 * half_x / h));
  ctx.grid.ny = static_cast<int>(std::ceil(2 * half_y / h));
  ctx.grid.nz = static_cast<int>(std::ceil(2 * half_z / h));
  for (View v : vision::kAllViews) {
    const auto k = static_cast<std::size_t>(v);
    const auto [a, b] = kViewAxes[k];
    const Vector2d lo(ctx.grid.lo[a], ctx.grid.lo[b]);
    const Vector2d hi(lo.x() + ctx.grid.h * (a == 0 ? ctx.grid.nx : ctx.grid.ny),
                      lo.y() + ctx.grid.h * (b == 1 ? ctx.grid.ny : ctx.grid.nz));
    ctx.detected[k] = Raster(lo, hi, h / 2.0);
    Fill(ctx.detected[k], ctx.views[k].detected);
  }
  // The visual hull of the fitted silhouettes.
  std::vector<std::uint8_t> hull(ctx.grid.size(), 0);
  {
    const double cell = h / 2.0;
    const Raster rf = RasterOf(front.fitted, cell, 2 * cell);
    const Raster rt = RasterOf(top.fitted, cell, 2 * cell);
    const Raster rl = RasterOf(left.fitted, cell, 2 * cell);
    std::size_t n = 0;
    for (int k = 0; k < ctx.grid.nz; ++k) {
      for (int j = 0; j < ctx.grid.ny; ++j) {
        for (int i = 0; i < ctx.grid.nx; ++i) {
          const Vector3d p = ctx.grid.Center(i, j, k);
          if (rf.Contains({p.x(), p.z()}) && rt.Contains({p.x(), p.y()}) &&
              rl.Contains({p.y(), p.z()})) {
            hull[ctx.grid.Index(i, j, k)] = 1;
            ++n;
          }
        }
      }
    }
    ctx.hull_volume_mm3 = static_cast<double>(n) * std::pow(h, 3);
  }
  // The scaled-section solid: the left silhouette scaled to the front's height and the top's
  // width at each X (exact for an ellipsoid).
  {
    const double area = Area(left.fitted);
    constexpr int kSteps = 800;
    double v = 0.0;
    for (int s = 0; s < kSteps; ++s) {
      const double X = -0.5 * length + length * (s + 0.5) / kSteps;
      double z_lo, z_hi, y_lo, y_hi;
      if (!front.RangeAt(X, z_lo, z_hi) || !top.RangeAt(X, y_lo, y_hi)) continue;
      v += area * (0.5 * (z_hi - z_lo) / left.v_half) *
           (0.5 * (y_hi - y_lo) / (0.5 * left.chord_mm)) * (length / kSteps);
    }
    ctx.section_volume_mm3 = v;
  }

  std::vector<Sphere3> final_spheres;
  if (o.builder == Builder::kThreeView) {
    const std::vector<Sphere3> all = ThreeViewSpheres(ctx, o);
    if (all.empty()) throw Error(fmt::format("{}: the three views make no sphere", contours.id));
    sum.spheres_before = static_cast<int>(all.size());
    Coverage coverage(ctx.grid, all);
    for (std::size_t e : Extremes(all)) coverage.Protect(e);
    const double initial = static_cast<double>(coverage.covered());
    std::vector<int> counts = o.table_counts;
    std::sort(counts.rbegin(), counts.rend());
    std::size_t next_row = 0;
    bool final_taken = false;
    auto take_rows = [&] {
      while (next_row < counts.size() &&
             static_cast<std::size_t>(counts[next_row]) >= coverage.alive()) {
        if (static_cast<std::size_t>(counts[next_row]) == coverage.alive() ||
            coverage.alive() == all.size()) {
          sum.table.push_back(Row(ctx, coverage.Alive()));
          sum.table.back().spheres = std::min(counts[next_row], static_cast<int>(all.size()));
        }
        ++next_row;
      }
    };
    take_rows();
    while (coverage.alive() > 1) {
      const std::size_t s = coverage.Cheapest();
      const bool too_lossy = static_cast<double>(coverage.covered() - coverage.unique(s)) <
                             (1.0 - o.volume_tolerance) * initial;
      if (!final_taken && (static_cast<int>(coverage.alive()) <= o.target_spheres || too_lossy)) {
        final_spheres = coverage.Alive();
        final_taken = true;
      }
      if (final_taken && next_row >= counts.size()) break;
      coverage.Remove(s);
      take_rows();
    }
    if (!final_taken) final_spheres = coverage.Alive();
    std::sort(sum.table.begin(), sum.table.end(), [](const CountRow& a, const CountRow& b) {
      return a.spheres < b.spheres;
    });
  } else {
    final_spheres = GreedyClump(ctx, hull, o, sum, contours.id);
  }
  for (View v : vision::kAllViews) {
    const auto k = static_cast<std::size_t>(v);
    sum.silhouettes_mm[k] = ctx.views[k].detected;
  }
  UnionMassProperties mass;
  Finish(ctx, contours.id, std::string(ToString(o.builder)), final_spheres, hull, out, mass);

  nlohmann::ordered_json d;
  d["builder"] = std::string(ToString(o.builder));
  d["source"] = {{"photo_set", contours.views[0].image.parent_path().string()},
                 {"images",
                  {{"front", contours.views[0].image.filename().string()},
                   {"left", contours.views[1].image.filename().string()},
                   {"top", contours.views[2].image.filename().string()}}},
                 {"dimensions_mm_from_views",
                  {{"length", contours.length_mm},
                   {"width", contours.width_mm},
                   {"height", contours.height_mm}}}};
  d["options"] = {{"fit_loss", std::string(ToString(o.fit.loss))},
                  {"fit_loss_scale_units", o.fit.loss_scale_units},
                  {"circles_front", o.circles_front},
                  {"circles_left", o.circles_left},
                  {"target_spheres", o.target_spheres},
                  {"volume_tolerance", o.volume_tolerance},
                  {"voxels_along_length", o.voxels_along_length}};
  d["spheres_before_streamlining"] = sum.spheres_before;
  d["spheres"] = sum.spheres_after;
  d["flips"] = {
      {"top_x", sum.top_x_flipped}, {"left_y", sum.left_y_flipped}, {"left_z", sum.left_z_flipped}};
  for (View v : vision::kAllViews) {
    const auto k = static_cast<std::size_t>(v);
    d["fits"][std::string(ToString(v))] = {{"mm_per_unit", contours.views[k].mm_per_unit()},
                                           {"upper", FitJson(sum.fits[k].upper)},
                                           {"lower", FitJson(sum.fits[k].lower)}};
  }
  d["flags"] = sum.flags;
  d["mass_properties"] = MassPropertiesJson(mass);
  d["volume_mm3"] = sum.volume_mm3;
  d["visual_hull_volume_mm3"] = sum.hull_volume_mm3;
  d["scaled_section_volume_mm3"] = sum.section_volume_mm3;
  d["count_table"] = CountTableJson(sum.table);
  out.clump.details_json = d.dump();
  return out;
}

// --- mesh import --------------------------------------------------------------------------------

namespace {

// Volume, centroid and second moments of a closed mesh's solid, by the divergence theorem: the
// signed tetrahedra from the origin to each triangle (Tonon's closed forms).
struct SolidMoments {
  double volume = 0.0;
  Vector3d centroid = Vector3d::Zero();
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  // about the centroid, over density
};

SolidMoments MomentsOfClosedMesh(const TriangleMesh& mesh) {
  double v = 0.0;
  Vector3d first = Vector3d::Zero();
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();
  for (const auto& t : mesh.triangles) {
    const Vector3d& a = mesh.vertices[static_cast<std::size_t>(t[0])];
    const Vector3d& b = mesh.vertices[static_cast<std::size_t>(t[1])];
    const Vector3d& c = mesh.vertices[static_cast<std::size_t>(t[2])];
    const double det = a.dot(b.cross(c));
    const Vector3d sum = a + b + c;
    v += det / 6.0;
    first += det / 24.0 * sum;
    second += det / 120.0 *
              (a * a.transpose() + b * b.transpose() + c * c.transpose() + sum * sum.transpose());
  }
  if (v < 0.0) {  // inward-facing triangles
    v = -v;
    first = -first;
    second = -second;
  }
  SolidMoments m;
  m.volume = v;
  if (!(v > 0.0)) return m;
  m.centroid = first / v;
  const Eigen::Matrix3d m2 = second - v * m.centroid * m.centroid.transpose();
  m.inertia = Eigen::Matrix3d::Identity() * m2.trace() - m2;
  return m;
}

// Fills the raster cells whose centres lie in the projection of a triangle (a, b: 2D corners).
void FillTriangle(Raster& r, const Vector2d& a, const Vector2d& b, const Vector2d& c) {
  const Vector2d lo = a.cwiseMin(b).cwiseMin(c), hi = a.cwiseMax(b).cwiseMax(c);
  const int x0 = std::max(0, static_cast<int>(std::floor((lo.x() - r.lo.x()) / r.cell - 0.5)));
  const int x1 = std::min(r.nx - 1, static_cast<int>(std::ceil((hi.x() - r.lo.x()) / r.cell)));
  const int y0 = std::max(0, static_cast<int>(std::floor((lo.y() - r.lo.y()) / r.cell - 0.5)));
  const int y1 = std::min(r.ny - 1, static_cast<int>(std::ceil((hi.y() - r.lo.y()) / r.cell)));
  auto edge = [](const Vector2d& p, const Vector2d& q, const Vector2d& x) {
    return (q.x() - p.x()) * (x.y() - p.y()) - (q.y() - p.y()) * (x.x() - p.x());
  };
  const double area = edge(a, b, c);
  if (area == 0.0) return;  // seen edge-on
  for (int iy = y0; iy <= y1; ++iy) {
    for (int ix = x0; ix <= x1; ++ix) {
      const Vector2d p = r.Center(ix, iy);
      const double w0 = edge(b, c, p) / area, w1 = edge(c, a, p) / area, w2 = edge(a, b, p) / area;
      if (w0 >= 0.0 && w1 >= 0.0 && w2 >= 0.0) r.at(ix, iy) = 1;
    }
  }
}

}  // namespace

ClumpBuild BuildClumpFromMesh(const TriangleMesh& input,
                              const std::string& id,
                              const std::string& source,
                              const ClumpBuilderOptions& o) {
  o.Validate();
  const MeshProperties props = MeasureMesh(input);
  if (!props.closed) {
    throw Error::BadFile(source,
                         fmt::format("the mesh ({} vertices, {} triangles) is not closed: expected "
                                     "a closed, manifold surface (a watertight scan), every edge "
                                     "shared by exactly two triangles",
                                     input.vertices.size(),
                                     input.triangles.size()));
  }
  const SolidMoments solid = MomentsOfClosedMesh(input);
  const double extent = (props.hi - props.lo).norm();
  if (!(solid.volume > 1e-9 * extent * extent * extent)) {
    throw Error::BadFile(source, "the mesh encloses no volume: expected a solid");
  }
  ClumpBuild out;
  ClumpBuildSummary& sum = out.summary;
  sum.builder = Builder::kVisualHull;
  if (props.self_intersecting) {
    sum.flags.push_back("the mesh intersects itself: the inside test may misjudge some voxels");
  }
  // Its principal frame: X along the smallest moment (the length), Z along the largest.
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(solid.inertia);
  Eigen::Matrix3d axes = eig.eigenvectors();  // ascending moments: X, Y, Z
  if (axes.determinant() < 0) axes.col(2) = -axes.col(2);
  const Eigen::Matrix3d to_frame = axes.transpose();
  const TriangleMesh mesh = Transformed(input, to_frame, -to_frame * solid.centroid);
  // Only its box is needed here: the mesh was measured and checked above.
  const Eigen::AlignedBox3d placed = BoundingBox(mesh);
  const Vector3d size = placed.sizes();
  const double h = size.x() / o.voxels_along_length;

  Context ctx;
  ctx.grid.h = h;
  ctx.grid.lo = placed.min() - Vector3d::Constant(3 * h);
  ctx.grid.nx = static_cast<int>(std::ceil((size.x() + 6 * h) / h));
  ctx.grid.ny = static_cast<int>(std::ceil((size.y() + 6 * h) / h));
  ctx.grid.nz = static_cast<int>(std::ceil((size.z() + 6 * h) / h));
  // The three silhouettes: the projected triangles, on the IoU rasters.
  for (std::size_t k = 0; k < 3; ++k) {
    const auto [a, b] = kViewAxes[k];
    const Vector2d lo(ctx.grid.lo[a], ctx.grid.lo[b]);
    const Vector2d hi(lo.x() + ctx.grid.h * (a == 0 ? ctx.grid.nx : ctx.grid.ny),
                      lo.y() + ctx.grid.h * (b == 1 ? ctx.grid.ny : ctx.grid.nz));
    ctx.detected[k] = Raster(lo, hi, h / 2.0);
    for (const auto& t : mesh.triangles) {
      const Vector3d& p = mesh.vertices[static_cast<std::size_t>(t[0])];
      const Vector3d& q = mesh.vertices[static_cast<std::size_t>(t[1])];
      const Vector3d& r = mesh.vertices[static_cast<std::size_t>(t[2])];
      FillTriangle(ctx.detected[k], {p[a], p[b]}, {q[a], q[b]}, {r[a], r[b]});
    }
  }
  // The solid on the voxel grid, and the visual hull of its silhouettes.
  const std::vector<std::uint8_t> inside =
      InsideGrid(mesh, ctx.grid.lo, h, ctx.grid.nx, ctx.grid.ny, ctx.grid.nz);
  std::vector<std::uint8_t> hull(ctx.grid.size(), 0);
  std::size_t hull_count = 0;
  for (int k = 0; k < ctx.grid.nz; ++k) {
    for (int j = 0; j < ctx.grid.ny; ++j) {
      for (int i = 0; i < ctx.grid.nx; ++i) {
        const Vector3d p = ctx.grid.Center(i, j, k);
        if (ctx.detected[0].Contains({p.x(), p.z()}) && ctx.detected[1].Contains({p.y(), p.z()}) &&
            ctx.detected[2].Contains({p.x(), p.y()})) {
          hull[ctx.grid.Index(i, j, k)] = 1;
          ++hull_count;
        }
      }
    }
  }
  ctx.hull_volume_mm3 = static_cast<double>(hull_count) * std::pow(h, 3);
  ctx.section_volume_mm3 = solid.volume;  // the truth: the greedy cover stops short of it
  std::vector<Sphere3> final_spheres = GreedyClump(ctx, inside, o, sum, id);
  // Volume matching: inscribed spheres leave the solid's edges and corners empty (6 % of an
  // ellipsoid with 80 spheres). Every sphere but the extremal ones (which hold the dimensions)
  // grows by one factor, found by bisection on the voxel volume, until the union holds the
  // solid's volume, each no further than the solid's bounding box; the factor is recorded.
  double inflation = 1.0;
  {
    const std::vector<std::size_t> extremes = Extremes(final_spheres);
    auto inflated = [&](double f) {
      std::vector<Sphere3> grown = final_spheres;
      for (std::size_t i = 0; i < grown.size(); ++i) {
        if (std::find(extremes.begin(), extremes.end(), i) != extremes.end()) continue;
        const Vector3d room = (placed.max() - grown[i].c).cwiseMin(grown[i].c - placed.min());
        grown[i].r = std::min(grown[i].r * f, std::max(grown[i].r, room.minCoeff()));
      }
      return grown;
    };
    if (Measure(ctx, final_spheres).volume_mm3 < solid.volume) {
      double lo = 1.0, hi = 1.25;
      for (int step = 0; step < 14; ++step) {
        const double mid = 0.5 * (lo + hi);
        (Measure(ctx, inflated(mid)).volume_mm3 < solid.volume ? lo : hi) = mid;
      }
      inflation = 0.5 * (lo + hi);
      final_spheres = inflated(inflation);
    }
  }
  UnionMassProperties mass;
  Finish(ctx, id, "mesh-import", final_spheres, hull, out, mass);
  sum.truth_volume_mm3 = solid.volume;
  const Eigen::Matrix3d to_body = mass.principal_axes.transpose();
  sum.truth_surface_mm = Transformed(mesh, to_body, -to_body * mass.centroid);

  nlohmann::ordered_json d;
  d["builder"] = "mesh-import";
  d["source"] = {{"mesh", source},
                 {"vertices", input.vertices.size()},
                 {"triangles", input.triangles.size()},
                 {"volume_mm3", solid.volume},
                 {"self_intersecting", props.self_intersecting},
                 {"dimensions_mm_along_principal_axes", {size.x(), size.y(), size.z()}}};
  d["options"] = {{"target_spheres", o.target_spheres},
                  {"voxels_along_length", o.voxels_along_length}};
  d["volume_matching_radius_factor"] = inflation;
  d["spheres_before_streamlining"] = sum.spheres_before;
  d["spheres"] = sum.spheres_after;
  d["flags"] = sum.flags;
  d["mass_properties"] = MassPropertiesJson(mass);
  d["volume_mm3"] = sum.volume_mm3;
  d["visual_hull_volume_mm3"] = sum.hull_volume_mm3;
  d["count_table"] = CountTableJson(sum.table);
  out.clump.details_json = d.dump();
  return out;
}

std::string ClumpFigureSvg(const ClumpBuild& build) {
  const ClumpBuildSummary& sum = build.summary;
  // One panel per view, side by side, at a common scale (px per mm).
  std::array<Vector2d, 3> lo, hi;
  double width_mm = 0.0, height_mm = 0.0;
  for (std::size_t v = 0; v < 3; ++v) {
    lo[v] = Vector2d::Constant(1e300);
    hi[v] = Vector2d::Constant(-1e300);
    for (const Vector2d& p : sum.silhouettes_mm[v]) {
      lo[v] = lo[v].cwiseMin(p);
      hi[v] = hi[v].cwiseMax(p);
    }
    const auto [a, b] = kViewAxes[v];
    for (const Eigen::Vector4d& s : sum.spheres_mm) {
      lo[v] = lo[v].cwiseMin(Vector2d(s[a] - s[3], s[b] - s[3]));
      hi[v] = hi[v].cwiseMax(Vector2d(s[a] + s[3], s[b] + s[3]));
    }
    width_mm += hi[v].x() - lo[v].x();
    height_mm = std::max(height_mm, hi[v].y() - lo[v].y());
  }
  const double scale = 900.0 / width_mm, pad = 20.0, title = 44.0;
  const double total_w = 900.0 + 4 * pad, total_h = height_mm * scale + 2 * pad + title + 20.0;
  std::string svg = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{:.0f}\" height=\"{:.0f}\" "
      "viewBox=\"0 0 {:.0f} {:.0f}\" font-family=\"sans-serif\">\n"
      "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
      "<text x=\"{:.0f}\" y=\"24\" font-size=\"16\">{}: {}</text>\n",
      total_w,
      total_h,
      total_w,
      total_h,
      pad,
      build.clump.id,
      sum.BriefReport());
  static constexpr std::array<const char*, 3> kNames = {"front (X-Z)", "left (Y-Z)", "top (X-Y)"};
  double x0 = pad;
  for (std::size_t v = 0; v < 3; ++v) {
    // Panel coordinates: x to the right, the view's vertical axis up.
    auto px = [&](const Vector2d& p) {
      return Vector2d(x0 + (p.x() - lo[v].x()) * scale, title + pad + (hi[v].y() - p.y()) * scale);
    };
    svg += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" font-size=\"13\">{}, IoU {:.3f}</text>\n",
                       x0,
                       title + 8.0,
                       kNames[v],
                       sum.iou[v]);
    const auto [a, b] = kViewAxes[v];
    for (const Eigen::Vector4d& s : sum.spheres_mm) {
      const Vector2d c = px(Vector2d(s[a], s[b]));
      svg += fmt::format(
          "<circle cx=\"{:.2f}\" cy=\"{:.2f}\" r=\"{:.2f}\" fill=\"#3a7bd5\" "
          "fill-opacity=\"0.25\" stroke=\"#1d4f91\" stroke-width=\"0.6\"/>\n",
          c.x(),
          c.y(),
          s[3] * scale);
    }
    std::string path;
    for (const Vector2d& p : sum.silhouettes_mm[v]) {
      const Vector2d q = px(p);
      path += fmt::format("{}{:.2f},{:.2f}", path.empty() ? "M" : " L", q.x(), q.y());
    }
    svg += fmt::format("<path d=\"{} Z\" fill=\"none\" stroke=\"#d62728\" stroke-width=\"1.5\"/>\n",
                       path);
    x0 += (hi[v].x() - lo[v].x()) * scale + pad;
  }
  svg += "</svg>\n";
  return svg;
}

}  // namespace pebbledem::geometry
