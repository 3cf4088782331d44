#pragma once
// The vision stage over a folder of photo sets, in parallel over pebbles. A bad photo set is
// reported and skipped; the others go on. Each pebble's output folder appears whole or not at all.

#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "pebbledem/vision/contour.h"

namespace pebbledem::vision {

struct BatchFailure {
  std::filesystem::path photo_set;
  std::string message;  // one line: file and reason
};

struct PebbleResult {
  std::filesystem::path photo_set;
  std::filesystem::path output;  // <output>/<id>
  // The contours without their masks (each view's is written to <output>/<id>/<view>_mask.png
  // and released: three full-size images a pebble that nothing after the stage reads).
  PebbleContours contours;
};

struct BatchSummary {
  std::vector<PebbleResult> pebbles;   // in the order of the photo sets' folder names
  std::vector<BatchFailure> failures;  // likewise
  double seconds = 0.0;
  std::string BriefReport() const;
};

struct BatchOptions {
  ContourOptions contour;
  int threads = 1;  // pebbles processed at once
  // Called after each photo set (from worker threads, one call at a time).
  std::function<void(std::size_t done, std::size_t total)> progress;
  // Names the caller writes from or beside the ids (summary.csv in <output>, a library's
  // library.json): a set whose id is one of these, or "failed" (<output>/failed/), is refused.
  std::vector<std::string> reserved_ids;
  // Ids an existing library holds (`process --add`): a set with one of these is refused before
  // anything of it is written, saying so.
  std::vector<std::string> taken_ids;
  std::string taken_by;  // the library's folder, for the message
};

// `photos` is one photo set (a folder with pebble.toml) or a folder of them. Writes each pebble's
// contours (WriteContours) to <output>/<id>/. Throws pebbledem::Error only when `photos` holds no
// photo set at all.
BatchSummary ProcessPhotoSets(const std::filesystem::path& photos,
                              const std::filesystem::path& output,
                              const BatchOptions& options);

// The batch's options for one photo set: its pebble.toml [edge] table over `options`.
ContourOptions OptionsFor(const PhotoSet& set, const ContourOptions& options);

}  // namespace pebbledem::vision
