#include "pebbledem/vision/contour.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <numbers>

#include <fmt/format.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "image_io.h"
#include "pebbledem/core/check.h"
#include "pebbledem/core/error.h"

namespace pebbledem::vision {
namespace fs = std::filesystem;
using Eigen::Vector2d;

void EdgeOptions::Validate() const {
  auto check = [](bool ok, const char* field, double value, const char* expected) {
    if (!ok) throw Error::BadValue("edge options", field, fmt::format("{}", value), expected);
  };
  check(sigma_px == 0.0 || (sigma_px >= 0.5 && sigma_px <= 20.0),
        "sigma_px",
        sigma_px,
        "0 (from the image size) or 0.5 to 20 pixels");
  check(high_threshold > 0.0, "high_threshold", high_threshold, "a positive number");
  check(low_threshold > 0.0 && low_threshold <= high_threshold,
        "low_threshold",
        low_threshold,
        "positive and at most high_threshold");
  check(max_edge_blur_px >= 0.0,
        "max_edge_blur_px",
        max_edge_blur_px,
        "0 (from sigma) or a positive number of pixels");
  check(close_px == 0.0 || (close_px >= 1.0 && close_px <= 50.0),
        "close_px",
        close_px,
        "0 (from sigma) or 1 to 50 pixels");
  check(min_object_fraction > 0.0 && min_object_fraction < 0.5,
        "min_object_fraction",
        min_object_fraction,
        "between 0 and 0.5");
  check(second_object_ratio > 0.0 && second_object_ratio <= 1.0,
        "second_object_ratio",
        second_object_ratio,
        "between 0 and 1");
}

void ContourOptions::Validate() const {
  edge.Validate();
  if (!(max_megapixels >= 0.01 && max_megapixels <= 1000.0)) {
    throw Error::BadValue("contour options",
                          "max_megapixels",
                          fmt::format("{}", max_megapixels),
                          "0.01 to 1000 million pixels per photograph");
  }
  if (samples < 11 || samples > 10001) {
    throw Error::BadValue(
        "contour options", "samples", fmt::format("{}", samples), "11 to 10001 points");
  }
  if (!(warn_tolerance > 0.0 && warn_tolerance < fail_tolerance && fail_tolerance < 1.0)) {
    throw Error::BadValue("contour options",
                          "warn_tolerance, fail_tolerance",
                          fmt::format("{}, {}", warn_tolerance, fail_tolerance),
                          "0 < warn_tolerance < fail_tolerance < 1");
  }
}

void UseSingleThreadedImageOps() {
  cv::setNumThreads(1);
}

namespace {

constexpr double kPi = std::numbers::pi;
// An edge chain this long (in LoG sigmas: 64 px at sigma 1.6) is kept by the hysteresis however
// weak, so long as it stays above the low threshold (Hysteresis).
constexpr double kLongChainSigmas = 40.0;
// The longest gap in a LoG outline bridged, as a share of its hull's perimeter (BridgeOneGap).
constexpr double kMaxBridgedShare = 0.15;
// The region step's outline settled on the stone's colour edge (SnapToEdges): how far a point
// may move, the least gradient it moves to (in the gradient's robust spreads), the running
// median's half-width in outline points.
constexpr float kSnapPx = 2.0f;
constexpr double kSnapMinSpreads = 2.0;
constexpr int kSnapMedianPoints = 7;
// The dark-line step (DarkLineSilhouette): its scale in LoG sigmas, and its hysteresis in robust
// spreads of the Hessian's larger eigenvalue.
constexpr double kDarkLineSigmas = 2.0;
constexpr double kDarkLineLowSpreads = 3.0;
constexpr double kDarkLineHighSpreads = 10.0;
// A wider closing that shrinks the pebble's cell by more than this share closed a leak.
constexpr double kDarkLineLeakShare = 0.2;
// The cell is widened back by the closing radius and this: onto the line's own pixels (more put
// the top views' outlines on the rim but the front and left views' outside it).
constexpr int kDarkLineGrowPx = 1;
// The region step's outline reaching this many LoG sigmas beyond the dark line's took in a shadow.
constexpr double kDarkLineShadowSigmas = 10.0;
// The region step (RegionSilhouette): smoothing before the chromaticity (noise in dark pixels),
// the frame that shows the backdrop, the band GrabCut may move the seed's outline by, its
// iterations, the least chromatic contrast against the backdrop's own spread, and the fixed
// seed of its k-means.
constexpr double kRegionSmoothPx = 3.0;
constexpr int kRegionFramePx = 16;
constexpr int kRegionBandPx = 12;
constexpr int kRegionIterations = 2;
constexpr double kRegionMinContrast = 4.0;
constexpr std::uint64_t kRegionRngSeed = 20240321;
// The region step's check against the LoG's chains (CheckRegionHoldsTheEdges).
constexpr int kRegionChainMinPx = 60;
constexpr double kRegionMaxChainsOutside = 0.1;
// The colour check (TrimByColour): below this IoU between the LoG's outline and the region
// step's, the two are not outlines of the same pebble and the LoG's stands (the least on the
// lamp catalogue: 0.960).
constexpr double kColourCheckMinAgreement = 0.9;
// ... and the region step's outline is taken as uncertain by this many pixels (GrabCut puts it a
// pixel inside the stone's blurred rim on white paper, a pixel outside on felt).
constexpr int kColourCheckTolerancePx = 1;

double DefaultSigma(const cv::Size& size) {
  return std::max(1.2, std::min(size.width, size.height) / 450.0);
}

// Robust spread of a derivative image: 1.4826 x the median absolute deviation, from a regular
// subsample (every 3rd pixel of every 3rd row is plenty for a median).
double RobustSpread(const cv::Mat1f& response) {
  std::vector<float> values;
  values.reserve(static_cast<std::size_t>(response.total() / 9 + 1));
  for (int y = 0; y < response.rows; y += 3) {
    for (int x = 0; x < response.cols; x += 3) values.push_back(response(y, x));
  }
  auto median = [](std::vector<float>& v) {
    auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
    std::nth_element(v.begin(), mid, v.end());
    return static_cast<double>(*mid);
  };
  const double center = median(values);
  for (float& v : values) v = static_cast<float>(std::abs(static_cast<double>(v) - center));
  return std::max(1e-6, 1.4826 * median(values));
}

// The gradient magnitude of a smoothed image, grey levels per pixel; its x component in `gx`.
cv::Mat1f GradientMagnitude(const cv::Mat1f& smooth, cv::Mat1f& gx) {
  cv::Mat1f gy, magnitude;
  cv::Sobel(smooth, gx, CV_32F, 1, 0, 3, 0.125);  // 1/8: grey levels per pixel
  cv::Sobel(smooth, gy, CV_32F, 0, 1, 3, 0.125);
  cv::magnitude(gx, gy, magnitude);
  return magnitude;
}

// Zero crossings of the LoG (where the response changes sign between 4-neighbours; the pixel
// nearer to zero is marked) with the gradient magnitude of the smoothed image there as their
// strength: Marr and Hildreth's detector. The gradient, a first derivative, tells a real edge from
// fine texture far better than the LoG's own slope, a second derivative.
//
// A crossing is dropped where the edge itself is blurred by more than `max_blur_px`, as a
// shadow's penumbra is: a step of any contrast blurred by s has the gradient C / sqrt(2 pi (s^2 +
// sigma^2)) after smoothing by sigma, so the gradients at sigma and 2 sigma give s whatever C is,
// from first derivatives only (a second-derivative estimate drowns in noise on soft edges).
cv::Mat1f ZeroCrossingStrength(const cv::Mat1f& grey,
                               const cv::Mat1f& gradient,
                               const cv::Mat1f& response,
                               double sigma_px,
                               double max_blur_px) {
  cv::Mat1f coarse_smooth, coarse_gx;
  cv::GaussianBlur(grey, coarse_smooth, cv::Size(), 2.0 * sigma_px);
  const cv::Mat1f coarse = GradientMagnitude(coarse_smooth, coarse_gx);
  // ratio^2 = (s^2 + 4 sigma^2) / (s^2 + sigma^2) falls as s grows; at s = max_blur_px:
  const double b2 = max_blur_px * max_blur_px, s2 = sigma_px * sigma_px;
  const double min_ratio2 = (b2 + 4.0 * s2) / (b2 + s2);
  cv::Mat1f strength(response.size(), 0.0f);
  auto mark = [&](int y0, int x0, int y1, int x1) {
    const float a = response(y0, x0), b = response(y1, x1);
    if ((a > 0.0f) == (b > 0.0f)) return;
    const bool first = std::abs(a) <= std::abs(b);
    const int y = first ? y0 : y1, x = first ? x0 : x1;
    const double g = static_cast<double>(gradient(y, x)),
                 g_coarse = static_cast<double>(coarse(y, x));
    if (g * g < min_ratio2 * g_coarse * g_coarse) return;  // too soft: a penumbra
    strength(y, x) = static_cast<float>(g);
  };
  for (int y = 0; y < response.rows; ++y) {
    for (int x = 0; x < response.cols; ++x) {
      if (x + 1 < response.cols) mark(y, x, y, x + 1);
      if (y + 1 < response.rows) mark(y, x, y + 1, x);
    }
  }
  return strength;
}

// Hysteresis: crossings above `low`, kept where their 8-connected chain reaches one above `high`
// or is itself long (at least `long_chain_px` pixels). A stone whose shaded rim meets dark felt
// keeps a weak but continuous edge there (lamp-03-felt's left view: 20-25 grey levels, 5-6 times
// the gradient's spread, all round the stone's shaded end); the backdrop's texture above `low`
// comes in specks, not in chains of that length.
cv::Mat1b Hysteresis(const cv::Mat1f& strength, double low, double high, int long_chain_px) {
  const cv::Mat weak = strength > low;
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(weak, labels, stats, centroids, 8, CV_32S);
  std::vector<std::uint8_t> keep(static_cast<std::size_t>(n), 0);
  for (int label = 1; label < n; ++label) {
    keep[static_cast<std::size_t>(label)] = stats.at<int>(label, cv::CC_STAT_AREA) >= long_chain_px;
  }
  for (int y = 0; y < strength.rows; ++y) {
    for (int x = 0; x < strength.cols; ++x) {
      if (static_cast<double>(strength(y, x)) > high) {
        keep[static_cast<std::size_t>(labels.at<int>(y, x))] = 1;
      }
    }
  }
  keep[0] = 0;
  cv::Mat1b edges(strength.size(), std::uint8_t{0});
  for (int y = 0; y < strength.rows; ++y) {
    for (int x = 0; x < strength.cols; ++x) {
      if (keep[static_cast<std::size_t>(labels.at<int>(y, x))]) edges(y, x) = 255;
    }
  }
  return edges;
}

cv::Mat Disk(int radius) {
  return cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * radius + 1, 2 * radius + 1));
}

// The LoG outline was not found or did not close (the region step may still find the pebble).
class OutlineNotFound : public Error {
 public:
  using Error::Error;
};

struct Region {
  std::vector<cv::Point> outline;
  double area = 0.0;
};

// Filled outer regions of a binary image, largest first.
std::vector<Region> OuterRegions(const cv::Mat& binary) {
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(binary.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  std::vector<Region> regions;
  for (auto& c : contours) {
    const double area = cv::contourArea(c);
    regions.push_back({std::move(c), area});
  }
  std::sort(regions.begin(), regions.end(), [](const Region& a, const Region& b) {
    return a.area > b.area;
  });
  return regions;
}

// +1 or -1: the sign that turns a traced outline's left-hand normal (dy, -dx) outwards (the
// sign of its shoelace area, which tells the tracing's direction).
double OutwardSign(const std::vector<cv::Point>& outline) {
  double twice_area = 0.0;
  const std::size_t n = outline.size();
  for (std::size_t i = 0; i < n; ++i) {
    const cv::Point& a = outline[i];
    const cv::Point& b = outline[(i + 1) % n];
    twice_area += static_cast<double>(a.x) * b.y - static_cast<double>(b.x) * a.y;
  }
  return twice_area > 0.0 ? 1.0 : -1.0;
}

double Solidity(const Region& region) {
  std::vector<cv::Point> hull;
  cv::convexHull(region.outline, hull);
  const double hull_area = cv::contourArea(hull);
  return hull_area > 0.0 ? region.area / hull_area : 0.0;
}

// Throws if `mask` has a pixel within `margin` pixels of the image's edge.
void CheckBorder(const cv::Mat1b& mask, const fs::path& image, int margin) {
  const int w = mask.cols, h = mask.rows;
  const char* side = nullptr;
  for (int k = 0; k <= margin && !side; ++k) {
    for (int x = 0; x < w && !side; ++x) {
      if (mask(k, x)) side = "top";
      if (mask(h - 1 - k, x)) side = "bottom";
    }
    for (int y = 0; y < h && !side; ++y) {
      if (mask(y, k)) side = "left";
      if (mask(y, w - 1 - k)) side = "right";
    }
  }
  if (side) {
    throw Error::BadFile(image.string(),
                         fmt::format("the pebble is cut by the {} border of the image: expected "
                                     "the whole pebble inside the frame",
                                     side));
  }
}

// The edge chains of the largest group (chains joined across gaps of up to `widest` px: where
// the pebble is) into `chains`, and their convex hull into `hull`; false where there are fewer
// than 3 such pixels.
bool LargestChainGroup(const cv::Mat1b& edges,
                       int widest,
                       cv::Mat1b& chains,
                       std::vector<cv::Point>& hull) {
  cv::Mat grown;
  cv::dilate(edges, grown, Disk(widest));
  const std::vector<Region> groups = OuterRegions(grown);
  if (groups.empty()) return false;
  cv::Mat1b group(edges.size(), std::uint8_t{0});
  cv::drawContours(group,
                   std::vector<std::vector<cv::Point>>{groups.front().outline},
                   0,
                   cv::Scalar(255),
                   cv::FILLED);
  cv::bitwise_and(edges, group, chains);
  std::vector<cv::Point> points;
  cv::findNonZero(chains, points);
  if (points.size() < 3) return false;
  cv::convexHull(points, hull);
  return true;
}

// One gap in an outline that does not close, bridged: where a stone's rim has the backdrop's
// grey (a grey stone's shaded top on grey felt, lamp-03-felt's left view: 76 px with no edge),
// no closing bridges it. The largest group of edge chains (joined at `widest` px, the widest
// closing tried) is the outline seen; the edges of its convex hull run along it except across
// the gap. If exactly one hull edge leaves the chains by more than `widest` px at its middle, it
// is drawn into `edges` (a straight chord: its ends are the chains' ends) and its length returned;
// else nothing is drawn (two such edges are two gaps, or a concave bay the chains go round) and
// 0 returned. Nor is a gap longer than kMaxBridgedShare of the hull's perimeter bridged: that is
// not a stretch of rim the LoG missed but a side it never saw (a pale stone's whole shaded side
// against its shadow, 180-370 px on the lamp catalogue), the region step's to find.
double BridgeOneGap(cv::Mat1b& edges, int widest) {
  cv::Mat1b chains;
  std::vector<cv::Point> hull;
  if (!LargestChainGroup(edges, widest, chains, hull)) return 0.0;
  cv::Mat1f distance;
  cv::distanceTransform(chains == 0, distance, cv::DIST_L2, 3);
  int gaps = 0;
  cv::Point from, to;
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const cv::Point a = hull[i], b = hull[(i + 1) % hull.size()];
    const cv::Point middle = (a + b) / 2;
    if (distance(middle) > static_cast<float>(widest)) {
      ++gaps;
      from = a;
      to = b;
    }
  }
  const double gap = cv::norm(to - from);
  if (gaps != 1 || gap > kMaxBridgedShare * cv::arcLength(hull, true)) return 0.0;
  cv::line(edges, from, to, cv::Scalar(255), 1, cv::LINE_8);
  return gap;
}

// The share of the LoG's edge chains of some length (kRegionChainMinPx pixels; specks and the
// backdrop's texture are shorter) that lie farther than kRegionBandPx from `region`: 0 where it
// holds the whole pebble whose outline they trace.
double ChainsOutsideShare(const cv::Mat1b& region, const cv::Mat1b& edges) {
  cv::Mat labels, stats, centroids;
  cv::connectedComponentsWithStats(edges, labels, stats, centroids, 8);
  cv::Mat1b near_region;
  cv::dilate(region, near_region, Disk(kRegionBandPx));
  long chains = 0, outside = 0;
  for (int y = 0; y < edges.rows; ++y) {
    for (int x = 0; x < edges.cols; ++x) {
      const int label = labels.at<int>(y, x);
      if (label == 0 || stats.at<int>(label, cv::CC_STAT_AREA) < kRegionChainMinPx) continue;
      ++chains;
      outside += near_region(y, x) == 0;
    }
  }
  return chains > 0 ? static_cast<double>(outside) / static_cast<double>(chains) : 0.0;
}

// The pebble's silhouette from the edge map: gaps closed, the largest outer outline filled (its
// holes with it), spurs left by touching backdrop texture opened away. Retries with a wider
// closing when the outline does not close (the filled region is then a thin ring).
cv::Mat1b Silhouette(const cv::Mat1b& edges,
                     const fs::path& image,
                     double close_px,
                     const EdgeOptions& options,
                     double& bridged_gap_px,
                     bool may_bridge = true) {
  const double image_area = static_cast<double>(edges.total());
  const double min_area = options.min_object_fraction * image_area;
  bool large_chain = false;  // an edge chain spanning more than a speck
  for (int attempt = 0; attempt < 4; ++attempt) {
    const int radius = static_cast<int>(std::lround(close_px * (1 << attempt)));
    // Dilating the edge chains bridges gaps between their ends (a closing would not: it fills
    // concavities, not gaps along a thin line); each outer region is filled, holes and all, and
    // eroded back by the same radius, which leaves a speck a speck and an open ring a thin line.
    cv::Mat grown;
    cv::dilate(edges, grown, Disk(radius));
    const std::vector<Region> grown_regions = OuterRegions(grown);
    if (grown_regions.empty()) break;
    cv::Mat1b filled(edges.size(), std::uint8_t{0});
    for (std::size_t i = 0; i < grown_regions.size(); ++i) {
      const cv::Rect box = cv::boundingRect(grown_regions[i].outline);
      large_chain |=
          static_cast<double>(box.width - 2 * radius) * (box.height - 2 * radius) >= min_area;
      cv::drawContours(filled,
                       std::vector<std::vector<cv::Point>>{grown_regions[i].outline},
                       0,
                       cv::Scalar(255),
                       cv::FILLED);
    }
    cv::Mat1b shrunk, opened;
    cv::erode(filled, shrunk, Disk(radius));
    // Spurs left by backdrop texture touching the outline are opened away.
    cv::morphologyEx(shrunk, opened, cv::MORPH_OPEN, Disk(radius + 1));
    const std::vector<Region> regions = OuterRegions(opened);
    // Nothing large, or a thin ring: the outline has not closed yet; close wider.
    if (regions.empty() || regions.front().area < min_area || Solidity(regions.front()) < 0.6) {
      continue;
    }
    cv::Mat1b mask(edges.size(), std::uint8_t{0});
    cv::drawContours(mask,
                     std::vector<std::vector<cv::Point>>{regions.front().outline},
                     0,
                     cv::Scalar(1),
                     cv::FILLED);
    const bool two_objects =
        regions.size() > 1 && regions[1].area >= options.second_object_ratio * regions[0].area;
    // A small loop closed first (the rim at a stone's lit end and a chain of its texture), the
    // pebble's own outline still open round it: not the pebble.
    if (!two_objects && ChainsOutsideShare(mask, edges) > kRegionMaxChainsOutside) continue;
    if (two_objects) {
      throw Error::BadFile(
          image.string(),
          fmt::format("two separate objects of similar size ({:.0f} and {:.0f} pixels): expected "
                      "one pebble per photograph",
                      regions[0].area,
                      regions[1].area));
    }
    return mask;
  }
  if (large_chain && may_bridge) {
    const int widest = static_cast<int>(std::lround(close_px * 8));
    cv::Mat1b bridged = edges.clone();
    const double gap = BridgeOneGap(bridged, widest);
    if (gap > 0.0) {
      try {
        cv::Mat1b mask = Silhouette(bridged, image, close_px, options, bridged_gap_px, false);
        bridged_gap_px = gap;
        return mask;
      } catch (const OutlineNotFound&) {
        // still open elsewhere: the LoG's own reason below stands
      }
    }
  }
  if (!large_chain) {
    throw OutlineNotFound(
        Error::BadFile(image.string(),
                       "no object found: expected one pebble clearly set off from the backdrop")
            .what());
  }
  // An outline cut by the frame is open where it leaves the image (or an edge chain of the
  // backdrop runs off it: the region step, if on, decides, and its silhouette is checked too).
  try {
    CheckBorder(edges, image, 2);
  } catch (const Error& e) {
    throw OutlineNotFound(e.what());
  }
  throw OutlineNotFound(
      Error::BadFile(image.string(),
                     "the pebble's outline does not close: expected a pebble with a visible "
                     "edge all round (see where the red edge chains stop on its QA image: there "
                     "the stone has the backdrop's shade; photograph it on a backdrop of another "
                     "shade or colour, lit so that its whole outline shows)")
          .what());
}

// Dark lines (DarkLineSilhouette): where the smoothed image's larger Hessian eigenvalue, at
// kDarkLineSigmas times the LoG's sigma, is a maximum across the line, that eigenvalue in its
// robust spreads; 0 elsewhere.
cv::Mat1f DarkLineStrength(const cv::Mat1f& grey, double sigma_px) {
  cv::Mat1f smooth, xx, yy, xy;
  cv::GaussianBlur(grey, smooth, cv::Size(), kDarkLineSigmas * sigma_px);
  cv::Sobel(smooth, xx, CV_32F, 2, 0, 3, 0.25);  // grey levels per pixel squared
  cv::Sobel(smooth, yy, CV_32F, 0, 2, 3, 0.25);
  cv::Sobel(smooth, xy, CV_32F, 1, 1, 3, 0.25);
  cv::Mat1f larger(grey.size());
  for (int y = 0; y < grey.rows; ++y) {
    for (int x = 0; x < grey.cols; ++x) {
      const float a = xx(y, x), b = xy(y, x), c = yy(y, x);
      larger(y, x) = 0.5f * (a + c) + std::sqrt(0.25f * (a - c) * (a - c) + b * b);
    }
  }
  const double spread = RobustSpread(larger);
  cv::Mat1f strength(grey.size(), 0.0f);
  for (int y = 1; y + 1 < grey.rows; ++y) {
    for (int x = 1; x + 1 < grey.cols; ++x) {
      const float here = larger(y, x);
      if (here <= 0.0f) continue;
      // The eigenvector of the larger eigenvalue: across the line.
      const float a = xx(y, x), b = xy(y, x), c = yy(y, x);
      float vx = b, vy = here - a;
      if (std::abs(vx) + std::abs(vy) < 1e-12f)
        vx = a >= c ? 1.0f : 0.0f, vy = a >= c ? 0.0f : 1.0f;
      const float length = std::hypot(vx, vy);
      const int dx = static_cast<int>(std::lround(vx / length)),
                dy = static_cast<int>(std::lround(vy / length));
      if (here >= larger(y + dy, x + dx) && here >= larger(y - dy, x - dx)) {
        strength(y, x) = static_cast<float>(static_cast<double>(here) / spread);
      }
    }
  }
  return strength;
}

// The dark-line step, for a view whose LoG outline does not close. Where a stone's shaded side
// meets its own shadow the two have about the same grey (the same room light falls on both), so
// the LoG finds no step there; but the sheet right next to the stone is darker still (the stone
// hides part of the room from it), and the rim is a dark line: the grey falls towards the rim
// from the stone's side and rises away from it on the shadow's, or rises from a stone's flat
// shading (the hard catalogue: a valley 13 grey levels deep on grey card, a knee on paper). A dark
// line is where the smoothed image's larger Hessian eigenvalue is a maximum across the line
// (Steger's ridges, at twice the LoG's sigma, where the line is a few pixels wide); its strength is
// that eigenvalue in its robust spreads, kept by the same hysteresis as the LoG's crossings. The
// LoG's chains and the dark lines together cut the photograph into cells; the pebble is the cell
// holding most of the LoG chains' hull (the shadow's own outline is a dark line too, on its far
// side, and it bounds another cell: the shadow). Throws OutlineNotFound where no such cell holds
// the LoG's chains.
cv::Mat1b DarkLineSilhouette(const cv::Mat1f& grey,
                             const cv::Mat1b& edges,
                             double sigma_px,
                             double close_px,
                             const fs::path& image,
                             const EdgeOptions& options) {
  const auto refuse = [&](const std::string& why) {
    throw OutlineNotFound(Error::BadFile(image.string(), why).what());
  };
  const cv::Mat1f strength = DarkLineStrength(grey, sigma_px);
  const cv::Mat1b lines = Hysteresis(strength,
                                     kDarkLineLowSpreads,
                                     kDarkLineHighSpreads,
                                     static_cast<int>(std::lround(kLongChainSigmas * sigma_px)));
  // The LoG chains' group and its hull: where the pebble is.
  cv::Mat1b chains;
  std::vector<cv::Point> hull;
  if (!LargestChainGroup(edges, static_cast<int>(std::lround(close_px * 8)), chains, hull)) {
    refuse("too few edge chains to start the dark-line step from");
  }
  cv::Mat1b hull_mask(edges.size(), std::uint8_t{0});
  cv::fillConvexPoly(hull_mask, hull, cv::Scalar(255));
  // The cells between the chains and the lines, each line widened by `radius` to close its
  // small gaps; the pebble's cell, widened back. A gap wider than the widening lets the pebble's
  // cell run into the shadow's: a wider closing then gives a much smaller cell. So the closing
  // widens (1, 2, 4 times close_px) while that happens, and the cell that no wider closing
  // shrinks by more than kDarkLineLeakShare is the pebble's.
  cv::Mat1b boundary, near_chains;
  cv::dilate(edges, near_chains, Disk(static_cast<int>(std::lround(close_px)) + kDarkLineGrowPx));
  cv::bitwise_or(edges, lines & (near_chains == 0), boundary);
  const auto cell_at = [&](int radius) {
    cv::Mat1b walls;
    cv::dilate(boundary, walls, Disk(radius));
    cv::Mat labels;
    const int n = cv::connectedComponents(walls == 0, labels, 4, CV_32S);
    std::vector<long> in_hull(static_cast<std::size_t>(n), 0);
    for (int y = 0; y < labels.rows; ++y) {
      for (int x = 0; x < labels.cols; ++x) {
        const int label = labels.at<int>(y, x);
        if (label > 0 && hull_mask(y, x)) ++in_hull[static_cast<std::size_t>(label)];
      }
    }
    cv::Mat1b back(edges.size(), std::uint8_t{0});
    if (n < 2) return back;
    const auto best = std::max_element(in_hull.begin() + 1, in_hull.end());
    if (*best == 0) return back;
    const cv::Mat inside = labels == static_cast<int>(best - in_hull.begin());
    cv::dilate(inside, back, Disk(radius + kDarkLineGrowPx));
    return back;
  };
  const int radius = static_cast<int>(std::lround(close_px));
  cv::Mat1b cell = cell_at(radius);
  for (int widen = 2; widen <= 4; widen *= 2) {
    cv::Mat1b wider = cell_at(widen * radius);
    if (cv::countNonZero(wider) >= (1.0 - kDarkLineLeakShare) * cv::countNonZero(cell)) break;
    cell = wider;
  }
  const std::vector<Region> regions = OuterRegions(cell);
  const double min_area = options.min_object_fraction * static_cast<double>(edges.total());
  if (regions.empty() || regions.front().area < min_area || Solidity(regions.front()) < 0.6) {
    refuse("the dark lines close no pebble-sized cell");
  }
  cv::Mat1b mask(edges.size(), std::uint8_t{0});
  cv::drawContours(mask,
                   std::vector<std::vector<cv::Point>>{regions.front().outline},
                   0,
                   cv::Scalar(1),
                   cv::FILLED);
  // The cell touches the frame: the lines did not close round the pebble.
  try {
    CheckBorder(mask, image, 0);
  } catch (const Error& e) {
    throw OutlineNotFound(e.what());
  }
  return mask;
}

// How far `a` reaches beyond `b`: the largest distance from `b` of a pixel of `a`, pixels.
double Beyond(const cv::Mat1b& a, const cv::Mat1b& b) {
  cv::Mat1f distance;
  cv::distanceTransform(b == 0, distance, cv::DIST_L2, 3);
  double most = 0.0;
  cv::minMaxLoc(distance, nullptr, &most, nullptr, nullptr, a);
  return most;
}

// The region step's outline settled on the stone's own colour edge. GrabCut's outline of a dark
// stone on felt takes in the felt's dark flecks where they touch the stone (bumps of 2-4 px,
// lamp-09-felt: IoU 0.961, the height 5 % large): in colour models of RGB a dark fleck is as much
// stone as felt. Its chromaticity is the felt's. So each outline point moves along its normal,
// by at most kSnapPx, to where the gradient of the pixels' chromatic projection (0 the
// backdrop's chromaticity, 1 the stone's) is strongest, if that is above kSnapMinSpreads of the
// projection's gradient spread; the moves are then smoothed by a running median along the
// outline (kSnapMedianPoints), so a fleck carries no point off on its own. (The grey gradient
// drew the outline outwards, onto the felt's own texture: IoU 0.945. Moves of up to 4 px gained
// lamp-09-felt as much but cost pale stones on paper a pixel inwards, 0.996 -> 0.986.)
cv::Mat1b SnapToEdges(const cv::Mat1b& mask, const cv::Mat1f& gradient, double spread) {
  const std::vector<Region> regions = OuterRegions(mask);
  if (regions.empty()) return mask;
  const std::vector<cv::Point>& c = regions.front().outline;
  const int n = static_cast<int>(c.size());
  if (n < 2 * kSnapMedianPoints + 1) return mask;
  const double outward = OutwardSign(c);
  const auto at = [&](const cv::Point2f& p) {
    const float x = std::clamp(p.x, 0.0f, static_cast<float>(gradient.cols - 1));
    const float y = std::clamp(p.y, 0.0f, static_cast<float>(gradient.rows - 1));
    const int x0 = std::min(static_cast<int>(x), gradient.cols - 2);
    const int y0 = std::min(static_cast<int>(y), gradient.rows - 2);
    const float fx = x - static_cast<float>(x0), fy = y - static_cast<float>(y0);
    return (1 - fy) * ((1 - fx) * gradient(y0, x0) + fx * gradient(y0, x0 + 1)) +
           fy * ((1 - fx) * gradient(y0 + 1, x0) + fx * gradient(y0 + 1, x0 + 1));
  };
  std::vector<cv::Point2f> normals(static_cast<std::size_t>(n));
  std::vector<float> moves(static_cast<std::size_t>(n), 0.0f);
  for (int i = 0; i < n; ++i) {
    const cv::Point d =
        c[static_cast<std::size_t>((i + 3) % n)] - c[static_cast<std::size_t>((i - 3 + n) % n)];
    const double length = std::hypot(d.x, d.y);
    if (length == 0.0) continue;
    const cv::Point2f normal(static_cast<float>(outward * d.y / length),
                             static_cast<float>(-outward * d.x / length));
    normals[static_cast<std::size_t>(i)] = normal;
    const cv::Point2f p(static_cast<float>(c[static_cast<std::size_t>(i)].x),
                        static_cast<float>(c[static_cast<std::size_t>(i)].y));
    float best = static_cast<float>(kSnapMinSpreads * spread), best_t = 0.0f;
    for (float t = -kSnapPx; t <= kSnapPx; t += 0.5f) {
      const float g = at(p + t * normal);
      if (g > best) best = g, best_t = t;
    }
    moves[static_cast<std::size_t>(i)] = best_t;
  }
  std::vector<cv::Point> moved(static_cast<std::size_t>(n));
  std::vector<float> window(2 * kSnapMedianPoints + 1);
  for (int i = 0; i < n; ++i) {
    for (int k = -kSnapMedianPoints; k <= kSnapMedianPoints; ++k) {
      window[static_cast<std::size_t>(k + kSnapMedianPoints)] =
          moves[static_cast<std::size_t>((i + k + n) % n)];
    }
    std::nth_element(window.begin(), window.begin() + kSnapMedianPoints, window.end());
    const float t = window[static_cast<std::size_t>(kSnapMedianPoints)];
    const cv::Point2f p = cv::Point2f(static_cast<float>(c[static_cast<std::size_t>(i)].x),
                                      static_cast<float>(c[static_cast<std::size_t>(i)].y)) +
                          t * normals[static_cast<std::size_t>(i)];
    moved[static_cast<std::size_t>(i)] =
        cv::Point(static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y)));
  }
  cv::Mat1b snapped(mask.size(), std::uint8_t{0});
  cv::fillPoly(snapped, std::vector<std::vector<cv::Point>>{moved}, cv::Scalar(1));
  return snapped;
}

// The region step, for a view whose LoG outline does not close or is not found: a pale stone's
// shaded side as dark as the shadow it casts, a dark stone on dark textured felt. Grey levels
// cannot tell these apart; colour can. A shadow darkens the backdrop without changing its
// chromaticity (the light is the same, only less of it), while a stone has its own. So:
// 1. chromaticity (b - r, b + r - 2 g over b + g + r) of the slightly smoothed photograph, and
//    the backdrop's from the median over a frame along the image's edges (shadow or not);
// 2. each pixel's chromatic distance from the backdrop, split by Otsu's threshold; the largest
//    region is the seed;
// 3. OpenCV's GrabCut (colour models of pebble and backdrop, a contrast-sensitive boundary)
//    started from the seed (definitely pebble deep inside it, definitely backdrop well outside)
//    on a crop around it, settles the outline on the photograph's own edges;
// 4. with `snap` (the view's outline, not the colour check's), the outline settled on the
//    stone's colour edge (SnapToEdges).
// Throws (naming the image) when the photograph has no colour, or the seed is too small or no
// stronger than the backdrop's own variation: then the pebble's colour is the backdrop's.
cv::Mat1b RegionSilhouette(const cv::Mat& bgr,
                           const std::string& log_failure,
                           const EdgeOptions& options,
                           bool snap) {
  const auto refuse = [&](const std::string& why) {
    throw Error(fmt::format(
        "{}; the region step found no pebble by its colour either: {}", log_failure, why));
  };
  if (bgr.channels() != 3) refuse("the photograph has no colour");
  cv::Mat3f photo, smooth;
  bgr.convertTo(photo, CV_32F);
  cv::GaussianBlur(photo, smooth, cv::Size(), kRegionSmoothPx);
  std::vector<cv::Mat1f> ch;
  cv::split(smooth, ch);
  cv::Mat1f sum, c1, c2;
  sum = ch[0] + ch[1] + ch[2] + 1.0;
  c1 = (ch[0] - ch[2]) / sum;
  c2 = (ch[0] + ch[2] - 2.0 * ch[1]) / sum;
  // The backdrop's chromaticity and its spread, over a frame of kRegionFramePx along the edges.
  std::vector<float> f1, f2;
  const int frame = std::min({kRegionFramePx, bgr.cols / 4, bgr.rows / 4});
  for (int y = 0; y < bgr.rows; ++y) {
    for (int x = 0; x < bgr.cols; ++x) {
      if (x < frame || y < frame || x >= bgr.cols - frame || y >= bgr.rows - frame) {
        f1.push_back(c1(y, x));
        f2.push_back(c2(y, x));
      }
    }
  }
  const auto median = [](std::vector<float> v) {
    auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
    std::nth_element(v.begin(), mid, v.end());
    return *mid;
  };
  const float b1 = median(f1), b2 = median(f2);
  cv::Mat1f distance;
  cv::magnitude(c1 - static_cast<double>(b1), c2 - static_cast<double>(b2), distance);
  std::vector<float> frame_distance(f1.size());
  for (std::size_t i = 0; i < f1.size(); ++i) {
    frame_distance[i] = std::hypot(f1[i] - b1, f2[i] - b2);
  }
  const double backdrop_spread = static_cast<double>(median(frame_distance));
  double largest = 0.0;
  cv::minMaxLoc(distance, nullptr, &largest);
  if (!(largest > 0.0)) {
    refuse(
        "the photograph is grey (in colour, the region step could tell the stone from its "
        "shadow and the backdrop by their colours)");
  }
  cv::Mat1b distance8, split;
  distance.convertTo(distance8, CV_8U, 255.0 / largest);
  cv::threshold(distance8, split, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU);
  const std::vector<Region> regions = OuterRegions(split);
  const double min_area = options.min_object_fraction * static_cast<double>(bgr.total());
  if (regions.empty() || regions.front().area < min_area) refuse("no region of its own colour");
  cv::Mat1b seed(bgr.size(), std::uint8_t{0});
  cv::drawContours(seed,
                   std::vector<std::vector<cv::Point>>{regions.front().outline},
                   0,
                   cv::Scalar(255),
                   cv::FILLED);
  // The seed's typical chromatic distance against the backdrop's own (the median of each), and
  // its chromaticity, the stone's: each pixel goes to the nearer of the two along the line from
  // the backdrop's to the stone's. (A deep shadow's chromaticity drifts a little, in a
  // photograph's compression or a bluer room light, but seldom towards the stone's.)
  std::vector<float> seed_distance, s1, s2;
  for (int y = 0; y < bgr.rows; ++y) {
    for (int x = 0; x < bgr.cols; ++x) {
      if (seed(y, x)) {
        seed_distance.push_back(distance(y, x));
        s1.push_back(c1(y, x) - b1);
        s2.push_back(c2(y, x) - b2);
      }
    }
  }
  const double contrast = static_cast<double>(median(seed_distance));
  if (contrast < kRegionMinContrast * backdrop_spread) {
    refuse(
        fmt::format("its colour differs from the backdrop's by {:.3g} (median), less than {} "
                    "times the backdrop's own variation, {:.3g}: photograph it on a backdrop "
                    "of another colour, or lit so that its whole outline shows",
                    contrast,
                    kRegionMinContrast,
                    backdrop_spread));
  }
  const float p1 = median(s1), p2 = median(s2);
  cv::Mat1f along;
  along = ((c1 - static_cast<double>(b1)) * static_cast<double>(p1) +
           (c2 - static_cast<double>(b2)) * static_cast<double>(p2)) /
          static_cast<double>(p1 * p1 + p2 * p2);
  cv::Mat1b nearer_stone;
  nearer_stone = along > 0.5;
  const std::vector<Region> stone = OuterRegions(nearer_stone);
  if (stone.empty() || stone.front().area < min_area) refuse("no region of the stone's colour");
  seed.setTo(0);
  cv::drawContours(seed,
                   std::vector<std::vector<cv::Point>>{stone.front().outline},
                   0,
                   cv::Scalar(255),
                   cv::FILLED);
  // GrabCut on a crop: definitely backdrop beyond kRegionBandPx outside the seed, probably
  // backdrop within it, probably pebble in the seed, definitely pebble kRegionBandPx inside.
  const cv::Rect box = cv::boundingRect(stone.front().outline);
  const int margin = 3 * kRegionBandPx;
  const cv::Rect crop =
      cv::Rect(box.x - margin, box.y - margin, box.width + 2 * margin, box.height + 2 * margin) &
      cv::Rect(0, 0, bgr.cols, bgr.rows);
  const cv::Mat1b seed_crop = seed(crop);
  cv::Mat1b outer, inner;
  cv::dilate(seed_crop, outer, Disk(kRegionBandPx));
  cv::erode(seed_crop, inner, Disk(kRegionBandPx));
  cv::Mat1b labels(crop.size(), static_cast<std::uint8_t>(cv::GC_BGD));
  labels.setTo(cv::GC_PR_BGD, outer);
  labels.setTo(cv::GC_PR_FGD, seed_crop);
  labels.setTo(cv::GC_FGD, inner);
  cv::Mat background_model, foreground_model;
  cv::theRNG() = cv::RNG(kRegionRngSeed);  // GrabCut's k-means draws: the same outline every run
  cv::grabCut(bgr(crop),
              labels,
              cv::Rect(),
              background_model,
              foreground_model,
              kRegionIterations,
              cv::GC_INIT_WITH_MASK);
  cv::Mat1b pebble_crop;
  pebble_crop = (labels == cv::GC_FGD) | (labels == cv::GC_PR_FGD);
  const std::vector<Region> found = OuterRegions(pebble_crop);
  if (found.empty() || found.front().area < min_area) refuse("GrabCut kept no pebble");
  cv::Mat1b mask(bgr.size(), std::uint8_t{0});
  cv::drawContours(mask(crop),
                   std::vector<std::vector<cv::Point>>{found.front().outline},
                   0,
                   cv::Scalar(1),
                   cv::FILLED);
  if (!snap) return mask;
  cv::Mat1f along_gx;
  const cv::Mat1f along_gradient = GradientMagnitude(along, along_gx);
  return SnapToEdges(mask, along_gradient, RobustSpread(along_gx));
}

// The region step's outline against the LoG's own evidence: every edge chain of some length
// (kRegionChainMinPx pixels; specks and the backdrop's texture are shorter) lies within
// kRegionBandPx of it when it holds the whole pebble (measured: all of them, in every view of
// the lamp catalogue it found). Where a part of the stone has the backdrop's colour the region
// stops short, and the chains around that part are left outside (a new user's grey stones on
// grey card: 39-47 % of them outside): then the view fails, saying so, rather than measure part
// of a pebble.
void CheckRegionHoldsTheEdges(const cv::Mat1b& region,
                              const cv::Mat1b& edges,
                              const std::string& log_failure) {
  const double share = ChainsOutsideShare(region, edges);
  if (share > kRegionMaxChainsOutside) {
    throw Error(fmt::format(
        "{}; the region step found part of a pebble by its colour, leaving {:.0f} % of the LoG's "
        "edge chains outside it (part of the stone has the backdrop's colour): photograph it on "
        "a backdrop of another colour, or lit so that its whole outline shows",
        log_failure,
        100.0 * share));
  }
}

// The colour check of a closed LoG outline. Where the stone's rim is about as bright as the
// backdrop (a grey stone on grey card), the faint dark halo a pebble casts where it meets the
// sheet softens the step outwards, and the LoG's zero crossing follows the halo's outer side:
// the outline takes in a band of backdrop 2 to 4 px wide (IoU 0.958-0.974 on the lamp
// catalogue's grey card). The halo has the backdrop's colour, not the stone's, so the region
// step, run on the same view, stops at the stone. Each cue errs its own way: the LoG outline by
// taking in backdrop that looks like an edge, the region step by about a pixel either way where
// the colours blend. So a pixel is pebble where the LoG outline holds it and the region step's,
// widened by kColourCheckTolerancePx, does too: a band of backdrop is cut away, a pixel's
// disagreement is not (measured: the catalogue's worst LoG view 0.958 -> 0.973, every grey-card
// view 0.985 or more; the shipped samples' views as good or better, 0.995 -> 0.999 at best).
// The check is skipped, and the LoG's outline kept, where colour cannot tell the stone from the
// backdrop (a grey photograph, a stone of the backdrop's colour: the region step's own refusals,
// or its region leaving LoG chains outside) or where the two outlines are not one pebble's (IoU
// under kColourCheckMinAgreement).
void TrimByColour(cv::Mat1b& mask,
                  const cv::Mat1b& edges,
                  const fs::path& image,
                  const ContourOptions& options,
                  ViewContour& v) {
  cv::Mat1b region;
  try {
    const cv::Mat colour = ReadImage(image, cv::IMREAD_COLOR, options.max_megapixels);
    region = RegionSilhouette(colour, "the colour check", options.edge, false);
    CheckRegionHoldsTheEdges(region, edges, "the colour check");
  } catch (const Error&) {
    return;  // colour cannot tell this stone from its backdrop: the LoG's outline stands
  }
  cv::Mat1b both_mask, either_mask;
  cv::bitwise_and(mask, region, both_mask);
  cv::bitwise_or(mask, region, either_mask);
  const double both = cv::countNonZero(both_mask);
  const double either = cv::countNonZero(either_mask);
  v.colour_agreement = either > 0.0 ? both / either : 0.0;
  if (v.colour_agreement < kColourCheckMinAgreement) return;
  cv::Mat1b grown;
  cv::dilate(region, grown, Disk(kColourCheckTolerancePx));
  cv::bitwise_and(mask, grown, both_mask);
  const std::vector<Region> regions = OuterRegions(both_mask);
  if (regions.empty()) return;
  mask.setTo(0);
  cv::drawContours(mask,
                   std::vector<std::vector<cv::Point>>{regions.front().outline},
                   0,
                   cv::Scalar(1),
                   cv::FILLED);
  v.segmentation = Segmentation::kLogAndColour;
}

// The filled outline holds the edge pixels themselves, about half of which lie just outside the
// zero crossing. A boundary pixel whose LoG sign differs from the sign a few pixels inside (the
// interior side of the crossing, whichever the contrast's polarity) is outside the edge: drop it.
void TrimOuterEdgePixels(cv::Mat1b& mask, const cv::Mat1f& response) {
  cv::Mat1b core;
  cv::erode(mask, core, Disk(2));
  cv::Mat1b inner;
  cv::erode(mask, inner, cv::Mat());
  cv::Mat1f interior_sum;
  cv::Mat1f interior_response;
  response.copyTo(interior_response);
  interior_response.setTo(0.0, core == 0);
  cv::boxFilter(interior_response, interior_sum, CV_32F, cv::Size(7, 7), cv::Point(-1, -1), false);
  for (int y = 0; y < mask.rows; ++y) {
    for (int x = 0; x < mask.cols; ++x) {
      if (!mask(y, x) || inner(y, x)) continue;  // only the outermost ring
      const float inside = interior_sum(y, x), here = response(y, x);
      if (inside != 0.0f && (inside > 0.0f) != (here > 0.0f)) mask(y, x) = 0;
    }
  }
}

// The outline as sub-pixel points: the boundary pixels' centres, smoothed along the curve over a
// few pixels to remove the staircase, then moved half a pixel outwards, onto the edge of the
// pixels they stand for (so extents and areas agree with the pixel count).
std::vector<Vector2d> SmoothOutline(const cv::Mat1b& mask) {
  std::vector<Region> regions = OuterRegions(mask);
  PEBBLEDEM_CHECK(!regions.empty(), "a silhouette mask has an outline");
  const auto& c = regions.front().outline;
  const int n = static_cast<int>(c.size());
  const int half = std::min(2, (n - 1) / 2);
  std::vector<Vector2d> points(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    Vector2d sum = Vector2d::Zero();
    for (int k = -half; k <= half; ++k) {
      const cv::Point& p = c[static_cast<std::size_t>((i + k + n) % n)];
      sum += Vector2d(p.x, p.y);
    }
    points[static_cast<std::size_t>(i)] = sum / (2 * half + 1);
  }
  if (n < 3) return points;
  const double outward = OutwardSign(c);  // the smoothing keeps the tracing's direction
  std::vector<Vector2d> moved(points.size());
  for (int i = 0; i < n; ++i) {
    const Vector2d tangent = points[static_cast<std::size_t>((i + 2) % n)] -
                             points[static_cast<std::size_t>((i - 2 + n) % n)];
    const Vector2d normal = Vector2d(tangent.y(), -tangent.x()).normalized() * outward;
    moved[static_cast<std::size_t>(i)] = points[static_cast<std::size_t>(i)] + 0.5 * normal;
  }
  return moved;
}

// Long axis horizontal: the principal axis of the silhouette (second moments) is the pebble's
// axis; length and height are the outline's extents along and across it. The extreme points are
// the middles of the outline's ends along the axis (a flat end has many near-extreme pixels), the
// chord joins them, and the curves are measured across the axis from the chord, so both meet at
// z = 0 at x = 0 and x = 100 as eq. (1) requires. (Turning until the chord itself is horizontal
// would find the longest diagonal of a boxy outline, not its length.)
void OrientAndSplit(ViewContour& v, const cv::Mat1b& mask, int samples) {
  const cv::Moments m = cv::moments(mask, true);
  const double angle = 0.5 * std::atan2(2.0 * m.mu11, m.mu20 - m.mu02);
  const Vector2d axis(std::cos(angle), std::sin(angle));
  const Vector2d up(axis.y(), -axis.x());  // image y points down
  v.rotation_deg = angle * 180.0 / kPi;

  double s_min = 1e300, s_max = -1e300, t_min = 1e300, t_max = -1e300;
  for (const Vector2d& p : v.outline_px) {
    s_min = std::min(s_min, p.dot(axis));
    s_max = std::max(s_max, p.dot(axis));
    t_min = std::min(t_min, p.dot(up));
    t_max = std::max(t_max, p.dot(up));
  }
  v.length_px = s_max - s_min;
  v.height_px = t_max - t_min;
  constexpr double kEndTolerancePx = 0.5;
  Vector2d start = Vector2d::Zero(), end = Vector2d::Zero();
  int n_start = 0, n_end = 0;
  for (const Vector2d& p : v.outline_px) {
    if (p.dot(axis) < s_min + kEndTolerancePx) start += p, ++n_start;
    if (p.dot(axis) > s_max - kEndTolerancePx) end += p, ++n_end;
  }
  v.chord_start_px = start / n_start;
  v.chord_end_px = end / n_end;

  // The outline in the chord's frame: x along the axis from the start, z across it from the chord.
  const double s0 = v.chord_start_px.dot(axis), chord_px = v.chord_end_px.dot(axis) - s0;
  const double t0 = v.chord_start_px.dot(up), t1 = v.chord_end_px.dot(up);
  std::vector<Vector2d> local(v.outline_px.size());
  for (std::size_t i = 0; i < local.size(); ++i) {
    const double x = v.outline_px[i].dot(axis) - s0;
    local[i] = {x, v.outline_px[i].dot(up) - (t0 + (t1 - t0) * x / chord_px)};
  }

  const double to_units = 100.0 / chord_px;
  v.x.resize(static_cast<std::size_t>(samples));
  v.z_upper.assign(static_cast<std::size_t>(samples), 0.0);
  v.z_lower.assign(static_cast<std::size_t>(samples), 0.0);
  for (int k = 0; k < samples; ++k) {
    const double x_units = 100.0 * k / (samples - 1);
    v.x[static_cast<std::size_t>(k)] = x_units;
    if (k == 0 || k == samples - 1) continue;  // eq. (1): both curves meet at the extreme points
    const double x_px = x_units / to_units;
    double upper = -1e300, lower = 1e300;
    for (std::size_t i = 0; i < local.size(); ++i) {
      const Vector2d& a = local[i];
      const Vector2d& b = local[(i + 1) % local.size()];
      if ((a.x() - x_px) * (b.x() - x_px) > 0.0 || a.x() == b.x()) continue;
      const double z = a.y() + (b.y() - a.y()) * (x_px - a.x()) / (b.x() - a.x());
      upper = std::max(upper, z);
      lower = std::min(lower, z);
    }
    if (upper < lower) continue;  // cannot happen inside the chord of a closed outline
    v.z_upper[static_cast<std::size_t>(k)] = upper * to_units;
    v.z_lower[static_cast<std::size_t>(k)] = lower * to_units;
  }
}

}  // namespace

namespace {

double Relative(double a, double b) {
  return std::abs(a - b) / (0.5 * (a + b));
}

}  // namespace

ViewContour ExtractViewContour(const fs::path& image,
                               View view,
                               double mm_per_pixel,
                               const ContourOptions& options) {
  options.Validate();
  const cv::Mat grey = ReadImage(image, cv::IMREAD_GRAYSCALE, options.max_megapixels);
  ViewContour v;
  v.view = view;
  v.image = image;
  v.mm_per_pixel = mm_per_pixel;
  v.sigma_px = options.edge.sigma_px > 0.0 ? options.edge.sigma_px : DefaultSigma(grey.size());

  cv::Mat1f grey_f, smooth, response;
  grey.convertTo(grey_f, CV_32F);
  cv::GaussianBlur(grey_f, smooth, cv::Size(), v.sigma_px);
  cv::Laplacian(smooth, response, CV_32F, 3);
  cv::Mat1f gx;
  const cv::Mat1f gradient = GradientMagnitude(smooth, gx);
  v.noise_spread = RobustSpread(gx);
  const cv::Mat1b edges = Hysteresis(
      ZeroCrossingStrength(grey_f,
                           gradient,
                           response,
                           v.sigma_px,
                           options.edge.max_edge_blur_px > 0.0 ? options.edge.max_edge_blur_px
                                                               : std::max(3.0, 1.5 * v.sigma_px)),
      options.edge.low_threshold * v.noise_spread,
      options.edge.high_threshold * v.noise_spread,
      static_cast<int>(std::lround(kLongChainSigmas * v.sigma_px)));
  const double close_px =
      options.edge.close_px > 0.0 ? options.edge.close_px : std::max(2.0, 1.5 * v.sigma_px);
  cv::Mat1b mask;
  try {
    try {
      mask = Silhouette(edges, image, close_px, options.edge, v.bridged_gap_px);
      TrimOuterEdgePixels(mask, response);
      v.segmentation = Segmentation::kLog;
      if (options.edge.colour_check) TrimByColour(mask, edges, image, options, v);
    } catch (const OutlineNotFound& e) {
      if (!options.edge.region_fallback && !options.edge.dark_line) throw;
      // Two steps find the pebble where the LoG outline does not close: the rim's dark line
      // (where the stone's shaded side has its shadow's grey and colour: a neutral stone) and
      // the region step (where it has the shadow's grey but its own colour). Each fails the same
      // way, by taking in the shadow beside the stone where its own cue is missing: a dark
      // line where none runs along the rim, colour where the stone has none. So where both find
      // a pebble that holds the LoG's chains, the dark line's outline is kept where the region
      // step's reaches far beyond it (kDarkLineShadowSigmas: 24-218 px on the hard catalogue's
      // grey card, where the region step took in the shadow) and not it beyond the region
      // step's; else the region step's (where both hold the stone, lamp-04-paper's and
      // lamp-13-paper's, 6-12 px apart at most, it is a pixel nearer the truth).
      cv::Mat1b dark, region;
      if (options.edge.dark_line) {
        try {
          dark = DarkLineSilhouette(grey_f, edges, v.sigma_px, close_px, image, options.edge);
          CheckRegionHoldsTheEdges(dark, edges, e.what());
        } catch (const Error&) {
          dark.release();
        }
      }
      std::exception_ptr region_refused;
      if (options.edge.region_fallback) {
        try {
          region = RegionSilhouette(ReadImage(image, cv::IMREAD_COLOR, options.max_megapixels),
                                    e.what(),
                                    options.edge,
                                    true);
          CheckRegionHoldsTheEdges(region, edges, e.what());
        } catch (const Error&) {
          region.release();
          region_refused = std::current_exception();
        }
      }
      const double limit = kDarkLineShadowSigmas * v.sigma_px;
      if (!dark.empty() &&
          (region.empty() || (Beyond(region, dark) > limit && Beyond(dark, region) <= limit))) {
        mask = dark;
        v.segmentation = Segmentation::kLogAndDarkLine;
      } else if (!region.empty()) {
        mask = region;
        v.segmentation = Segmentation::kRegion;
      } else if (region_refused) {
        std::rethrow_exception(region_refused);
      } else {
        throw;
      }
    }
    CheckBorder(mask, image, 0);
  } catch (const Error& e) {
    Mask seen;
    seen.width = edges.cols;
    seen.height = edges.rows;
    seen.pixels.assign(edges.datastart, edges.dataend);
    for (auto& px : seen.pixels) px = px ? 1 : 0;
    throw ViewFailure(e.what(), view, image, std::move(seen));
  }

  v.mask.width = mask.cols;
  v.mask.height = mask.rows;
  v.mask.pixels.assign(mask.datastart, mask.dataend);
  v.area_px = cv::countNonZero(mask);
  v.outline_px = SmoothOutline(mask);
  OrientAndSplit(v, mask, options.samples);
  return v;
}

namespace {

std::string JoinedMessages(const std::vector<ViewFailure>& failed) {
  std::string text;
  for (const ViewFailure& f : failed)
    text += (text.empty() ? "" : "; and ") + std::string(f.what());
  return text;
}

}  // namespace

ViewsFailed::ViewsFailed(std::vector<ViewFailure> failed)
    : Error(JoinedMessages(failed)), failures(std::move(failed)) {}

PebbleContours ExtractContours(const PhotoSet& set, const ContourOptions& options) {
  options.Validate();
  PebbleContours result;
  result.id = set.id;
  std::array<double, 3> scale{1.0, 1.0, 1.0};
  if (set.mm_per_pixel) scale = *set.mm_per_pixel;
  std::vector<ViewFailure> failed;
  for (View view : kAllViews) {
    const auto k = static_cast<std::size_t>(view);
    try {
      result.views[k] = ExtractViewContour(set.image(view), view, scale[k], options);
    } catch (const ViewFailure& e) {
      failed.push_back(e);  // the other views are still tried: one run names every bad one
    }
  }
  if (failed.size() == 1) throw failed.front();
  if (failed.size() > 1) throw ViewsFailed(std::move(failed));
  auto& front = result.views[static_cast<std::size_t>(View::kFront)];
  auto& left = result.views[static_cast<std::size_t>(View::kLeft)];
  auto& top = result.views[static_cast<std::size_t>(View::kTop)];
  if (set.dimensions_mm) {
    // Measured dimensions: each view is scaled by the dimension along its chord.
    front.mm_per_pixel = set.dimensions_mm->length / front.length_px;
    top.mm_per_pixel = set.dimensions_mm->length / top.length_px;
    left.mm_per_pixel = set.dimensions_mm->width / left.length_px;
  }
  struct Pair {
    const char* dimension;
    const char* view_a;
    double a;
    const char* view_b;
    double b;
  };
  const std::array<Pair, 3> pairs = {
      Pair{"length", "front", front.length_mm(), "top", top.length_mm()},
      Pair{"width", "left", left.length_mm(), "top", top.height_mm()},
      Pair{"height", "front", front.height_mm(), "left", left.height_mm()}};
  // Every pair beyond the hard limit is reported. Each view measures two of the three
  // dimensions, so a view whose outline is wrong (too large or too small) makes both of its
  // pairs disagree: the view the failing pairs share is the suspect. With one failing pair, a
  // view the region step found is the suspect before one the LoG outline found (colour can
  // stop short of the outline or run into a shadow), else the larger (a silhouette that took
  // in a shadow or the backdrop).
  std::vector<const Pair*> failing;
  std::vector<std::string> texts;
  for (const Pair& p : pairs) {
    const double rel = Relative(p.a, p.b);
    const std::string text = fmt::format(
        "{} from the {} view {:.2f} mm, from the {} view {:.2f} mm "
        "({:.1f} % apart)",
        p.dimension,
        p.view_a,
        p.a,
        p.view_b,
        p.b,
        100.0 * rel);
    if (rel > options.fail_tolerance) {
      failing.push_back(&p);
      texts.push_back(text);
    } else if (rel > options.warn_tolerance) {
      result.warnings.push_back("the views disagree: " + text);
    }
  }
  if (!failing.empty()) {
    // A view found by a step of its own where the LoG outline did not close (colour, or the
    // rim's dark line) is the more suspect: either takes in the shadow where its cue is missing.
    const auto step_of = [&](const std::string& v) {
      return result.views[static_cast<std::size_t>(ViewFromString(v))].segmentation;
    };
    const auto by_own_step = [&](const std::string& v) {
      return step_of(v) == Segmentation::kRegion || step_of(v) == Segmentation::kLogAndDarkLine;
    };
    const auto found_by = [&](const std::string& v) {
      return step_of(v) == Segmentation::kRegion ? "found by its colour (the region step)"
                                                 : "closed along the rim's dark line";
    };
    std::string suspect, why;
    if (failing.size() == 2) {
      for (const char* a : {failing[0]->view_a, failing[0]->view_b}) {
        for (const char* b : {failing[1]->view_a, failing[1]->view_b}) {
          if (std::string_view(a) == b) suspect = a;
        }
      }
      why = "it disagrees in both the dimensions it measures";
      // Or the other two are both wrong the same way: where the shared view's outline is the
      // LoG's and the other two are the region step's, those two are the suspects.
      std::vector<std::string> others;
      for (const Pair* p : failing) others.push_back(p->view_a == suspect ? p->view_b : p->view_a);
      if (!by_own_step(suspect) && by_own_step(others[0]) && by_own_step(others[1])) {
        const bool same = step_of(others[0]) == step_of(others[1]);
        why = fmt::format("and the {} view's: {}, against the {} view's LoG outline",
                          others[1],
                          !same ? "one found by its colour (the region step), the other closed "
                                  "along the rim's dark line"
                          : step_of(others[0]) == Segmentation::kRegion
                              ? "both found by their colour (the region step)"
                              : "both closed along the rim's dark line",
                          suspect);
        suspect = others[0];
      }
    } else {
      // One pair (or all three: the worst pair decides).
      const Pair* worst = failing.front();
      for (const Pair* p : failing) {
        if (Relative(p->a, p->b) > Relative(worst->a, worst->b)) worst = p;
      }
      const bool own_a = by_own_step(worst->view_a), own_b = by_own_step(worst->view_b);
      if (own_a != own_b) {
        suspect = own_a ? worst->view_a : worst->view_b;
        why = fmt::format("{}, the other by its LoG outline", found_by(suspect));
      } else {
        suspect = worst->a > worst->b ? worst->view_a : worst->view_b;
        why = "the larger: a shadow or the backdrop taken in?";
      }
    }
    std::string joined;
    for (const std::string& t : texts) joined += (joined.empty() ? "" : "; ") + t;
    throw ViewsDisagree(
        Error::BadFile(
            set.folder.string(),
            fmt::format("the views contradict each other: {}; expected within {:.0f} %; the "
                        "suspect is the {} view's outline ({}): see its QA image; else check "
                        "the scale in pebble.toml and that each photograph shows its own view",
                        joined,
                        100.0 * options.fail_tolerance,
                        suspect,
                        why))
            .what(),
        result,
        ViewFromString(suspect));
  }
  // An outline closed across a gap is the LoG's guess along that stretch: said, with its share
  // of the outline, so that a user looks at the QA image (a new user's grey stone on grey felt
  // was closed across 207 px, a third of its length, and came out 2-5 % large, silently).
  for (const ViewContour& v : result.views) {
    if (v.bridged_gap_px <= 0.0) continue;
    result.warnings.push_back(fmt::format(
        "the {} view's LoG outline was closed across a gap of {:.0f} px ({:.0f} % of its length) "
        "where no edge was found: check its QA image",
        ToString(v.view),
        v.bridged_gap_px,
        100.0 * v.bridged_gap_px / v.length_px));
  }
  result.length_mm = 0.5 * (front.length_mm() + top.length_mm());
  result.width_mm = 0.5 * (left.length_mm() + top.height_mm());
  result.height_mm = 0.5 * (front.height_mm() + left.height_mm());
  return result;
}

}  // namespace pebbledem::vision
