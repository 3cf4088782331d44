// The clump builders on one shipped sample's contours (pebble-01, from its photographs once). The
// baseline in the same run is the six eq. (1) fits that both builders start from, so the figures
// to read are each builder's cost in those fits:
//   build/release/bench/clump_bench --benchmark_repetitions=5
#include <benchmark/benchmark.h>

#include "pebbledem/geometry/clump_builder.h"
#include "pebbledem/geometry/contour_fit.h"
#include "pebbledem/vision/contour.h"

namespace {
using namespace pebbledem;

const vision::PebbleContours& Contours() {
  static const vision::PebbleContours c =
      vision::ExtractContours(vision::LoadPhotoSet(std::filesystem::path(PEBBLEDEM_SAMPLES_DIR) /
                                                   "photosets" / "pebble-01"),
                              vision::ContourOptions{});
  return c;
}

void BM_SixContourFits(benchmark::State& state) {
  const auto& c = Contours();
  for (auto _ : state) {
    for (const auto& v : c.views) {
      benchmark::DoNotOptimize(geometry::FitContour(v.x, v.z_upper, {}).rmse_units);
      benchmark::DoNotOptimize(geometry::FitContour(v.x, v.z_lower, {}).rmse_units);
    }
  }
}
BENCHMARK(BM_SixContourFits)->Unit(benchmark::kMillisecond);

void BM_Builder(benchmark::State& state, geometry::Builder builder) {
  const auto& c = Contours();
  geometry::ClumpBuilderOptions o;
  o.builder = builder;
  for (auto _ : state) {
    const geometry::ClumpBuild r = geometry::BuildClump(c, o);
    benchmark::DoNotOptimize(r.clump.volume_m3);
    state.counters["spheres"] = static_cast<double>(r.clump.spheres.size());
  }
}
BENCHMARK_CAPTURE(BM_Builder, three_view, geometry::Builder::kThreeView)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Builder, visual_hull, geometry::Builder::kVisualHull)
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
