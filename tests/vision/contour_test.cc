// The edge stage and the contour split against analytic shapes, and every bad input of issue 3
// with its one-line message, in a batch that goes on past it.
#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "../test_support.h"
#include "pebbledem/core/error.h"
#include "pebbledem/vision/batch.h"
#include "pebbledem/vision/contour.h"
#include "pebbledem/vision/contour_read.h"
#include "pebbledem/vision/synthetic_photo.h"
#include "photo_fixtures.h"
#include "truth_mask.h"

namespace pebbledem::vision {
namespace {
namespace fs = std::filesystem;
using testing::ErrorOf;
using testing::ReadFile;
using testing::TempDir;
using testing::WriteFile;

constexpr double kPi = std::numbers::pi;

// A dark ellipse with semi-axes a, b (pixels) turned by `deg` (counter-clockwise on screen) on a
// light sheet, each pixel shaded by its exact coverage (8 x 8 samples), blurred like a lens and
// with sensor noise: the classic synthetic input of an edge detector, independent of any drawing
// library's rasteriser.
void DrawEllipse(const fs::path& path, double a, double b, double deg, cv::Point2d center) {
  cv::Mat1f image(600, 800, 210.0f);
  const double c = std::cos(deg * kPi / 180.0), s = std::sin(deg * kPi / 180.0);
  for (int y = 0; y < image.rows; ++y) {
    for (int x = 0; x < image.cols; ++x) {
      const double dx = x + 0.5 - center.x, dy = y + 0.5 - center.y;
      if (std::hypot(dx, dy) > a + 2) continue;
      int inside = 0;
      for (int k = 0; k < 64; ++k) {
        const double sx = dx + ((k % 8) + 0.5) / 8.0 - 0.5, sy = dy + ((k / 8) + 0.5) / 8.0 - 0.5;
        const double u = c * sx - s * sy, v = s * sx + c * sy;  // y down: screen CCW
        inside += (u * u) / (a * a) + (v * v) / (b * b) <= 1.0;
      }
      image(y, x) = static_cast<float>(210.0 - 140.0 * inside / 64.0);
    }
  }
  cv::GaussianBlur(image, image, cv::Size(), 0.7);
  cv::Mat1f noise(image.size());
  cv::RNG rng(7);
  rng.fill(noise, cv::RNG::NORMAL, 0, 2.0);
  image += noise;
  cv::Mat out;
  image.convertTo(out, CV_8U);
  cv::imwrite(path.string(), out);
}

TEST(EdgeStage, MeasuresARotatedEllipseToAFractionOfAPixel) {
  TempDir dir;
  const double a = 240, b = 130;
  for (double deg : {0.0, 33.0, 90.0, 141.0}) {
    SCOPED_TRACE(deg);
    DrawEllipse(dir / "e.png", a, b, deg, {400.3, 300.7});
    const ViewContour v = ExtractViewContour(dir / "e.png", View::kFront, 0.1, ContourOptions{});
    EXPECT_NEAR(v.length_px, 2 * a, 0.8);
    EXPECT_NEAR(v.height_px, 2 * b, 0.8);
    EXPECT_NEAR(v.area_px, kPi * a * b, 0.003 * kPi * a * b);
    // The axis is the ellipse's, modulo a half turn (image y points down: angles turn clockwise).
    const double turn = std::remainder(v.rotation_deg + deg, 180.0);
    EXPECT_NEAR(turn, 0.0, 0.3);
    EXPECT_NEAR(v.mm_per_unit(), 2 * a * 0.1 / 100.0, 2 * a * 0.1 / 100.0 * 0.003);
  }
}

TEST(EdgeStage, SplitsAnEllipseIntoItsUpperAndLowerHalves) {
  TempDir dir;
  const double a = 240, b = 130;
  DrawEllipse(dir / "e.png", a, b, 20.0, {400, 300});
  ContourOptions options;
  options.samples = 101;
  const ViewContour v = ExtractViewContour(dir / "e.png", View::kFront, 0.1, options);
  ASSERT_EQ(v.x.size(), 101u);
  EXPECT_EQ(v.x.front(), 0.0);
  EXPECT_EQ(v.x.back(), 100.0);
  for (std::size_t i = 0; i < v.x.size(); ++i) {
    const double u = v.x[i] / 50.0 - 1.0;  // -1 .. 1 along the axis
    const double half = 50.0 * (b / a) * std::sqrt(std::max(0.0, 1.0 - u * u));
    // 0.5 units is 1.2 pixels here; near the tips the curve is steep, so allow more there.
    const double tol = std::abs(u) < 0.9 ? 0.5 : 2.5;
    EXPECT_NEAR(v.z_upper[i], half, tol) << "x = " << v.x[i];
    EXPECT_NEAR(v.z_lower[i], -half, tol) << "x = " << v.x[i];
  }
}

// --- bad input -----------------------------------------------------------------------------

fs::path MakeSet(const TempDir& dir, const std::string& id, PhotoConditions p = SmallGreyPhoto()) {
  const fs::path folder = dir / id;
  WriteSyntheticPhotoSet(id, SmallSolid(), p, folder);
  return folder;
}

// A bad set's top view as a small JPEG: the file, its bytes and where its frame header (start
// of frame, FF C0) begins, for a test to patch.
struct JpegTop {
  fs::path file;
  std::string bytes;
  std::size_t sof = std::string::npos;
};
JpegTop BadSetJpegTop(const TempDir& dir) {
  PhotoConditions p = SmallGreyPhoto();
  p.jpeg = true;
  JpegTop top;
  top.file = MakeSet(dir, "bad", p) / "top.jpg";
  top.bytes = ReadFile(top.file);
  top.sof = top.bytes.find("\xFF\xC0");
  return top;
}

BatchSummary RunBatch(const TempDir& dir, const fs::path& photos) {
  BatchOptions options;
  options.threads = 2;
  return ProcessPhotoSets(photos, dir / "out", options);
}

// One good set beside the bad one: the batch must finish the good one and report the bad one
// with `expected` in its message, writing nothing in its place (only, where a view failed, its
// QA image under failed/).
void ExpectOneFailure(const TempDir& dir, const std::string& bad_id, const std::string& expected) {
  MakeSet(dir, "good");
  const BatchSummary s = RunBatch(dir, dir.path());
  ASSERT_EQ(s.pebbles.size(), 1u);
  EXPECT_EQ(s.pebbles[0].contours.id, "good");
  EXPECT_TRUE(fs::exists(dir / "out" / "good" / "contours.json"));
  ASSERT_EQ(s.failures.size(), 1u);
  EXPECT_NE(s.failures[0].message.find(expected), std::string::npos) << s.failures[0].message;
  EXPECT_NE(s.failures[0].message.find(bad_id), std::string::npos) << s.failures[0].message;
  EXPECT_FALSE(fs::exists(dir / "out" / bad_id));
  EXPECT_EQ(s.failures[0].message.find('\n'), std::string::npos);
}

TEST(BadInput, MissingViewIsNamed) {
  TempDir dir;
  fs::remove(MakeSet(dir, "bad") / "left.png");
  ExpectOneFailure(dir, "bad", "bad/left: missing image");
}

TEST(BadInput, TruncatedImageIsRefused) {
  TempDir dir;
  const fs::path front = MakeSet(dir, "bad") / "front.png";
  const std::string bytes = ReadFile(front);
  WriteFile(front, bytes.substr(0, bytes.size() / 2));
  ExpectOneFailure(dir, "bad", "front.png: truncated PNG");
}

TEST(BadInput, TruncatedJpegIsRefused) {
  TempDir dir;
  PhotoConditions p = SmallGreyPhoto();
  p.jpeg = true;
  const fs::path top = MakeSet(dir, "bad", p) / "top.jpg";
  const std::string bytes = ReadFile(top);
  WriteFile(top, bytes.substr(0, bytes.size() - 5000));
  ExpectOneFailure(dir, "bad", "top.jpg: truncated JPEG");
}

// A photograph whose header declares more pixels than the limit is refused before it is decoded
// (a 200 KB PNG may declare 16000 x 12000: 4.7 GB and minutes of decoding): the header's size
// is patched into a real small image, PNG (IHDR) and JPEG (start of frame), so only the header
// check can see it.
TEST(BadInput, AnImageAboveThePixelLimitIsRefusedBeforeDecoding) {
  TempDir dir;
  const fs::path front = MakeSet(dir, "bad") / "front.png";
  std::string png = ReadFile(front);
  const auto put32 = [](std::string& b, std::size_t at, std::uint32_t v) {
    for (int k = 0; k < 4; ++k) b[at + k] = static_cast<char>((v >> (24 - 8 * k)) & 0xFF);
  };
  put32(png, 16, 16000);
  put32(png, 20, 12000);
  WriteFile(front, png);
  ExpectOneFailure(dir,
                   "bad",
                   "front.png: 16000 x 12000 pixels (192.0 megapixels) is above the limit of 50 "
                   "megapixels (--max-megapixels)");
  TempDir jpeg_dir;
  JpegTop top = BadSetJpegTop(jpeg_dir);
  ASSERT_NE(top.sof, std::string::npos);
  top.bytes[top.sof + 5] = static_cast<char>(0x2E);  // height 12000 = 0x2EE0
  top.bytes[top.sof + 6] = static_cast<char>(0xE0);
  top.bytes[top.sof + 7] = static_cast<char>(0x3E);  // width 16000 = 0x3E80
  top.bytes[top.sof + 8] = static_cast<char>(0x80);
  WriteFile(top.file, top.bytes);
  ExpectOneFailure(jpeg_dir, "bad", "top.jpg: 16000 x 12000 pixels (192.0 megapixels)");
  // The limit is the user's to raise (checked: 0.01 to 1000).
  ContourOptions options;
  options.max_megapixels = 0.0;
  EXPECT_NE(ErrorOf([&] { options.Validate(); }).find("max_megapixels"), std::string::npos);
}

// The pixel limit reads the PNG's and the JPEG's own headers, so a file goes to OpenCV only with
// the whole signature of one of them and a size in its header: OpenCV picks its decoder by
// content, and a fuzzed file that began "\x89PNG" but not with the rest of the signature, with
// "DICM" at byte 128, went to the DICOM reader, which asked for 3.9 GB
// (fuzz/regressions/fuzz_photograph/, its first byte the fuzz target's). A JPEG with no frame
// header before its data gives no size and is refused too.
TEST(BadInput, AFileWithoutAPngOrJpegSignatureAndSizeNeverReachesADecoder) {
  TempDir dir;
  const std::string kept = ReadFile(fs::path(PEBBLEDEM_SOURCE_DIR) / "fuzz" / "regressions" /
                                    "fuzz_photograph" / "png-signature-half-dicom-inside.png");
  WriteFile(MakeSet(dir, "bad") / "front.png", kept.substr(1));
  ExpectOneFailure(dir, "bad", "front.png: not an image: expected a PNG or JPEG file");
  TempDir jpeg_dir;
  JpegTop top = BadSetJpegTop(jpeg_dir);
  ASSERT_NE(top.sof, std::string::npos);
  top.bytes[top.sof + 1] = static_cast<char>(0xE1);  // the frame header made an application segment
  WriteFile(top.file, top.bytes);
  ExpectOneFailure(jpeg_dir, "bad", "top.jpg: not a JPEG that can be read: no frame header");
}

TEST(BadInput, UnreadableImageIsRefused) {
  TempDir dir;
  WriteFile(MakeSet(dir, "bad") / "front.png", "this is not an image at all, just text");
  ExpectOneFailure(dir, "bad", "front.png: not an image");
}

TEST(BadInput, ImageWithNoObject) {
  TempDir dir;
  PhotoConditions p = SmallGreyPhoto();
  p.empty_front = true;
  MakeSet(dir, "bad", p);
  ExpectOneFailure(dir, "bad", "front.png: no object found");
}

TEST(BadInput, PebbleCutByTheImageBorder) {
  TempDir dir;
  PhotoConditions p = SmallGreyPhoto();
  p.rotation_deg[0] = 0.0;
  p.center_px[0] = std::array<double, 2>{60.0, 180.0};  // 38 mm = 237 px: the left end is out
  MakeSet(dir, "bad", p);
  ExpectOneFailure(dir, "bad", "front.png: the pebble is cut by the left border");
}

TEST(BadInput, TwoSeparateObjectsOfSimilarSize) {
  TempDir dir;
  PhotoConditions p = SmallGreyPhoto();
  p.mm_per_pixel = 0.25;  // small enough for two in the frame
  p.second_object_in_front = true;
  MakeSet(dir, "bad", p);
  ExpectOneFailure(dir, "bad", "front.png: two separate objects of similar size");
}

// pebble.toml's per-view scale says the left view is 30 % larger than it is: its width and
// height then contradict the top and front views beyond the hard limit.
TEST(BadInput, ViewsThatContradictEachOtherBeyondTheHardLimit) {
  TempDir dir;
  const fs::path bad = MakeSet(dir, "bad");
  WriteFile(bad / "pebble.toml", "[mm_per_pixel]\nfront = 0.16\nleft = 0.208\ntop = 0.16\n");
  ExpectOneFailure(dir, "bad", "the views contradict each other: width from the left view");
}

TEST(BadInput, ViewsThatDisagreeALittleGiveAWarning) {
  TempDir dir;
  const fs::path set = MakeSet(dir, "p");
  WriteFile(set / "pebble.toml", "[mm_per_pixel]\nfront = 0.16\nleft = 0.168\ntop = 0.16\n");
  const BatchSummary s = RunBatch(dir, set);
  ASSERT_EQ(s.pebbles.size(), 1u);
  ASSERT_FALSE(s.pebbles[0].contours.warnings.empty());
  EXPECT_NE(s.pebbles[0].contours.warnings[0].find("% apart"), std::string::npos);
}

TEST(BadInput, NonPositiveOrMissingScale) {
  TempDir dir;
  WriteFile(MakeSet(dir, "bad") / "pebble.toml", "mm_per_pixel = 0\n");
  ExpectOneFailure(dir, "bad", "pebble.toml: mm_per_pixel = 0: expected a number > 0");
  TempDir dir2;
  WriteFile(MakeSet(dir2, "bad") / "pebble.toml", "id = \"bad\"\n");
  ExpectOneFailure(dir2, "bad", "pebble.toml: give exactly one of mm_per_pixel");
}

// A set that fails writes what the edge stage saw (the photograph, the edge chains, the reason)
// and the message names that image; a later success removes it.
TEST(Batch, AFailedViewWritesItsQaImageAndTheMessageNamesIt) {
  TempDir dir;
  PhotoConditions p = SmallGreyPhoto();
  p.empty_front = true;
  const fs::path set = MakeSet(dir, "bad", p);
  const BatchSummary s = RunBatch(dir, set);
  ASSERT_EQ(s.failures.size(), 1u);
  const fs::path qa = dir / "out" / "failed" / "bad" / "front_failed_qa.png";
  EXPECT_NE(s.failures[0].message.find("front.png: no object found"), std::string::npos);
  EXPECT_NE(s.failures[0].message.find("(QA image: " + qa.string() + ")"), std::string::npos)
      << s.failures[0].message;
  const cv::Mat image = cv::imread(qa.string());
  const cv::Mat photo = cv::imread((set / "front.png").string());
  ASSERT_FALSE(image.empty());
  EXPECT_EQ(image.size(), photo.size());
  // The reason is written on a white band at the top: the photograph is changed there.
  EXPECT_GT(cv::norm(image(cv::Rect(0, 0, image.cols, 20)), photo(cv::Rect(0, 0, image.cols, 20))),
            1000.0);
  // The same set with its pebble back: processed, and the stale failure's images gone.
  WriteSyntheticPhotoSet("bad", SmallSolid(), SmallGreyPhoto(), set);
  ASSERT_EQ(RunBatch(dir, set).pebbles.size(), 1u);
  EXPECT_FALSE(fs::exists(dir / "out" / "failed" / "bad"));
}

// Views that contradict each other: the suspect is the view that measures the dimension larger
// (a silhouette that took in a shadow), named in the message, and the three views' QA images
// are written as found.
// Two bad views in one set: one run names both, and draws both (a new user had to run again
// for each view in turn).
TEST(Batch, EveryFailedViewIsNamedAndDrawnInOneRun) {
  TempDir dir;
  PhotoConditions p = SmallGreyPhoto();
  p.rotation_deg[0] = 0.0;
  p.center_px[0] = std::array<double, 2>{60.0, 180.0};  // the left end out of the frame
  p.rotation_deg[2] = 0.0;
  p.center_px[2] = std::array<double, 2>{60.0, 180.0};
  const fs::path set = MakeSet(dir, "bad", p);
  const BatchSummary s = RunBatch(dir, set);
  ASSERT_EQ(s.failures.size(), 1u);
  const std::string& m = s.failures[0].message;
  EXPECT_NE(m.find("front.png: the pebble is cut by the left border"), std::string::npos) << m;
  EXPECT_NE(m.find("; and "), std::string::npos) << m;
  EXPECT_NE(m.find("top.png: the pebble is cut by the left border"), std::string::npos) << m;
  const fs::path folder = dir / "out" / "failed" / "bad";
  EXPECT_NE(m.find("(QA images: " + (folder / "front_failed_qa.png").string() + ", " +
                   (folder / "top_failed_qa.png").string() + ")"),
            std::string::npos)
      << m;
  EXPECT_TRUE(fs::exists(folder / "front_failed_qa.png"));
  EXPECT_TRUE(fs::exists(folder / "top_failed_qa.png"));
  EXPECT_FALSE(fs::exists(folder / "left_failed_qa.png"));
}

TEST(Batch, ContradictingViewsNameTheSuspectViewAndShowIt) {
  TempDir dir;
  const fs::path bad = MakeSet(dir, "bad");
  WriteFile(bad / "pebble.toml", "[mm_per_pixel]\nfront = 0.16\nleft = 0.208\ntop = 0.16\n");
  const BatchSummary s = RunBatch(dir, bad);
  ASSERT_EQ(s.failures.size(), 1u);
  EXPECT_NE(s.failures[0].message.find("the suspect is the left view's outline"), std::string::npos)
      << s.failures[0].message;
  const fs::path folder = dir / "out" / "failed" / "bad";
  EXPECT_NE(s.failures[0].message.find((folder / "left_qa.png").string()), std::string::npos);
  for (const char* view : {"front", "left", "top"}) {
    EXPECT_TRUE(fs::exists(folder / fmt::format("{}_qa.png", view))) << view;
  }
}

TEST(Batch, AFailedRerunKeepsTheEarlierResult) {
  TempDir dir;
  const fs::path set = MakeSet(dir, "p");
  ASSERT_EQ(RunBatch(dir, set).pebbles.size(), 1u);
  const std::string before = ReadFile(dir / "out" / "p" / "contours.json");
  WriteFile(set / "front.png", "garbage");
  const BatchSummary s = RunBatch(dir, set);
  EXPECT_EQ(s.failures.size(), 1u);
  EXPECT_EQ(ReadFile(dir / "out" / "p" / "contours.json"), before);
  EXPECT_EQ(testing::ListDir(dir / "out"), std::vector<std::string>{"p"});
}

TEST(Batch, WritesCurvesMasksAndQaImagesPerView) {
  TempDir dir;
  const BatchSummary s = RunBatch(dir, MakeSet(dir, "p"));
  ASSERT_EQ(s.pebbles.size(), 1u);
  const fs::path out = dir / "out" / "p";
  for (const char* view : {"front", "left", "top"}) {
    const std::string csv = ReadFile(out / fmt::format("{}_curves.csv", view));
    EXPECT_EQ(csv.rfind("x_units,z_upper_units,z_lower_units,x_mm,z_upper_mm,z_lower_mm\n", 0), 0u);
    EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 202);  // header + 201 samples
    const cv::Mat qa = cv::imread((out / fmt::format("{}_qa.png", view)).string());
    EXPECT_EQ(qa.cols, 480);
    // Its small copy is never enlarged: a 480-pixel QA image is copied at its own size.
    const cv::Mat small = cv::imread((out / fmt::format("{}_qa_small.jpg", view)).string());
    EXPECT_EQ(small.cols, qa.cols);
    EXPECT_EQ(small.rows, qa.rows);
    const cv::Mat mask =
        cv::imread((out / fmt::format("{}_mask.png", view)).string(), cv::IMREAD_GRAYSCALE);
    EXPECT_NEAR(
        cv::countNonZero(mask), s.pebbles[0].contours.view(ViewFromString(view)).area_px, 0.5);
    // Written, and not kept in the summary (a batch would hold three full-size images a pebble).
    EXPECT_TRUE(s.pebbles[0].contours.view(ViewFromString(view)).mask.pixels.empty());
  }
}

// What the vision stage wrote reads back as it was measured (issue 23: `process` from a
// contours/ folder): the JSON's numbers exactly, the curves to the 1e-6 units they are written
// to, the outline to 1e-4 px.
TEST(ContoursRead, AWrittenPebbleReadsBackAsItWasMeasured) {
  TempDir dir;
  const BatchSummary s = RunBatch(dir, MakeSet(dir, "p"));
  ASSERT_EQ(s.pebbles.size(), 1u);
  const PebbleContours& written = s.pebbles[0].contours;
  const PebbleContours read = ReadContours(dir / "out" / "p");
  EXPECT_EQ(read.id, written.id);
  EXPECT_EQ(read.length_mm, written.length_mm);
  EXPECT_EQ(read.width_mm, written.width_mm);
  EXPECT_EQ(read.height_mm, written.height_mm);
  EXPECT_EQ(read.warnings, written.warnings);
  for (const View view : kViewNames.Values()) {
    const ViewContour& a = written.view(view);
    const ViewContour& b = read.view(view);
    EXPECT_EQ(b.view, view);
    EXPECT_EQ(b.segmentation, a.segmentation);
    EXPECT_EQ(b.mm_per_pixel, a.mm_per_pixel);
    EXPECT_NEAR(b.mm_per_unit(), a.mm_per_unit(), 1e-12 * a.mm_per_unit());
    EXPECT_EQ(b.area_px, a.area_px);
    ASSERT_EQ(b.x.size(), a.x.size());
    for (std::size_t i = 0; i < a.x.size(); ++i) {
      EXPECT_NEAR(b.x[i], a.x[i], 1e-6);
      EXPECT_NEAR(b.z_upper[i], a.z_upper[i], 1e-6);
      EXPECT_NEAR(b.z_lower[i], a.z_lower[i], 1e-6);
    }
    ASSERT_EQ(b.outline_px.size(), a.outline_px.size());
    for (std::size_t i = 0; i < a.outline_px.size(); ++i) {
      EXPECT_LE((b.outline_px[i] - a.outline_px[i]).norm(), 1e-4);
    }
  }
}

// A contours folder is untrusted input: each bad value is named with its file and field, and a
// folder with one bad pebble still gives the good one.
TEST(ContoursRead, EachBadValueIsNamedAndTheFolderGoesOn) {
  TempDir dir;
  MakeSet(dir, "a");
  MakeSet(dir, "b");
  const BatchSummary s = RunBatch(dir, dir.path());
  ASSERT_EQ(s.pebbles.size(), 2u);
  const fs::path a = dir / "out" / "a", json = a / "contours.json";
  const std::string good = ReadFile(json);
  auto expect_refused =
      [&](const std::string& from, const std::string& to, const std::string& said) {
        std::string edited = good;
        const std::size_t at = edited.find(from);
        ASSERT_NE(at, std::string::npos) << from;
        WriteFile(json, edited.replace(at, from.size(), to));
        const std::string message = ErrorOf([&] { ReadContours(a); });
        EXPECT_NE(message.find(said), std::string::npos) << message;
        WriteFile(json, good);
      };
  expect_refused("\"id\": \"a\"", "\"id\": \"../a\"", "contours.json: id = \"../a\": expected");
  expect_refused("\"mm_per_pixel\": ", "\"mm_per_pixel\": -", "views.front.mm_per_pixel = -");
  expect_refused("\"format_version\": 1", "\"format_version\": 2", "format_version: expected 1");
  expect_refused("\"segmentation\": \"", "\"segmentation\": \"x", "views.front.segmentation");
  // A new user's edits (issue 23's trial): a scale that made the builder ask for more memory
  // than there is (std::bad_alloc ended the whole batch), an id not the folder's, a scale that
  // makes the views contradict each other (the vision stage refuses them), dimensions that are
  // not the views'.
  expect_refused("\"id\": \"a\"", "\"id\": \"b\"", "id = \"b\": expected the folder's name, \"a\"");
  {
    // The top view 20 % larger: its length against the front's.
    nlohmann::json j = nlohmann::json::parse(good);
    j["views"]["top"]["mm_per_pixel"] = 1.2 * j["views"]["top"]["mm_per_pixel"].get<double>();
    j["views"]["top"].erase("mm_per_unit");
    WriteFile(json, j.dump());
    const std::string message = ErrorOf([&] { ReadContours(a); });
    EXPECT_NE(message.find("views.front, views.top = length"), std::string::npos) << message;
    EXPECT_NE(message.find("expected views within 10 % of each other"), std::string::npos)
        << message;
    j = nlohmann::json::parse(good);
    j["views"]["front"]["mm_per_pixel"] = 1e300;
    j["views"]["front"].erase("mm_per_unit");
    WriteFile(json, j.dump());
    EXPECT_NE(ErrorOf([&] { ReadContours(a); }).find("views.front.mm_per_pixel = a length of"),
              std::string::npos);
    j = nlohmann::json::parse(good);
    j["dimensions_mm"]["width"] = 2.0 * j["dimensions_mm"]["width"].get<double>();
    WriteFile(json, j.dump());
    EXPECT_NE(ErrorOf([&] { ReadContours(a); }).find("dimensions_mm.width = "), std::string::npos);
    WriteFile(json, good);
  }
  // The curves must rise in x; the outline file must be there.
  const std::string curves = ReadFile(a / "top_curves.csv");
  const std::size_t second = curves.find('\n', curves.find('\n') + 1) + 1;
  WriteFile(a / "top_curves.csv",
            curves.substr(0, second) + "0,0,0,0,0,0\n" + curves.substr(second));
  std::string message = ErrorOf([&] { ReadContours(a); });
  EXPECT_NE(message.find("top_curves.csv: x_units (line 3) = 0: expected more than"),
            std::string::npos)
      << message;
  // The mm columns are the units times the scale.
  const std::size_t line3 = curves.find('\n', second) + 1;
  const std::size_t last_comma = curves.rfind(',', curves.find('\n', line3));
  WriteFile(a / "top_curves.csv",
            curves.substr(0, last_comma + 1) + "9" + curves.substr(last_comma + 2));
  message = ErrorOf([&] { ReadContours(a); });
  EXPECT_NE(message.find("top_curves.csv: z_lower_mm (line 4) = "), std::string::npos) << message;
  WriteFile(a / "top_curves.csv", curves);
  fs::remove(a / "left_outline.csv");
  message = ErrorOf([&] { ReadContours(a); });
  EXPECT_NE(message.find("left_outline.csv: is missing"), std::string::npos) << message;
  const ContoursFolder folder = ReadContoursFolder(dir / "out");
  ASSERT_EQ(folder.pebbles.size(), 1u);
  EXPECT_EQ(folder.pebbles[0].contours.id, "b");
  ASSERT_EQ(folder.failures.size(), 1u);
  EXPECT_EQ(folder.failures[0].folder, a);
  EXPECT_TRUE(IsContoursFolder(dir / "out"));
  EXPECT_FALSE(IsContoursFolder(dir / "a"));
}

TEST(Batch, DuplicateIdsAreRefusedForTheLaterFolder) {
  TempDir dir;
  MakeSet(dir, "a");
  MakeSet(dir, "b");
  WriteFile(dir / "b" / "pebble.toml", "id = \"a\"\nmm_per_pixel = 0.16\n");
  const BatchSummary s = RunBatch(dir, dir.path());
  ASSERT_EQ(s.pebbles.size(), 1u);
  ASSERT_EQ(s.failures.size(), 1u);
  EXPECT_NE(s.failures[0].message.find("id \"a\" is already used"), std::string::npos);
}

TEST(Batch, EdgeSettingsInThePhotoSetOverrideTheBatch) {
  TempDir dir;
  const fs::path set = MakeSet(dir, "p");
  WriteFile(set / "pebble.toml", "mm_per_pixel = 0.16\n[edge]\nsigma_px = 2.5\n");
  const BatchSummary s = RunBatch(dir, set);
  ASSERT_EQ(s.pebbles.size(), 1u);
  EXPECT_EQ(s.pebbles[0].contours.view(View::kTop).sigma_px, 2.5);
  WriteFile(set / "pebble.toml", "mm_per_pixel = 0.16\n[edge]\nsigma_px = 0.1\n");
  const std::string message = ErrorOf([&] { LoadPhotoSet(set); });
  EXPECT_NE(message.find("edge.sigma_px = 0.1"), std::string::npos) << message;
}

TEST(Batch, AFolderWithoutPhotoSetsIsAnError) {
  TempDir dir;
  const std::string message = ErrorOf([&] { RunBatch(dir, dir.path()); });
  EXPECT_NE(message.find("no photo set here"), std::string::npos) << message;
}

// The region step (issue 20) on the desk-lamp catalogue's lamp-04-paper: a pale stone (albedo
// 0.6) whose shaded side is as dark as the shadow it casts on white paper, so its LoG outline
// stops there in every view. By its colour the pebble is found, against the renderer's truth.
// A rendered set's contours against the renderer's truth: every view's silhouette at IoU
// `min_iou` or more against its truth mask, and each dimension within the 1.5 %.
void ExpectMatchesTruth(const PebbleContours& c,
                        const SyntheticTruth& truth,
                        const fs::path& folder,
                        double min_iou) {
  for (View view : kAllViews) {
    SCOPED_TRACE(ToString(view));
    EXPECT_GE(
        TruthIou(c.view(view).mask, folder / "truth" / (std::string(ToString(view)) + "_mask.png")),
        min_iou);
  }
  EXPECT_NEAR(c.length_mm, truth.length_mm, 0.015 * truth.length_mm);
  EXPECT_NEAR(c.width_mm, truth.width_mm, 0.015 * truth.width_mm);
  EXPECT_NEAR(c.height_mm, truth.height_mm, 0.015 * truth.height_mm);
}

TEST(RegionStep, FindsAPaleStoneWhoseShadedSideMeetsItsShadow) {
  TempDir dir;
  const SyntheticSample s = LampCatalogue()[3];
  ASSERT_EQ(s.id, "lamp-04-paper");
  const SyntheticTruth truth = WriteSyntheticPhotoSet(s.id, s.solid, s.photo, dir / s.id);
  const PhotoSet set = LoadPhotoSet(dir / s.id);
  ContourOptions log_only;
  log_only.edge.region_fallback = false;
  log_only.edge.dark_line = false;
  const std::string message = ErrorOf([&] { ExtractContours(set, log_only); });
  EXPECT_NE(message.find("front.jpg: the pebble's outline does not close"), std::string::npos)
      << message;
  const PebbleContours c = ExtractContours(set, ContourOptions{});
  // The front view's whole shaded side meets the shadow (the LoG sees no edge along it: a gap
  // too long to bridge); the left and top views' LoG outlines close.
  EXPECT_EQ(c.view(View::kFront).segmentation, Segmentation::kRegion);
  // IoU measured 0.9850-0.9864 (the shipped samples' bound is 0.97); dimensions 0.06-0.81 %.
  ExpectMatchesTruth(c, truth, dir / s.id, 0.98);
}

// Where colour cannot tell either, the view still fails with the LoG's reason and the region
// step's: a grey photograph, and an empty colour one (the backdrop's own chromatic noise).
TEST(RegionStep, AGreyPhotographOrAnEmptyOneIsStillAClearError) {
  TempDir dir;
  SyntheticSample s = LampCatalogue()[3];
  s.photo.color = false;
  WriteSyntheticPhotoSet(s.id, s.solid, s.photo, dir / "grey");
  ContourOptions no_dark_line;  // else the rim's dark line finds it (DarkLine.*)
  no_dark_line.edge.dark_line = false;
  const std::string grey =
      ErrorOf([&] { ExtractContours(LoadPhotoSet(dir / "grey"), no_dark_line); });
  EXPECT_NE(grey.find("front.jpg: the pebble's outline does not close"), std::string::npos) << grey;
  EXPECT_NE(grey.find("the region step found no pebble by its colour either: the photograph "
                      "is grey"),
            std::string::npos)
      << grey;
  s = LampCatalogue()[3];
  s.photo.empty_front = true;
  WriteSyntheticPhotoSet(s.id, s.solid, s.photo, dir / "empty");
  const std::string empty = ErrorOf([&] { ExtractContours(LoadPhotoSet(dir / "empty"), {}); });
  EXPECT_NE(empty.find("front.jpg: no object found"), std::string::npos) << empty;
  EXPECT_NE(empty.find("found no pebble by its colour either"), std::string::npos) << empty;
}

// The rim's dark line: lamp-04-paper photographed in grey (a monochrome camera), so neither the
// LoG (the stone's shaded side has its shadow's grey) nor colour finds its front view's outline;
// but the paper right at the rim is darker than both, and the LoG's outline is closed along that
// line. Against the renderer's truth.
TEST(DarkLine, ClosesTheOutlineOfAPaleStoneAgainstItsShadowInAGreyPhotograph) {
  TempDir dir;
  SyntheticSample s = LampCatalogue()[3];
  ASSERT_EQ(s.id, "lamp-04-paper");
  s.photo.color = false;
  const SyntheticTruth truth = WriteSyntheticPhotoSet(s.id, s.solid, s.photo, dir / s.id);
  const PebbleContours c = ExtractContours(LoadPhotoSet(dir / s.id), ContourOptions{});
  EXPECT_EQ(c.view(View::kFront).segmentation, Segmentation::kLogAndDarkLine);
  EXPECT_EQ(c.view(View::kLeft).segmentation, Segmentation::kLog);
  // Measured: the front view at IoU 0.966 (the dark line's outline lies 1-2 px inside the rim),
  // the others 0.976 and 0.983; the dimensions within 1.30 %.
  ExpectMatchesTruth(c, truth, dir / s.id, 0.96);
}

// Where the views disagree, a view the LoG outline alone found is trusted over those closed along
// the rim's dark line, as over the region step's: either takes in the shadow where its own cue is
// missing. hard-04-paper's left view is the LoG's alone, its front and top views are closed along
// the dark line; with the left view's scale 15 % off, it disagrees with both, and the two dark-line
// views are named as the suspects (with the scale, as ever, the other thing to check).
TEST(DarkLine, ViewsClosedAlongTheDarkLineAreTheSuspectsAgainstALogOutline) {
  TempDir dir;
  const SyntheticSample s = HardCatalogue()[3];
  ASSERT_EQ(s.id, "hard-04-paper");
  WriteSyntheticPhotoSet(s.id, s.solid, s.photo, dir / s.id);
  const PhotoSet set = LoadPhotoSet(dir / s.id);
  const PebbleContours c = ExtractContours(set, ContourOptions{});
  ASSERT_EQ(c.view(View::kFront).segmentation, Segmentation::kLogAndDarkLine);
  ASSERT_EQ(c.view(View::kLeft).segmentation, Segmentation::kLog);
  ASSERT_EQ(c.view(View::kTop).segmentation, Segmentation::kLogAndDarkLine);
  ASSERT_TRUE(set.mm_per_pixel.has_value());
  const std::array<double, 3> mm = *set.mm_per_pixel;
  WriteFile(dir / s.id / "pebble.toml",
            fmt::format("id = \"off\"\n[mm_per_pixel]\nfront = {}\nleft = {}\ntop = {}\n",
                        mm[0],
                        1.15 * mm[1],
                        mm[2]));
  try {
    ExtractContours(LoadPhotoSet(dir / s.id), ContourOptions{});
    ADD_FAILURE() << "the views agreed";
  } catch (const ViewsDisagree& e) {
    const std::string m = e.what();
    EXPECT_EQ(e.suspect, View::kTop) << m;
    EXPECT_NE(m.find("the suspect is the top view's outline (and the front view's: both closed "
                     "along the rim's dark line, against the left view's LoG outline)"),
              std::string::npos)
        << m;
    EXPECT_NE(m.find("else check the scale in pebble.toml"), std::string::npos) << m;
  }
}

// The same scene photographed at 2.5 times the resolution (each view resampled, its scale in
// pebble.toml divided by 2.5) gives the same outline: the lens blur and penumbrae grow with the
// pixels, and so do sigma and the penumbra limit (max(3, 1.5 sigma)). With the limit fixed at
// 3 px, as it was, the sharp edge of the larger photograph reads as a penumbra and the LoG
// outline does not close.
TEST(EdgeStage, ALargerPhotographOfTheSameSceneGivesTheSameOutline) {
  TempDir dir;
  const SyntheticSample s = LampCatalogue()[0];
  const SyntheticTruth truth = WriteSyntheticPhotoSet(s.id, s.solid, s.photo, dir / "small");
  fs::create_directories(dir / "large");
  for (View view : kAllViews) {
    const std::string name = std::string(ToString(view)) + ".jpg";
    const cv::Mat small = cv::imread((dir / "small" / name).string(), cv::IMREAD_COLOR);
    cv::Mat large;
    cv::resize(small, large, cv::Size(), 2.5, 2.5, cv::INTER_CUBIC);
    cv::imwrite((dir / "large" / name).string(), large, {cv::IMWRITE_JPEG_QUALITY, 95});
  }
  const PhotoSet small_set = LoadPhotoSet(dir / "small");
  ASSERT_TRUE(small_set.mm_per_pixel.has_value());
  const auto& mm = *small_set.mm_per_pixel;
  WriteFile(dir / "large" / "pebble.toml",
            fmt::format("id = \"large\"\n[mm_per_pixel]\nfront = {}\nleft = {}\ntop = {}\n",
                        mm[0] / 2.5,
                        mm[1] / 2.5,
                        mm[2] / 2.5));
  const PhotoSet large_set = LoadPhotoSet(dir / "large");
  ContourOptions log_only;  // the LoG edge stage alone: what the limit's scaling is about
  log_only.edge.region_fallback = false;
  log_only.edge.dark_line = false;
  log_only.edge.colour_check = false;
  const PebbleContours a = ExtractContours(small_set, log_only);
  const PebbleContours b = ExtractContours(large_set, log_only);
  // Measured: within 0.3 % of each other and 0.8 % of the truth.
  EXPECT_NEAR(b.length_mm, a.length_mm, 0.01 * a.length_mm);
  EXPECT_NEAR(b.width_mm, a.width_mm, 0.01 * a.width_mm);
  EXPECT_NEAR(b.height_mm, a.height_mm, 0.01 * a.height_mm);
  EXPECT_NEAR(b.length_mm, truth.length_mm, 0.015 * truth.length_mm);
  EXPECT_NEAR(b.width_mm, truth.width_mm, 0.015 * truth.width_mm);
  EXPECT_NEAR(b.height_mm, truth.height_mm, 0.015 * truth.height_mm);
  ContourOptions fixed_limit = log_only;
  fixed_limit.edge.max_edge_blur_px = 3.0;
  const std::string message = ErrorOf([&] { ExtractContours(large_set, fixed_limit); });
  EXPECT_NE(message.find("does not close"), std::string::npos) << message;
}

// lamp-03-felt: a grey stone on grey felt. Along the top of its left view the stone's shaded rim
// has the felt's grey, and no edge is there for 76 px; round its shaded end the edge against
// the shadow is weak (5-6 times the gradient's spread, under the hysteresis's start of 10) but
// continuous. The long chain is kept and the one gap bridged along the hull, so the LoG outline
// closes; the region step, which this view used to go to, found only the lit half by colour
// (19.2 mm of 23.1) and the views contradicted each other.
TEST(EdgeStage, AGreyStonesRimLostInGreyFeltIsClosedAcrossTheGap) {
  TempDir dir;
  const SyntheticSample s = LampCatalogue()[2];
  ASSERT_EQ(s.id, "lamp-03-felt");
  const SyntheticTruth truth = WriteSyntheticPhotoSet(s.id, s.solid, s.photo, dir / s.id);
  const PebbleContours c = ExtractContours(LoadPhotoSet(dir / s.id), ContourOptions{});
  const ViewContour& left = c.view(View::kLeft);
  EXPECT_EQ(left.segmentation, Segmentation::kLog);
  EXPECT_GT(left.bridged_gap_px, 40.0);  // measured 76
  EXPECT_LT(left.bridged_gap_px, 120.0);
  // ... and said, so that the user looks at its QA image.
  ASSERT_EQ(c.warnings.size(), 1u);
  EXPECT_NE(c.warnings[0].find("the left view's LoG outline was closed across a gap of"),
            std::string::npos)
      << c.warnings[0];
  // IoU measured 0.9859-0.9956; dimensions 0.15-0.40 %.
  ExpectMatchesTruth(c, truth, dir / s.id, 0.98);
}

// An outline the LoG sees only in part is not closed by a guess: a gap longer than 15 % of the
// outline (here a third of an ellipse's rim, the stone's grey running into the sheet's) is not
// bridged, and on a grey photograph the view fails with the LoG's reason.
TEST(EdgeStage, AGapTooLongToBridgeLeavesTheOutlineOpen) {
  TempDir dir;
  cv::Mat1f image(600, 800, 170.0f);
  const double a = 240, b = 130;
  for (int y = 0; y < image.rows; ++y) {
    for (int x = 0; x < image.cols; ++x) {
      const double u = (x + 0.5 - 400.0) / a, v = (y + 0.5 - 300.0) / b;
      if (u * u + v * v > 1.0) continue;
      // The stone's grey: 70 on its left, rising to the sheet's 170 on its right third.
      image(y, x) = static_cast<float>(70.0 + 100.0 * std::clamp((u - 0.2) / 0.3, 0.0, 1.0));
    }
  }
  cv::GaussianBlur(image, image, cv::Size(), 0.7);
  cv::Mat1f noise(image.size());
  cv::RNG rng(7);
  rng.fill(noise, cv::RNG::NORMAL, 0, 2.0);
  image += noise;
  cv::Mat out;
  image.convertTo(out, CV_8U);
  cv::imwrite((dir / "e.png").string(), out);
  const std::string message =
      ErrorOf([&] { ExtractViewContour(dir / "e.png", View::kFront, 0.1, ContourOptions{}); });
  EXPECT_NE(message.find("the pebble's outline does not close"), std::string::npos) << message;
}

// A photo set made outside the project (tests/vision/data/grey-stone-grey-card: a grey stone on
// grey card whose lit side has the card's grey, true size 36 x 30 x 20 mm). Its LoG outlines
// used to stay open where the lit rim meets the card, and by colour only the lit half was found,
// leaving the chains round the rest outside, so the views failed (and before that check it was
// measured as half a pebble). The one gap in the front and top views (54-57 px) is now bridged
// along the hull, and the stone is measured whole.
TEST(EdgeStage, AGreyStoneOnGreyCardMadeOutsideTheProjectIsMeasuredWhole) {
  const fs::path set = fs::path(PEBBLEDEM_SOURCE_DIR) / "tests/vision/data/grey-stone-grey-card";
  const PebbleContours c = ExtractContours(LoadPhotoSet(set), {});
  EXPECT_GT(c.view(View::kFront).bridged_gap_px, 0.0);
  // Within 1 % of the drawing's true size (measured 0.02-0.14 %).
  EXPECT_NEAR(c.length_mm, 36.0, 0.36);
  EXPECT_NEAR(c.width_mm, 30.0, 0.30);
  EXPECT_NEAR(c.height_mm, 20.0, 0.20);
}

// A photo set made outside the project (tests/vision/data/light-stone-grey-card: a neutral stone
// a little lighter than grey card, mottled, its shadow touching it, true size 36 x 26 x 15 mm).
// In its front view a small loop closed first, where the rim at the stone's lit end meets a
// chain of its texture, while the stone's own outline was still open: the loop (7.0 x 4.5 mm)
// was taken as the pebble and the views contradicted each other. A closed outline that leaves
// more than a tenth of the long edge chains outside it is not yet the pebble's, and the closing
// goes on widening (Silhouette).
TEST(EdgeStage, ASmallLoopInsideTheStoneIsNotTakenForItsOutline) {
  const fs::path set = fs::path(PEBBLEDEM_SOURCE_DIR) / "tests/vision/data/light-stone-grey-card";
  const PebbleContours c = ExtractContours(LoadPhotoSet(set), {});
  for (View view : kAllViews) EXPECT_EQ(c.view(view).segmentation, Segmentation::kLog);
  // Within 3 % of the drawing's true size (measured 0.89, 1.18 and 2.61 %: the contact
  // darkening carries a neutral stone's LoG outline a pixel or two outwards, and no colour can
  // check it).
  EXPECT_NEAR(c.length_mm, 36.0, 0.03 * 36.0);
  EXPECT_NEAR(c.width_mm, 26.0, 0.03 * 26.0);
  EXPECT_NEAR(c.height_mm, 15.0, 0.03 * 15.0);
}

}  // namespace
}  // namespace pebbledem::vision
