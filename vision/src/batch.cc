#include "pebbledem/vision/batch.h"
#include <algorithm>

#include <chrono>
#include <map>
#include <mutex>
#include <optional>

#include <fmt/format.h>

#include "pebbledem/core/atomic_file.h"
#include "pebbledem/core/error.h"
#include "pebbledem/core/names.h"
#include "pebbledem/core/parallel.h"
#include "pebbledem/vision/contour.h"

namespace pebbledem::vision {
namespace fs = std::filesystem;

std::string BatchSummary::BriefReport() const {
  std::string text = fmt::format(
      "{} pebbles processed, {} failed, in {:.2f} s", pebbles.size(), failures.size(), seconds);
  for (const BatchFailure& f : failures) text += fmt::format("\n  {}", f.message);
  return text;
}

ContourOptions OptionsFor(const PhotoSet& set, const ContourOptions& options) {
  ContourOptions o = options;
  const EdgeOverrides& e = set.edge;
  if (e.sigma_px) o.edge.sigma_px = *e.sigma_px;
  if (e.high_threshold) o.edge.high_threshold = *e.high_threshold;
  if (e.low_threshold) o.edge.low_threshold = *e.low_threshold;
  if (e.close_px) o.edge.close_px = *e.close_px;
  if (e.max_edge_blur_px) o.edge.max_edge_blur_px = *e.max_edge_blur_px;
  try {
    o.Validate();
  } catch (const Error& error) {
    throw Error::BadFile((set.folder / "pebble.toml").string(), error.what());
  }
  return o;
}

namespace {

// Writes into a hidden sibling folder and renames it into place, so <output>/<id> is either the
// earlier complete result or the new complete one.
void WriteWhole(const PebbleContours& contours, const fs::path& final_folder) {
  StagedFolder staged(final_folder);
  WriteContours(contours, staged.path());
  staged.Commit(StagedFolder::Mode::kReplace);
}

// A failed set's QA images: <output>/failed/<id>/ (ids are checked when the set is read).
fs::path FailureFolder(const fs::path& output, const std::string& id) {
  return output / "failed" / id;
}

std::string FailureMessage(const std::string& what, const fs::path& qa) {
  return fmt::format("{} (QA image: {})", what, qa.string());
}

// Writes a failed set's QA images; a failure to write them is not reported (the set's failure
// is, either way).
template <typename Write>
void WriteQuietly(Write write) {
  try {
    write();
  } catch (const std::exception&) {
  }
}

}  // namespace

BatchSummary ProcessPhotoSets(const fs::path& photos,
                              const fs::path& output,
                              const BatchOptions& options) {
  options.contour.Validate();
  const auto start = std::chrono::steady_clock::now();
  std::vector<fs::path> sets;
  if (fs::is_regular_file(photos / "pebble.toml")) {
    sets.push_back(photos);
  } else {
    sets = FindPhotoSets(photos);
  }
  if (sets.empty()) {
    throw Error::BadFile(photos.string(),
                         "no photo set here: expected a folder with pebble.toml and front, left, "
                         "top images, or a folder of such folders (or, for `process`, a "
                         "library's contours/ folder)");
  }
  fs::create_directories(output);

  struct Outcome {
    std::optional<PebbleResult> result;
    std::optional<BatchFailure> failure;
  };
  std::vector<Outcome> outcomes(sets.size());
  // Ids are claimed in folder order before any work, so which of two same-id sets wins does not
  // depend on thread timing.
  std::vector<std::optional<PhotoSet>> loaded(sets.size());
  std::map<std::string, fs::path> owner;
  std::vector<std::string> reserved = options.reserved_ids;
  reserved.emplace_back("failed");
  for (std::size_t i = 0; i < sets.size(); ++i) {
    try {
      PhotoSet set = LoadPhotoSet(sets[i]);
      CheckIdNotReserved((sets[i] / "pebble.toml").string(), "id", set.id, reserved);
      if (std::find(options.taken_ids.begin(), options.taken_ids.end(), set.id) !=
          options.taken_ids.end()) {
        throw Error::BadFile(
            (sets[i] / "pebble.toml").string(),
            fmt::format("id \"{}\" is in the library {} already: expected an id the library "
                        "does not hold (or `--force` without `--add` to rebuild the library whole)",
                        set.id,
                        options.taken_by));
      }
      auto [it, fresh] = owner.emplace(set.id, sets[i]);
      if (!fresh) {
        throw Error::BadFile((sets[i] / "pebble.toml").string(),
                             fmt::format("id \"{}\" is already used by {}: expected unique ids",
                                         set.id,
                                         it->second.string()));
      }
      loaded[i] = std::move(set);
    } catch (const Error& e) {
      outcomes[i].failure = BatchFailure{sets[i], e.what()};
    }
  }

  std::size_t done = 0;
  std::mutex progress_mutex;
  auto work = [&](std::size_t i) {
    if (loaded[i]) {
      try {
        const PhotoSet& set = *loaded[i];
        PebbleContours c = ExtractContours(set, OptionsFor(set, options.contour));
        const fs::path folder = output / set.id;
        WriteWhole(c, folder);
        std::error_code ec;  // an earlier failure's QA images are stale now
        fs::remove_all(FailureFolder(output, set.id), ec);
        // The masks are in <id>/<view>_mask.png now, and nothing after the vision stage reads
        // them: a batch of 24-megapixel photographs kept 72 MB a pebble for nothing.
        for (ViewContour& v : c.views) v.mask = Mask{};
        outcomes[i].result = PebbleResult{sets[i], folder, std::move(c)};
      } catch (const ViewsFailed& e) {
        std::string qa_list;
        for (const ViewFailure& f : e.failures) {
          const fs::path qa = FailureFolder(output, loaded[i]->id) /
                              fmt::format("{}_failed_qa.png", ToString(f.view));
          qa_list += (qa_list.empty() ? "" : ", ") + qa.string();
          WriteQuietly([&] { WriteFailureQa(f, qa); });
        }
        outcomes[i].failure =
            BatchFailure{sets[i], fmt::format("{} (QA images: {})", e.what(), qa_list)};
      } catch (const ViewFailure& e) {
        // What the edge stage saw, for the person who took the photograph.
        const fs::path qa = FailureFolder(output, loaded[i]->id) /
                            fmt::format("{}_failed_qa.png", ToString(e.view));
        outcomes[i].failure = BatchFailure{sets[i], FailureMessage(e.what(), qa)};
        WriteQuietly([&] { WriteFailureQa(e, qa); });
      } catch (const ViewsDisagree& e) {
        const fs::path folder = FailureFolder(output, loaded[i]->id);
        const fs::path qa = folder / fmt::format("{}_qa.png", ToString(e.suspect));
        outcomes[i].failure = BatchFailure{sets[i], FailureMessage(e.what(), qa)};
        WriteQuietly([&] { WriteContours(e.contours, folder); });
      } catch (const Error& e) {
        outcomes[i].failure = BatchFailure{sets[i], e.what()};
      } catch (const std::exception& e) {  // a filesystem or OpenCV error: still one item
        outcomes[i].failure =
            BatchFailure{sets[i], fmt::format("{}: {}", sets[i].string(), e.what())};
      }
    }
    std::lock_guard lock(progress_mutex);
    ++done;
    if (options.progress) options.progress(done, sets.size());
  };
  if (options.threads > 1 && sets.size() > 1) UseSingleThreadedImageOps();
  ParallelForEach(sets.size(), options.threads, work);
  BatchSummary summary;
  for (Outcome& o : outcomes) {
    if (o.result) summary.pebbles.push_back(std::move(*o.result));
    if (o.failure) summary.failures.push_back(std::move(*o.failure));
  }
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace pebbledem::vision
