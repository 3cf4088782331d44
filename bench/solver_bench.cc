// Throughput of the DEM engine on a bed of about 70,000 spheres (the paper's 70,695) in the
// paper's container, under a pressing plate moving down: plain spheres and two-sphere clumps in
// a lattice, and a rained and settled random bed of spheres of 4-7 mm, local damping off and
// on, at 1 and 2 threads. Reports sphere-steps per second and memory per sphere.
// bench/liggghts_compare.sh runs the same sphere beds in LIGGGHTS-PUBLIC for the ratio.
//
//   build/release/bench/solver_bench --benchmark_filter=^BM_SphereBed --benchmark_repetitions=3
//
// The random bed takes about 14 minutes to rain and settle on two cores; it is made once per
// process, or read from (and, the first time, written to) the LIGGGHTS data file that
// PEBBLEDEM_BENCH_BED names.
//
// BM_Specimen steps a specimen of multi-sphere clumps made by `pebbledem simulate` (the
// checkpoint RUN/specimen/scene.bin, named by PEBBLEDEM_BENCH_SPECIMEN) as it lies, at the
// paper's local damping: the workload of the settle and compression stages of a paper-scale run.
//
//   PEBBLEDEM_BENCH_SPECIMEN=RUN/specimen/scene.bin build/release/bench/solver_bench
//     --benchmark_filter=^BM_Specimen

#include <omp.h>
#include <sys/resource.h>

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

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
constexpr double kPlateSpeed = 0.1;  // m/s (it reaches the bed after about 4,000 steps)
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

// The plate 0.2 mm above `top`, moving down, and the warm-up steps.
void AddPlateAndWarmUp(Scene& scene, double top) {
  const int plate = scene.AddBox(Vector3d(0, 0, top + 0.005 + 0.0002), Vector3d(0.05, 0.05, 0.005));
  scene.SetWallVelocity(plate, Vector3d(0, 0, -kPlateSpeed));
  scene.Step(kWarmupSteps);
}

// The container's floor and four walls.
void AddContainer(Scene& scene) {
  scene.AddPlane(Vector3d::Zero(), Vector3d::UnitZ());
  scene.AddPlane(Vector3d(-kLength / 2, 0, 0), Vector3d::UnitX());
  scene.AddPlane(Vector3d(kLength / 2, 0, 0), -Vector3d::UnitX());
  scene.AddPlane(Vector3d(0, -kWidth / 2, 0), Vector3d::UnitY());
  scene.AddPlane(Vector3d(0, kWidth / 2, 0), -Vector3d::UnitY());
}

// A simple cubic lattice of spheres (or of dumbbells along x) filling the container floor,
// each touching its six neighbours by a hair (overlap 1e-5 of the diameter; after the warm-up
// about 0.7 contacts and 3 candidate pairs a sphere), with the plate just above.
Scene MakeBed(bool clumps, double local_damping) {
  SceneOptions o;
  o.local_damping = local_damping;
  o.time_step_s = kTimeStep;
  Scene scene(o);
  AddContainer(scene);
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
  AddPlateAndWarmUp(scene, top);
  return scene;
}

// The random bed: kRandomSpheres spheres of diameter uniform in 4-7 mm (seed 1), on a jittered
// grid of 7.14 mm pitch in 45 layers over the container floor, rained and settled with springs
// a hundredth of the paper's (overlaps under 1 % of a radius, a step ten times longer): 0.16 s
// under five times gravity and local damping 0.3 (the fall), then under gravity and damping 0.7
// until the mean unbalanced-force ratio is under 0.02 (at most 0.15 s), then the springs
// stiffened to the paper's in eight stages. Each sphere is x, y, z, r (m).
constexpr int kRandomSpheres = 70000;
constexpr double kRandomMinRadius = 0.002, kRandomMaxRadius = 0.0035;

Scene RandomBedScene(double gravity, double local_damping, double stiffness_factor) {
  SceneOptions o;
  o.gravity_m_s2 = Vector3d(0, 0, -gravity);
  o.local_damping = local_damping;
  o.contact.kn_N_per_m *= stiffness_factor;
  o.contact.ks_N_per_m *= stiffness_factor;
  Scene scene(o);
  AddContainer(scene);
  scene.AddTemplate(pebbledem::clump::MakeSingleSphere("s", 1.0));
  return scene;
}

void AddSpheres(Scene& scene, const std::vector<Eigen::Vector4d>& spheres) {
  for (const Eigen::Vector4d& s : spheres) {
    scene.AddClump({.template_index = 0, .position = s.head<3>(), .scale = s[3]});
  }
}

// The random bed's spheres, and as it was left by the rain (NaN for a bed read from a file): the
// mean unbalanced-force ratio and the contacts a sphere at its last step.
struct RandomBedData {
  std::vector<Eigen::Vector4d> spheres;
  double unbalanced_ratio = std::nan("");
  double contacts_per_sphere = std::nan("");
};

RandomBedData RainRandomBed() {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> radius(kRandomMinRadius, kRandomMaxRadius);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const double pitch = 1.02 * 2.0 * kRandomMaxRadius;
  const int nx = static_cast<int>(kLength / pitch);
  const int ny = static_cast<int>(kWidth / pitch);
  std::vector<Eigen::Vector4d> spheres;
  for (int n = 0; n < kRandomSpheres; ++n) {
    const int i = n % nx, j = (n / nx) % ny, k = n / (nx * ny);
    const double r = radius(rng);
    const double play = 0.5 * pitch - r;
    spheres.emplace_back(-kLength / 2 + pitch * (i + 0.5) + play * unit(rng),
                         -kWidth / 2 + pitch * (j + 0.5) + play * unit(rng),
                         pitch * (k + 0.5) + play * unit(rng),
                         r);
  }
  constexpr double kSoft = 0.01;
  Scene fall = RandomBedScene(5.0 * 9.81, 0.3, kSoft);
  AddSpheres(fall, spheres);
  fall.SetTimeStep(0.5 * fall.CriticalTimeStep());
  fall.Step(static_cast<int>(0.16 / fall.time_step()));
  Scene settle = RandomBedScene(9.81, 0.7, kSoft);
  for (int i = 0; i < fall.num_clumps(); ++i) {
    const pebbledem::solver::ClumpState c = fall.clump(i);
    settle.AddClump({.template_index = 0,
                     .position = c.position,
                     .scale = c.scale,
                     .velocity = c.velocity,
                     .angular_velocity = c.angular_velocity});
  }
  settle.SetTimeStep(0.5 * settle.CriticalTimeStep());
  const int chunk = 1000;
  const int most = static_cast<int>(0.15 / settle.time_step()) / chunk + 1;
  for (int c = 0; c < most; ++c) {
    settle.Step(chunk);
    if (settle.time_s() > 0.02 && settle.statistics().UnbalancedForceRatio() < 0.02) break;
  }
  // The springs stiffened to the paper's in eight equal factors, 2,000 steps each, so that
  // each stage's overlaps shrink before the next: at once, the hundredfold stiffer springs
  // threw the bed up (0.14 contacts a sphere, unbalanced-force ratio 0.4).
  const int stages = 8;
  for (int i = 0; i < stages; ++i) {
    settle.ScaleStiffness(std::pow(1.0 / kSoft, 1.0 / stages));
    settle.SetTimeStep(std::min(0.5 * settle.CriticalTimeStep(), settle.time_step()));
    settle.Step(2000);
  }
  return {settle.SpherePositions(),
          settle.statistics().UnbalancedForceRatio(),
          settle.statistics().active_contacts / static_cast<double>(kRandomSpheres)};
}

// The random bed from PEBBLEDEM_BENCH_BED (a LIGGGHTS data file: the Atoms lines "id type
// diameter density x y z"), or rained here and written there if that file does not exist.
std::vector<Eigen::Vector4d> ReadBed(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::vector<Eigen::Vector4d> spheres;
  bool atoms = false;
  while (std::getline(in, line)) {
    if (line.rfind("Atoms", 0) == 0) {
      atoms = true;
      continue;
    }
    if (!atoms || line.empty()) continue;
    std::istringstream fields(line);
    long id = 0;
    int type = 0;
    double d = 0, rho = 0, x = 0, y = 0, z = 0;
    if (!(fields >> id >> type >> d >> rho >> x >> y >> z)) {
      throw std::runtime_error(path +
                               ": an Atoms line is not 'id type diameter density x y z': " + line);
    }
    spheres.emplace_back(x, y, z, 0.5 * d);
  }
  if (spheres.empty()) throw std::runtime_error(path + ": no Atoms section with spheres");
  return spheres;
}

// Written beside the path and renamed into it, so that a run stopped half-way leaves no
// truncated bed to be read as whole by the next.
void WriteBed(const std::string& path, const std::vector<Eigen::Vector4d>& spheres) {
  const std::string part = path + ".part";
  {
    std::ofstream out(part);
    out << "LIGGGHTS data file: pebbledem bench random bed\n\n"
        << spheres.size() << " atoms\n1 atom types\n\n";
    out.precision(9);
    out << -kLength / 2 << " " << kLength / 2 << " xlo xhi\n"
        << -kWidth / 2 << " " << kWidth / 2 << " ylo yhi\n0 0.3 zlo zhi\n\nAtoms\n\n";
    for (std::size_t i = 0; i < spheres.size(); ++i) {
      const Eigen::Vector4d& s = spheres[i];
      out << i + 1 << " 1 " << 2.0 * s[3] << " 2777 " << s[0] << " " << s[1] << " " << s[2] << "\n";
    }
    out.close();
    if (!out) throw std::runtime_error(part + ": could not be written");
  }
  std::filesystem::rename(part, path);
}

const RandomBedData& RandomBed() {
  static const RandomBedData bed = [] {
    const char* path = std::getenv("PEBBLEDEM_BENCH_BED");
    if (path != nullptr && std::ifstream(path).good()) return RandomBedData{ReadBed(path)};
    // On every core, whatever the benchmark's threads (the bed is the same bits for any count).
    const int threads = omp_get_max_threads();
    omp_set_num_threads(omp_get_num_procs());
    std::fprintf(stderr, "solver_bench: raining the random bed (%d spheres)\n", kRandomSpheres);
    const auto start = std::chrono::steady_clock::now();
    RandomBedData rained = RainRandomBed();
    std::fprintf(stderr,
                 "solver_bench: the random bed rained and settled in %.0f s: mean unbalanced-force "
                 "ratio %.3g, %.2f contacts a sphere\n",
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(),
                 rained.unbalanced_ratio,
                 rained.contacts_per_sphere);
    omp_set_num_threads(threads);
    if (path != nullptr) WriteBed(path, rained.spheres);
    return rained;
  }();
  return bed;
}

// The plate's bottom above the random bed: 0.2 mm over its highest sphere (as the lattice's).
double RandomBedTop(const std::vector<Eigen::Vector4d>& spheres) {
  double top = 0.0;
  for (const Eigen::Vector4d& s : spheres) top = std::max(top, s[2] + s[3]);
  return top;
}

// The random bed with the paper's springs and the lattice's plate, step and warm-up.
Scene MakeRandomBed(double local_damping) {
  const std::vector<Eigen::Vector4d>& spheres = RandomBed().spheres;
  Scene scene = RandomBedScene(9.81, local_damping, 1.0);
  AddSpheres(scene, spheres);
  scene.SetTimeStep(kTimeStep);
  const double top = RandomBedTop(spheres);
  AddPlateAndWarmUp(scene, top);
  return scene;
}

// The specimen PEBBLEDEM_BENCH_SPECIMEN names, its laws and walls as saved, the paper's density
// and local damping, and a warm-up of kWarmupSteps.
Scene MakeSpecimen() {
  SceneOptions options;
  options.density_kg_m3 = 2777.0;
  options.local_damping = 0.7;
  Scene scene = Scene::ReadCheckpoint(std::getenv("PEBBLEDEM_BENCH_SPECIMEN"), options);
  scene.Step(kWarmupSteps);
  return scene;
}

enum class Bed { kLattice, kDumbbells, kRandom, kSpecimen };

void RunBed(benchmark::State& state, Bed bed, double local_damping) {
  const int threads = static_cast<int>(state.range(0));
  omp_set_num_threads(threads);
  Scene scene = bed == Bed::kSpecimen ? MakeSpecimen()
                : bed == Bed::kRandom ? MakeRandomBed(local_damping)
                                      : MakeBed(bed == Bed::kDumbbells, local_damping);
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
  // On more than one thread, the share of the parallel phases' thread time the threads worked
  // (1: the work evenly cut; the rest waiting for the slowest share).
  pebbledem::solver::StepStatistics timed;
  timed.seconds_contacts_busy = after.seconds_contacts_busy - before.seconds_contacts_busy;
  timed.seconds_contacts_held = after.seconds_contacts_held - before.seconds_contacts_held;
  timed.seconds_motion_busy = after.seconds_motion_busy - before.seconds_motion_busy;
  timed.seconds_motion_held = after.seconds_motion_held - before.seconds_motion_held;
  if (!std::isnan(timed.ContactsBusyShare()) && !std::isnan(timed.MotionBusyShare())) {
    state.counters["busy_contacts"] = timed.ContactsBusyShare();
    state.counters["busy_motion"] = timed.MotionBusyShare();
  }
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
  state.counters["candidate_pairs_per_sphere"] =
      static_cast<double>(scene.statistics().candidate_pairs) / spheres;
  state.counters["rebuilds"] = static_cast<double>(scene.statistics().neighbor_rebuilds);
  if (bed == Bed::kRandom && !std::isnan(RandomBed().unbalanced_ratio)) {
    state.counters["bed_unbalanced_ratio"] = RandomBed().unbalanced_ratio;
  }
}

void BM_SphereBed(benchmark::State& state) {
  RunBed(state, Bed::kLattice, 0.0);
}
void BM_SphereBedLocalDamping(benchmark::State& state) {
  RunBed(state, Bed::kLattice, 0.7);
}
void BM_ClumpBed(benchmark::State& state) {
  RunBed(state, Bed::kDumbbells, 0.0);
}
void BM_ClumpBedLocalDamping(benchmark::State& state) {
  RunBed(state, Bed::kDumbbells, 0.7);
}
void BM_RandomSphereBed(benchmark::State& state) {
  RunBed(state, Bed::kRandom, 0.0);
}
void BM_RandomSphereBedLocalDamping(benchmark::State& state) {
  RunBed(state, Bed::kRandom, 0.7);
}
void BM_Specimen(benchmark::State& state) {
  if (std::getenv("PEBBLEDEM_BENCH_SPECIMEN") == nullptr) {
    state.SkipWithError("PEBBLEDEM_BENCH_SPECIMEN names no specimen (RUN/specimen/scene.bin)");
    return;
  }
  RunBed(state, Bed::kSpecimen, 0.7);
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
BENCHMARK(BM_RandomSphereBed)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(3.0);
BENCHMARK(BM_RandomSphereBedLocalDamping)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(3.0);

BENCHMARK(BM_Specimen)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3.0);

}  // namespace

BENCHMARK_MAIN();
