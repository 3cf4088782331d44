// `pebbledem process`: photo sets to scaled contours (the vision stage), with progress, in
// parallel over pebbles; a bad photo set is listed at the end and the others go on.
#include <sstream>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "commands.h"
#include "pebbledem/core/atomic_file.h"
#include "pebbledem/core/error.h"
#include "pebbledem/core/metadata.h"
#include "pebbledem/core/progress.h"
#include "pebbledem/vision/batch.h"

namespace pebbledem::app {
namespace fs = std::filesystem;

namespace {

std::string SummaryCsv(const vision::BatchSummary& summary) {
  std::ostringstream out;
  out << "id,length_mm,width_mm,height_mm,front_area_mm2,left_area_mm2,top_area_mm2,"
         "front_sigma_px,left_sigma_px,top_sigma_px,warnings,photo_set\n";
  for (const auto& p : summary.pebbles) {
    const auto& c = p.contours;
    out << fmt::format(
        "{},{:.4f},{:.4f},{:.4f},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f},{},\"{}\"\n",
        c.id,
        c.length_mm,
        c.width_mm,
        c.height_mm,
        c.view(vision::View::kFront).area_mm2(),
        c.view(vision::View::kLeft).area_mm2(),
        c.view(vision::View::kTop).area_mm2(),
        c.view(vision::View::kFront).sigma_px,
        c.view(vision::View::kLeft).sigma_px,
        c.view(vision::View::kTop).sigma_px,
        c.warnings.size(),
        p.photo_set.string());
  }
  return out.str();
}

}  // namespace

int RunProcess(const Context& ctx, const ProcessOptions& options) {
  vision::BatchOptions batch;
  batch.contour = options.contour;
  batch.threads = ctx.threads;
  const fs::path contours_dir = options.output / "contours";
  std::unique_ptr<Progress> progress;
  ProgressOptions progress_options;
  progress_options.quiet = ctx.quiet;
  batch.progress = [&](std::size_t done, std::size_t total) {
    if (!progress)
      progress = std::make_unique<Progress>("photo sets", "sets", total, progress_options);
    progress->Set(done);
  };
  const vision::BatchSummary summary =
      vision::ProcessPhotoSets(options.photos, contours_dir, batch);
  if (progress) progress->Finish();

  for (const auto& p : summary.pebbles) {
    for (const std::string& w : p.contours.warnings) {
      spdlog::warn("{}: the views disagree: {}", p.photo_set.string(), w);
    }
  }
  WriteTextAtomically(contours_dir / "summary.csv", SummaryCsv(summary));
  RunMetadata meta;
  meta.command = "process";
  meta.arguments = ctx.arguments;
  meta.threads = batch.threads;
  meta.timings_s = {{"vision", summary.seconds}};
  meta.assumptions = {
      "Views are orthographic (a telecentric lens or a distant camera): one scale per view.",
      "A view's long axis is the principal axis of its silhouette; length and height are the "
      "silhouette's extents along and across it.",
      fmt::format("Edge stage: LoG sigma {} px (0: min(width, height) / 450, at least 1.2), "
                  "hysteresis {} / {} x the gradient's robust spread, edges blurred more than {} "
                  "px rejected as shadow.",
                  options.contour.edge.sigma_px,
                  options.contour.edge.high_threshold,
                  options.contour.edge.low_threshold,
                  options.contour.edge.max_edge_blur_px)};
  meta.notes = {{"pebbles", std::to_string(summary.pebbles.size())},
                {"failures", std::to_string(summary.failures.size())}};
  WriteRunMetadata(contours_dir / "metadata.json", meta);

  spdlog::info("{} pebbles in {:.2f} s ({} threads): contours, masks and QA images in {}",
               summary.pebbles.size(),
               summary.seconds,
               batch.threads,
               contours_dir.string());
  spdlog::info("the clump builder is not in this build: no library.json is written yet");
  if (!summary.failures.empty()) {
    spdlog::error("{} of {} photo sets failed:",
                  summary.failures.size(),
                  summary.failures.size() + summary.pebbles.size());
    for (const auto& f : summary.failures) spdlog::error("  {}", f.message);
    return 1;
  }
  return 0;
}

}  // namespace pebbledem::app
