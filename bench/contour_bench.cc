// Evaluation of the eq. (1) contour polynomial: the scaled-basis Horner form the geometry uses
// against the paper's term-by-term form as the baseline, measured in the same run.
#include <benchmark/benchmark.h>

#include <cmath>

#include "pebbledem/geometry/contour_polynomial.h"

namespace {

constexpr std::array<double, pebbledem::geometry::kContourOrder> kA = {
    -1.2e-2, 3.0e-5, 1.0e-6, -2.0e-8, 1.5e-10, 4.0e-13, -1.0e-15};

void BM_ContourHornerScaled(benchmark::State& state) {
  const auto p = pebbledem::geometry::ContourPolynomial::FromPaper(kA);
  double x = 0.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(p(x));
    x = x < 100.0 ? x + 0.37 : 0.0;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ContourHornerScaled);

void BM_ContourPaperFormBaseline(benchmark::State& state) {
  double x = 0.0;
  for (auto _ : state) {
    double z = 0.0;
    for (int i = 1; i <= 7; ++i)
      z += kA[static_cast<std::size_t>(i - 1)] * x * std::pow(x - 100.0, i);
    benchmark::DoNotOptimize(z);
    x = x < 100.0 ? x + 0.37 : 0.0;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ContourPaperFormBaseline);

}  // namespace
