// Throughput of the DEM engine on a bed of about 70,000 spheres (the paper's 70,695) in the
// paper's container, under a pressing plate moving down: plain spheres and two-sphere clumps,
// local damping off and on, at 1 and 2 threads. Reports sphere-steps per second and memory per
// sphere. bench/liggghts_compare.sh runs the same sphere bed in LIGGGHTS-PUBLIC for the ratio.
//
//   build/release/bench/solver_bench --benchmark_filter=SphereBed --benchmark_repetitions=3

#include <omp.h>
#include <sys/resource.h>

#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdlib>

#include "pebbledem/solver/scene.h"

namespace {

using Eigen::Vector3d;
using pebbledem::clump::ClumpTemplate;
using pebbledem::solver::Scene;
using pebbledem::solver::SceneOptions;

constexpr double kRadius = 0.00245;  // 70 x 48 spheres of 4.9 mm per layer
constexpr double kLength = 0.343, kWidth = 0.236;
constexpr int kLayers = 21;          // 70 * 48 * 21 = 70,560 spheres
constexpr double kTimeStep = 5e-7;   // stable with ks = 2.4e7 and six contacts a sphere
constexpr double kPlateSpeed = 0.1;  // m/s, fast enough to load the bed in the run
constexpr int kStepsPerIteration = 100;
constexpr int kWarmupSteps = 2000;

ClumpTemplate Dumbbell(double r) {
  ClumpTemplate t = pebbledem::clump::MakeSingleSphere("dumbbell", r);
  const double v1 = t.volume_m3;
  t.spheres = {{Vector3d(-r, 0, 0), r}, {Vector3d(r, 0, 0), r}};
  t.volume_m3 = 2 * v1;
  t.inertia_over_density_m5 = Vector3d(0.8 * v1 * r * r, 2.8 * v1 * r * r, 2.8 * v1 * r * r);
  return t;
}

// A simple cubic lattice of spheres (or of dumbbells along x) filling the container floor,
// each touching its six neighbours by a hair (overlap 1e-5 of the diameter: about three
// contacts per sphere, as in a settled random bed), with the plate just above.
Scene MakeBed(bool clumps, double local_damping) {
  SceneOptions o;
  o.local_damping = local_damping;
  o.time_step_s = kTimeStep;
  Scene scene(o);
  scene.AddPlane(Vector3d::Zero(), Vector3d::UnitZ());
  scene.AddPlane(Vector3d(-kLength / 2, 0, 0), Vector3d::UnitX());
  scene.AddPlane(Vector3d(kLength / 2, 0, 0), -Vector3d::UnitX());
  scene.AddPlane(Vector3d(0, -kWidth / 2, 0), Vector3d::UnitY());
  scene.AddPlane(Vector3d(0, kWidth / 2, 0), -Vector3d::UnitY());
  const double pitch = 2.0 * kRadius * (1.0 - 1e-5);
  const int t = scene.AddTemplate(clumps ? Dumbbell(kRadius)
                                         : pebbledem::clump::MakeSingleSphere("s", kRadius));
  const int nx = static_cast<int>(kLength / pitch);
  const int ny = static_cast<int>(kWidth / pitch);
  const int step_x = clumps ? 2 : 1;
  for (int k = 0; k < kLayers; ++k) {
    for (int j = 0; j < ny; ++j) {
      for (int i = 0; i + step_x <= nx; i += step_x) {
        const double x = -kLength / 2 + pitch * (i + 0.5 * step_x);
        const double y = -kWidth / 2 + pitch * (j + 0.5);
        scene.AddClump(
            {.template_index = t, .position = Vector3d(x, y, kRadius * (1.0 - 1e-5) + pitch * k)});
      }
    }
  }
  const double top = pitch * kLayers;
  const int plate = scene.AddBox(Vector3d(0, 0, top + 0.005 + 0.0002), Vector3d(0.05, 0.05, 0.005));
  scene.SetWallVelocity(plate, Vector3d(0, 0, -kPlateSpeed));
  scene.Step(kWarmupSteps);
  return scene;
}

void RunBed(benchmark::State& state, bool clumps, double local_damping) {
  const int threads = static_cast<int>(state.range(0));
  omp_set_num_threads(threads);
  Scene scene = MakeBed(clumps, local_damping);
  const pebbledem::solver::StepStatistics before = scene.statistics();
  for (auto _ : state) scene.Step(kStepsPerIteration);
  const pebbledem::solver::StepStatistics after = scene.statistics();
  const double total = after.seconds_neighbors + after.seconds_contacts + after.seconds_integrate +
                       after.seconds_other - before.seconds_neighbors - before.seconds_contacts -
                       before.seconds_integrate - before.seconds_other;
  state.counters["share_neighbors"] = (after.seconds_neighbors - before.seconds_neighbors) / total;
  state.counters["share_contacts"] = (after.seconds_contacts - before.seconds_contacts) / total;
  state.counters["share_integrate"] = (after.seconds_integrate - before.seconds_integrate) / total;
  state.counters["share_other"] = (after.seconds_other - before.seconds_other) / total;
  const double spheres = scene.num_spheres();
  state.counters["spheres"] = spheres;
  state.counters["sphere_steps_per_s"] = benchmark::Counter(
      spheres * kStepsPerIteration, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["scene_bytes_per_sphere"] = static_cast<double>(scene.MemoryBytes()) / spheres;
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  state.counters["peak_rss_bytes_per_sphere"] =
      1024.0 * static_cast<double>(usage.ru_maxrss) / spheres;
  state.counters["contacts_per_sphere"] = scene.statistics().active_contacts / spheres;
  state.counters["rebuilds"] = static_cast<double>(scene.statistics().neighbor_rebuilds);
}

void BM_SphereBed(benchmark::State& state) {
  RunBed(state, false, 0.0);
}
void BM_SphereBedLocalDamping(benchmark::State& state) {
  RunBed(state, false, 0.7);
}
void BM_ClumpBed(benchmark::State& state) {
  RunBed(state, true, 0.0);
}
void BM_ClumpBedLocalDamping(benchmark::State& state) {
  RunBed(state, true, 0.7);
}

BENCHMARK(BM_SphereBed)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3.0);
BENCHMARK(BM_SphereBedLocalDamping)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(3.0);
BENCHMARK(BM_ClumpBed)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3.0);
BENCHMARK(BM_ClumpBedLocalDamping)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(3.0);

}  // namespace

BENCHMARK_MAIN();
