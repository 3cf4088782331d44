#include "pebbledem/geometry/clump_builder.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "clump_build_parts.h"
#include "pebbledem/core/error.h"
#include "pebbledem/geometry/mass_properties.h"
#include "pebbledem/geometry/mesh.h"

namespace pebbledem::geometry {
using Eigen::Vector2d;
using Eigen::Vector3d;
using internal::Area;
using internal::Context;
using internal::CountTableJson;
using internal::Coverage;
using internal::Extremes;
using internal::Fill;
using internal::Finish;
using internal::FitJson;
using internal::GreedyClump;
using internal::kViewAxes;
using internal::MassPropertiesJson;
using internal::PlacedView;
using internal::PlaceView;
using internal::Raster;
using internal::RasterOf;
using internal::Row;
using internal::ShouldFlip;
using internal::Sphere3;
using internal::ThreeViewSpheres;
using vision::View;

std::string_view ToString(Builder builder) {
  return kBuilderNames.Name(builder);
}

Builder BuilderFromString(std::string_view name) {
  return kBuilderNames.Parse(name);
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

}  // namespace pebbledem::geometry
