// The vision stage on a photo set of three 1200 x 900 photographs (rendered once, like the
// shipped samples), on one core. The baseline in the same run is the bare LoG filter of one
// image (Gaussian + Laplacian), so the figure to read is the pipeline's cost in bare LoGs:
//   build/release/bench/vision_bench --benchmark_repetitions=5
#include <filesystem>

#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "pebbledem/vision/contour.h"
#include "pebbledem/vision/synthetic_photo.h"

namespace {
namespace fs = std::filesystem;
using namespace pebbledem::vision;

const fs::path& PhotoSetFolder() {
  static const fs::path folder = [] {
    const fs::path f = fs::temp_directory_path() / "pebbledem-vision-bench" / "pebble";
    SyntheticSolid solid;
    solid.length_mm = 40;
    solid.width_mm = 28;
    solid.height_mm = 17;
    solid.exponent = 2.3;
    solid.roughness = 0.06;
    PhotoConditions photo;
    photo.width_px = 1200;
    photo.height_px = 900;
    photo.mm_per_pixel = 0.065;
    photo.seed = 5;
    WriteSyntheticPhotoSet("bench", solid, photo, f);
    return f;
  }();
  return folder;
}

void BM_BareLogFilter(benchmark::State& state) {
  UseSingleThreadedImageOps();
  const cv::Mat grey = cv::imread((PhotoSetFolder() / "front.jpg").string(), cv::IMREAD_GRAYSCALE);
  cv::Mat1f f, smooth, response;
  for (auto _ : state) {
    grey.convertTo(f, CV_32F);
    cv::GaussianBlur(f, smooth, cv::Size(), 2.0);
    cv::Laplacian(smooth, response, CV_32F, 3);
    benchmark::DoNotOptimize(response.data);
  }
}
BENCHMARK(BM_BareLogFilter)->Unit(benchmark::kMillisecond);

void BM_OneView(benchmark::State& state) {
  UseSingleThreadedImageOps();
  const fs::path image = PhotoSetFolder() / "front.jpg";
  for (auto _ : state) {
    ViewContour v = ExtractViewContour(image, View::kFront, 0.065, ContourOptions{});
    benchmark::DoNotOptimize(v.area_px);
  }
}
BENCHMARK(BM_OneView)->Unit(benchmark::kMillisecond);

// A desk-lamp photo set (LampCatalogue's lamp-04-paper, 960 x 720): its front view's LoG outline
// does not close (the whole shaded side meets the shadow), so that view also pays for the region
// step (chromaticity seed, GrabCut, the snap to the colour edge); the other two close and pay
// for the colour check.
const fs::path& LampSetFolder() {
  static const fs::path folder = [] {
    const fs::path f = fs::temp_directory_path() / "pebbledem-vision-bench" / "lamp";
    const SyntheticSample s = LampCatalogue()[3];
    WriteSyntheticPhotoSet(s.id, s.solid, s.photo, f);
    return f;
  }();
  return folder;
}

void BM_LampPhotoSetByTheRegionStep(benchmark::State& state) {
  UseSingleThreadedImageOps();
  const PhotoSet set = LoadPhotoSet(LampSetFolder());
  for (auto _ : state) {
    PebbleContours c = ExtractContours(set, ContourOptions{});
    benchmark::DoNotOptimize(c.length_mm);
  }
}
BENCHMARK(BM_LampPhotoSetByTheRegionStep)->Unit(benchmark::kMillisecond);

// A hard photo set (HardCatalogue's hard-01-card, 960 x 720: a neutral grey stone on grey card):
// no view's LoG outline closes, so each pays for the rim's dark line and for the region step
// it is weighed against.
void BM_HardPhotoSetByTheDarkLine(benchmark::State& state) {
  UseSingleThreadedImageOps();
  static const fs::path folder = [] {
    const fs::path f = fs::temp_directory_path() / "pebbledem-vision-bench" / "hard";
    const SyntheticSample s = HardCatalogue()[0];
    WriteSyntheticPhotoSet(s.id, s.solid, s.photo, f);
    return f;
  }();
  const PhotoSet set = LoadPhotoSet(folder);
  for (auto _ : state) {
    PebbleContours c = ExtractContours(set, ContourOptions{});
    benchmark::DoNotOptimize(c.length_mm);
  }
}
BENCHMARK(BM_HardPhotoSetByTheDarkLine)->Unit(benchmark::kMillisecond);

// Decoding, edges, outline, split and the cross-check of a whole photo set (no files written).
void BM_PhotoSet(benchmark::State& state) {
  UseSingleThreadedImageOps();
  const PhotoSet set = LoadPhotoSet(PhotoSetFolder());
  for (auto _ : state) {
    PebbleContours c = ExtractContours(set, ContourOptions{});
    benchmark::DoNotOptimize(c.length_mm);
  }
}
BENCHMARK(BM_PhotoSet)->Unit(benchmark::kMillisecond);

// The same without the colour check (`--no-colour-check`): what the check costs a set whose LoG
// outlines close.
void BM_PhotoSetWithoutColourCheck(benchmark::State& state) {
  UseSingleThreadedImageOps();
  const PhotoSet set = LoadPhotoSet(PhotoSetFolder());
  ContourOptions options;
  options.edge.colour_check = false;
  for (auto _ : state) {
    PebbleContours c = ExtractContours(set, options);
    benchmark::DoNotOptimize(c.length_mm);
  }
}
BENCHMARK(BM_PhotoSetWithoutColourCheck)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
