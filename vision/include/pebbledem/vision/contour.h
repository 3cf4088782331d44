#pragma once
// The vision stage: a photo set to scaled pebble contours (design.md, "The flow of data").
//
// Per view: Gaussian smoothing and the Laplacian of Gaussian, its zero crossings kept where the
// response changes sharply (hysteresis on the crossing's strength), gaps closed, specks dropped,
// the largest closed outline filled (holes and all), spurs removed; the outline turned so the long
// axis is horizontal (principal axis of the silhouette, then refined until the chord between the
// two extreme points is horizontal), split at the extreme points into the upper curve z_u(x) and
// the lower curve z_l(x) over the chord, and normalised so the chord is 100 units long as in the
// paper (the metric scale kept as mm per unit). Per pebble: length, width and height from the
// views and a check that the views agree.

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "pebbledem/core/error.h"
#include "pebbledem/vision/contour_types.h"
#include "pebbledem/vision/photo_set.h"

namespace pebbledem::vision {

struct EdgeOptions {
  // Gaussian sigma of the LoG, pixels. 0: from the image, min(width, height) / 450, at least 1.2.
  double sigma_px = 0.0;
  // Hysteresis on the zero-crossing strength (the gradient magnitude of the smoothed image at the
  // crossing), in units of the robust spread of the horizontal gradient over the image (median
  // absolute deviation x 1.4826), which measures sensor noise and backdrop texture together. A
  // crossing starts an edge above `high_threshold` and continues it above `low_threshold`.
  double high_threshold = 10.0;
  double low_threshold = 4.0;
  // Edges blurred more than this beyond the LoG's own sigma (pixels) are rejected: a shadow's
  // penumbra is soft, a pebble's outline in focus is not. 0: max(3, 1.5 sigma), so that a larger
  // photograph of the same scene (its lens blur and penumbrae as many more pixels wide) keeps
  // its outline (3 px up to sigma 2, the default sigma of a 900-pixel-high photograph).
  double max_edge_blur_px = 0.0;
  // Closing radius for gaps in the outline, pixels. 0: 1.5 sigma, at least 2.
  double close_px = 0.0;
  // Objects whose filled area is below this fraction of the image are specks.
  double min_object_fraction = 0.002;
  // A second object whose area is at least this fraction of the largest makes the view ambiguous.
  double second_object_ratio = 0.35;
  // Where the LoG outline does not close (or nothing is found), find the pebble by its colour:
  // a chromaticity seed refined by GrabCut (contour.cc, RegionSilhouette). Off: such a view fails.
  bool region_fallback = true;
  // Where the LoG outline does not close, close it along the rim's dark line (contour.cc,
  // DarkLineSilhouette): a neutral stone's shaded side has its shadow's grey and colour, but the
  // sheet right at the rim is darker still. With the region step on too, the two are weighed
  // (the region step's outline is kept unless it reaches far beyond the dark line's). Off: the
  // region step alone.
  bool dark_line = true;
  // Where the LoG outline closes on a colour photograph, trim it to where the region step agrees
  // (contour.cc, TrimByColour): a grey stone's outline on grey card takes in the faint halo
  // where it meets the sheet. Off: the LoG's outline as it is.
  bool colour_check = true;

  // Throws pebbledem::Error naming the field and its bound.
  void Validate() const;
};

// Photographs above this many million pixels are refused before they are decoded.
inline constexpr double kDefaultMaxMegapixels = 50.0;

struct ContourOptions {
  EdgeOptions edge;
  double max_megapixels = kDefaultMaxMegapixels;  // per photograph, checked on its header
  int samples = 201;  // points of each sampled curve, x = 0 .. 100 units
  // Relative disagreement between two views' measure of the same dimension: a warning above
  // `warn_tolerance`, an error (nothing written for that pebble) above `fail_tolerance`.
  double warn_tolerance = 0.03;
  double fail_tolerance = 0.10;

  void Validate() const;
};

// The edge stage and contour split for one image, with the given scale. Throws pebbledem::Error
// naming the image for an unreadable or truncated file, no object, an object cut by the image
// border, or two separate objects of similar size.
ViewContour ExtractViewContour(const std::filesystem::path& image,
                               View view,
                               double mm_per_pixel,
                               const ContourOptions& options);

// A view whose outline could not be found: the reason, and what the edge stage saw there (its
// edge chains), for the QA image of a set that failed (WriteFailureQa).
class ViewFailure : public Error {
 public:
  ViewFailure(const std::string& message, View failed, std::filesystem::path photo, Mask seen)
      : Error(message), view(failed), image(std::move(photo)), edges(std::move(seen)) {}
  View view;
  std::filesystem::path image;
  Mask edges;
};

// More than one view's outline was not found: each view's failure, in view order, so that one
// run names (and draws) every view to take again.
class ViewsFailed : public Error {
 public:
  explicit ViewsFailed(std::vector<ViewFailure> failed);
  std::vector<ViewFailure> failures;
};

// The three views were found but disagree: the reason, the views as found, and the view whose
// outline is the suspect (the one that measures the disagreeing dimension larger: a silhouette
// that took in a shadow or the backdrop is too large, seldom too small).
class ViewsDisagree : public Error {
 public:
  ViewsDisagree(const std::string& message, PebbleContours found, View suspect_view)
      : Error(message), contours(std::move(found)), suspect(suspect_view) {}
  PebbleContours contours;
  View suspect;
};

// All three views of a photo set, scaled from its pebble.toml, and the cross-check of the views.
// Throws ViewFailure for a view whose outline is not found (ViewsFailed for more than one),
// ViewsDisagree for views that
// disagree beyond `fail_tolerance`, pebbledem::Error for anything else (an unreadable image).
PebbleContours ExtractContours(const PhotoSet& set, const ContourOptions& options);

// Writes, into `folder`: contours.json (format_version, dimensions, per view the scale, chord,
// rotation, area, sigma, curves file), <view>_curves.csv (x_units, z_upper_units, z_lower_units,
// x_mm, z_upper_mm, z_lower_mm), <view>_mask.png, the QA image <view>_qa.png (the photo with
// the outline, chord and curves drawn and the dimensions written) and a 480 px wide JPEG copy of
// it, <view>_qa_small.jpg, for pages that show many pebbles. Every file atomically.
void WriteContours(const PebbleContours& contours, const std::filesystem::path& folder);

// The QA image of a view that failed, into `file`: the photograph with the edge chains the
// edge stage found drawn in red and the reason written on it.
void WriteFailureQa(const ViewFailure& failure, const std::filesystem::path& file);

// Image operations run on the calling thread only (for callers that parallelise over pebbles).
void UseSingleThreadedImageOps();

}  // namespace pebbledem::vision
