// 2D polygons on boolean grids: inside, distance to the boundary, area, scanline fill, IoU.

#include "clump_build_parts.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "pebbledem/core/check.h"

namespace pebbledem::geometry::internal {

using vision::View;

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

}  // namespace pebbledem::geometry::internal
