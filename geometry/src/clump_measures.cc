// A sphere set's figures of merit: its volume on the voxel grid, its IoU in each view, and the
// count table's rows.

#include "clump_build_parts.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace pebbledem::geometry::internal {

using vision::View;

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

}  // namespace pebbledem::geometry::internal
