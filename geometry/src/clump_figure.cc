// The SVG figure of a clump beside its views.

#include "pebbledem/geometry/clump_builder.h"

#include <algorithm>

#include <fmt/format.h>

#include "clump_build_parts.h"
#include "pebbledem/geometry/mass_properties.h"
#include "pebbledem/geometry/mesh.h"

namespace pebbledem::geometry {
using Eigen::Vector2d;
using Eigen::Vector3d;
using internal::kViewAxes;
using vision::View;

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
