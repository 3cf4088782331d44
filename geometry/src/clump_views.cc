// A view's fitted curves and detected outline placed in the build frame, and the matching of
// two views' thickness profiles (which to mirror).

#include "clump_build_parts.h"

#include <algorithm>

#include <fmt/format.h>

#include "pebbledem/core/error.h"

namespace pebbledem::geometry::internal {

using vision::View;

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

}  // namespace pebbledem::geometry::internal
