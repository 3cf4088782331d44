// The clump builders on one shipped sample's contours (pebble-01, from its photographs once). The
// baseline in the same run is the six eq. (1) fits that both builders start from, so the figures
// to read are each builder's cost in those fits; then validation's kernels on the built
// three-view clump (exact mass properties, the CGAL mesh, its checks, the Hausdorff distance),
// read against the three-view build in the same run:
//   build/release/bench/clump_bench --benchmark_repetitions=5
#include <benchmark/benchmark.h>

#include "pebbledem/geometry/clump_builder.h"
#include "pebbledem/geometry/contour_fit.h"
#include "pebbledem/geometry/mass_properties.h"
#include "pebbledem/geometry/mesh.h"
#include "pebbledem/geometry/validation.h"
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

const geometry::ClumpBuild& Built() {
  static const geometry::ClumpBuild b = geometry::BuildClump(Contours(), {});
  return b;
}

void BM_UnionMassProperties(benchmark::State& state) {
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        geometry::ComputeUnionMassProperties(Built().summary.spheres_mm).volume);
  }
}
BENCHMARK(BM_UnionMassProperties)->Unit(benchmark::kMillisecond);

void BM_UnionMesh(benchmark::State& state) {
  const int subdivisions = static_cast<int>(state.range(0));
  for (auto _ : state) {
    const auto mesh = geometry::MeshUnionOfSpheres(Built().summary.spheres_mm, subdivisions);
    state.counters["triangles"] = static_cast<double>(mesh.triangles.size());
  }
}
BENCHMARK(BM_UnionMesh)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

void BM_MeasureMesh(benchmark::State& state) {
  const auto mesh = geometry::MeshUnionOfSpheres(Built().summary.spheres_mm, 2);
  for (auto _ : state) benchmark::DoNotOptimize(geometry::MeasureMesh(mesh).volume);
}
BENCHMARK(BM_MeasureMesh)->Unit(benchmark::kMillisecond);

void BM_ValidateClump(benchmark::State& state) {
  for (auto _ : state) {
    geometry::ClumpBuild b = Built();
    benchmark::DoNotOptimize(geometry::ValidateClump(b, {}).vertices.size());
  }
}
BENCHMARK(BM_ValidateClump)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
