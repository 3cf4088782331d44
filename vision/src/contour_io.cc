// Writing a pebble's contours: the JSON summary, the sampled curves, the outline, the masks and the
// QA images.
#include <algorithm>
#include <cmath>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "image_io.h"
#include "pebbledem/core/atomic_file.h"
#include "pebbledem/vision/contour.h"

namespace pebbledem::vision {
namespace fs = std::filesystem;
using Eigen::Vector2d;

namespace {

std::string CurvesCsv(const ViewContour& v) {
  std::ostringstream out;
  out << "x_units,z_upper_units,z_lower_units,x_mm,z_upper_mm,z_lower_mm\n";
  const double mm = v.mm_per_unit();
  for (std::size_t i = 0; i < v.x.size(); ++i) {
    out << fmt::format("{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f}\n",
                       v.x[i],
                       v.z_upper[i],
                       v.z_lower[i],
                       v.x[i] * mm,
                       v.z_upper[i] * mm,
                       v.z_lower[i] * mm);
  }
  return out.str();
}

// The detected outer outline in image pixels, as the clump builder reads it (its silhouette).
std::string OutlineCsv(const ViewContour& v) {
  std::ostringstream out;
  out << "x_px,y_px\n";
  for (const Vector2d& p : v.outline_px) out << fmt::format("{:.4f},{:.4f}\n", p.x(), p.y());
  return out.str();
}

std::vector<cv::Point> Polyline(const ViewContour& v, const std::vector<double>& z) {
  std::vector<cv::Point> points;
  for (std::size_t i = 0; i < v.x.size(); ++i) {
    const Vector2d p = v.ImagePoint(v.x[i], z[i]);
    points.emplace_back(static_cast<int>(std::lround(p.x() * 4)),
                        static_cast<int>(std::lround(p.y() * 4)));
  }
  return points;
}

// The photograph with the outline (green), the chord (blue), the upper (red) and lower (orange)
// curves, the extreme points and the measured dimensions.
constexpr int kThumbnailWidthPx = 480;

// The line thickness and text scale of the QA images, for an image this wide.
int LineThickness(const cv::Mat& image) {
  return std::max(1, image.cols / 600);
}
double TextScale(const cv::Mat& image) {
  return std::max(0.5, image.cols / 1600.0);
}

// `lines` of text in `colour` on white bands at the image's top left, one under the other.
void WriteLines(cv::Mat& image, const std::vector<std::string>& lines, const cv::Scalar& colour) {
  const int thick = LineThickness(image);
  const double scale = TextScale(image);
  int y = 0;
  for (const std::string& text : lines) {
    int baseline = 0;
    const cv::Size size = cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, scale, thick, &baseline);
    y += size.height + baseline + 6;
    cv::rectangle(image,
                  cv::Point(4, y - size.height - baseline),
                  cv::Point(12 + size.width, y + 4),
                  cv::Scalar(255, 255, 255),
                  cv::FILLED);
    cv::putText(image,
                text,
                cv::Point(8, y - 2),
                cv::FONT_HERSHEY_SIMPLEX,
                scale,
                colour,
                thick,
                cv::LINE_AA);
  }
}

cv::Mat QaImage(const ViewContour& v) {
  cv::Mat image = ReadImage(v.image, cv::IMREAD_COLOR);
  const int thick = LineThickness(image);
  constexpr int kShift = 2;  // sub-pixel drawing: coordinates in quarter pixels
  std::vector<cv::Point> outline;
  for (const Vector2d& p : v.outline_px) {
    outline.emplace_back(static_cast<int>(std::lround(p.x() * 4)),
                         static_cast<int>(std::lround(p.y() * 4)));
  }
  cv::polylines(image, outline, true, cv::Scalar(40, 200, 40), thick, cv::LINE_AA, kShift);
  cv::polylines(
      image, Polyline(v, v.z_upper), false, cv::Scalar(40, 40, 230), thick, cv::LINE_AA, kShift);
  cv::polylines(
      image, Polyline(v, v.z_lower), false, cv::Scalar(0, 150, 255), thick, cv::LINE_AA, kShift);
  const cv::Point a(static_cast<int>(std::lround(v.chord_start_px.x() * 4)),
                    static_cast<int>(std::lround(v.chord_start_px.y() * 4)));
  const cv::Point b(static_cast<int>(std::lround(v.chord_end_px.x() * 4)),
                    static_cast<int>(std::lround(v.chord_end_px.y() * 4)));
  cv::line(image, a, b, cv::Scalar(230, 120, 20), thick, cv::LINE_AA, kShift);
  for (const cv::Point& p : {a, b}) {
    cv::circle(image, p, 4 * (3 + 2 * thick), cv::Scalar(230, 120, 20), thick, cv::LINE_AA, kShift);
  }
  std::vector<std::string> lines = {
      fmt::format("{}: length {:.2f} mm, height {:.2f} mm, area {:.1f} mm2",
                  ToString(v.view),
                  v.length_mm(),
                  v.height_mm(),
                  v.area_mm2()),
      fmt::format("chord {:.1f} px at {:.1f} deg, {:.4f} mm/px, LoG sigma {:.2f} px{}",
                  v.length_px,
                  v.rotation_deg,
                  v.mm_per_pixel,
                  v.sigma_px,
                  v.segmentation == Segmentation::kRegion ? "; outline by colour (region step)"
                  : v.segmentation == Segmentation::kLogAndColour
                      ? "; LoG outline where colour agrees"
                      : "")};
  if (v.segmentation == Segmentation::kLogAndDarkLine) {
    lines.push_back("the LoG outline closed along the rim's dark line");
  }
  if (v.bridged_gap_px > 0.0) {
    lines.push_back(fmt::format("a gap of {:.0f} px in the LoG outline bridged along its hull",
                                v.bridged_gap_px));
  }
  WriteLines(image, lines, cv::Scalar(20, 20, 20));
  return image;
}

}  // namespace

void WriteFailureQa(const ViewFailure& failure, const fs::path& file) {
  cv::Mat image = ReadImage(failure.image, cv::IMREAD_COLOR);
  const Mask& e = failure.edges;
  // The reason, wrapped to the image's width, on white bands at the top.
  const int thick = LineThickness(image);
  if (e.width == image.cols && e.height == image.rows) {
    // The chains as wide as the QA image's lines, so that they show at a glance.
    const cv::Mat chains(e.height, e.width, CV_8U, const_cast<std::uint8_t*>(e.pixels.data()));
    cv::Mat wide;
    cv::dilate(
        chains,
        wide,
        cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * thick - 1, 2 * thick - 1)));
    image.setTo(cv::Scalar(30, 30, 235), wide);
  }
  const double scale = TextScale(image);
  std::vector<std::string> lines{
      fmt::format("{} view FAILED; edge chains found in red:", ToString(failure.view))};
  std::string reason = failure.what();
  const std::string file_prefix = failure.image.string() + ": ";
  if (reason.rfind(file_prefix, 0) == 0) reason = reason.substr(file_prefix.size());
  std::istringstream words(reason);
  std::string word, line;
  while (words >> word) {
    const std::string next = line.empty() ? word : line + " " + word;
    int baseline = 0;
    if (cv::getTextSize(next, cv::FONT_HERSHEY_SIMPLEX, scale, thick, &baseline).width >
            image.cols - 24 &&
        !line.empty()) {
      lines.push_back(line);
      line = word;
    } else {
      line = next;
    }
  }
  if (!line.empty()) lines.push_back(line);
  WriteLines(image, lines, cv::Scalar(20, 20, 160));
  fs::create_directories(file.parent_path());
  WriteImage(file, image);
}

void WriteContours(const PebbleContours& contours, const fs::path& folder) {
  fs::create_directories(folder);
  nlohmann::ordered_json j;
  j["format_version"] = 1;
  j["id"] = contours.id;
  j["dimensions_mm"] = {
      {"length", contours.length_mm}, {"width", contours.width_mm}, {"height", contours.height_mm}};
  j["warnings"] = contours.warnings;
  for (const ViewContour& v : contours.views) {
    const std::string name(ToString(v.view));
    const cv::Mat mask(
        v.mask.height, v.mask.width, CV_8U, const_cast<std::uint8_t*>(v.mask.pixels.data()));
    WriteImage(folder / (name + "_mask.png"), mask * 255, {cv::IMWRITE_PNG_BILEVEL, 1});
    WriteTextAtomically(folder / (name + "_curves.csv"), CurvesCsv(v));
    WriteTextAtomically(folder / (name + "_outline.csv"), OutlineCsv(v));
    const cv::Mat qa = QaImage(v);
    WriteImage(folder / (name + "_qa.png"), qa);
    // A small copy for pages that show many pebbles (the report): 480 px wide, JPEG.
    cv::Mat small;
    const double shrink = std::min(1.0, kThumbnailWidthPx / static_cast<double>(qa.cols));
    cv::resize(qa, small, cv::Size(), shrink, shrink, cv::INTER_AREA);
    WriteImage(folder / (name + "_qa_small.jpg"), small, {cv::IMWRITE_JPEG_QUALITY, 85});
    j["views"][name] = {
        {"image", fs::absolute(v.image).lexically_normal().string()},
        {"mm_per_pixel", v.mm_per_pixel},
        {"mm_per_unit", v.mm_per_unit()},
        {"length_mm", v.length_mm()},
        {"height_mm", v.height_mm()},
        {"silhouette_area_mm2", v.area_mm2()},
        {"length_px", v.length_px},
        {"height_px", v.height_px},
        {"silhouette_area_px", v.area_px},
        {"rotation_deg", v.rotation_deg},
        {"chord_px",
         {{v.chord_start_px.x(), v.chord_start_px.y()}, {v.chord_end_px.x(), v.chord_end_px.y()}}},
        {"segmentation", ToString(v.segmentation)},
        {"colour_agreement",
         v.colour_agreement >= 0.0 ? nlohmann::json(v.colour_agreement) : nlohmann::json()},
        {"bridged_gap_px", v.bridged_gap_px},
        {"sigma_px", v.sigma_px},
        {"log_noise_spread", v.noise_spread},
        {"curves", name + "_curves.csv"},
        {"outline", name + "_outline.csv"},
        {"mask", name + "_mask.png"},
        {"qa_image", name + "_qa.png"},
        {"qa_thumbnail", name + "_qa_small.jpg"}};
  }
  // Last, so a folder with contours.json is a complete one.
  WriteTextAtomically(folder / "contours.json", j.dump(2) + "\n");
}

}  // namespace pebbledem::vision
