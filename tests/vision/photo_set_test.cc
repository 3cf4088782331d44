#include "pebbledem/vision/photo_set.h"

#include <gtest/gtest.h>

#include "../test_support.h"
#include "pebbledem/core/error.h"

namespace pebbledem::vision {
namespace {

using pebbledem::testing::ErrorOf;

using testing::TempDir;
using testing::WriteFile;

void MakeImages(const std::filesystem::path& folder) {
  WriteFile(folder / "front.png", "x");
  WriteFile(folder / "left.jpg", "x");
  WriteFile(folder / "top.jpeg", "x");
}

TEST(PhotoSet, OneScaleForAllViews) {
  TempDir dir;
  const auto p = dir / "pebble-07";
  MakeImages(p);
  WriteFile(p / "pebble.toml", "mm_per_pixel = 0.05\n");
  const PhotoSet s = LoadPhotoSet(p);
  EXPECT_EQ(s.id, "pebble-07");
  ASSERT_TRUE(s.mm_per_pixel.has_value());
  EXPECT_DOUBLE_EQ((*s.mm_per_pixel)[static_cast<std::size_t>(View::kTop)], 0.05);
  EXPECT_EQ(s.image(View::kLeft).filename(), "left.jpg");
  EXPECT_FALSE(s.dimensions_mm.has_value());
}

TEST(PhotoSet, ScalePerViewAndId) {
  TempDir dir;
  MakeImages(dir.path());
  WriteFile(dir / "pebble.toml",
            "id = \"p1\"\n[mm_per_pixel]\nfront = 0.04\nleft = 0.05\ntop = 0.06\n");
  const PhotoSet s = LoadPhotoSet(dir.path());
  EXPECT_EQ(s.id, "p1");
  EXPECT_DOUBLE_EQ((*s.mm_per_pixel)[static_cast<std::size_t>(View::kLeft)], 0.05);
}

TEST(PhotoSet, MeasuredDimensions) {
  TempDir dir;
  MakeImages(dir.path());
  WriteFile(dir / "pebble.toml", "[dimensions]\nlength_mm = 42\nwidth_mm = 30.5\nheight_mm = 18\n");
  const PhotoSet s = LoadPhotoSet(dir.path());
  ASSERT_TRUE(s.dimensions_mm.has_value());
  EXPECT_DOUBLE_EQ(s.dimensions_mm->width, 30.5);
}

TEST(PhotoSet, BadInputIsNamed) {
  TempDir dir;
  MakeImages(dir.path());
  const auto toml = dir / "pebble.toml";
  WriteFile(toml, "mm_per_pixel = -1\n");
  EXPECT_EQ(ErrorOf([&] { LoadPhotoSet(dir.path()); }),
            toml.string() + ": mm_per_pixel = -1: expected a number > 0");
  WriteFile(toml, "[dimensions]\nlength_mm = 42\nwidth_mm = 30\n");
  EXPECT_EQ(ErrorOf([&] { LoadPhotoSet(dir.path()); }),
            toml.string() + ": dimensions.height_mm: missing: expected a number > 0");
  WriteFile(toml, "mm_per_pixel = 0.05\nmm_per_pxl = 0.05\n");
  EXPECT_EQ(
      ErrorOf([&] { LoadPhotoSet(dir.path()); }),
      toml.string() +
          ": mm_per_pxl: unknown key: did you mean mm_per_pixel? (the README lists every key)");
  WriteFile(toml, "");
  EXPECT_NE(ErrorOf([&] { LoadPhotoSet(dir.path()); }).find("give exactly one of"),
            std::string::npos);
  // The id becomes a folder and file names: one that would leave the output is refused.
  WriteFile(toml, "id = \"../evil\"\nmm_per_pixel = 0.05\n");
  EXPECT_NE(ErrorOf([&] { LoadPhotoSet(dir.path()); }).find(toml.string() + ": id = \"../evil\""),
            std::string::npos);
}

TEST(PhotoSet, MissingImageIsNamed) {
  TempDir dir;
  WriteFile(dir / "front.png", "x");
  WriteFile(dir / "top.png", "x");
  WriteFile(dir / "pebble.toml", "mm_per_pixel = 0.05\n");
  EXPECT_EQ(ErrorOf([&] { LoadPhotoSet(dir.path()); }),
            (dir / "left").string() +
                ": missing image: expected front, left and top as .png, .jpg or .jpeg");
}

TEST(PhotoSet, FindsEveryFolderWithAPebbleToml) {
  TempDir dir;
  WriteFile(dir / "b" / "pebble.toml", "");
  WriteFile(dir / "a" / "pebble.toml", "");
  WriteFile(dir / "notes" / "readme.txt", "");
  const auto sets = FindPhotoSets(dir.path());
  ASSERT_EQ(sets.size(), 2u);
  EXPECT_EQ(sets[0].filename(), "a");
  EXPECT_EQ(sets[1].filename(), "b");
}

TEST(View, NamesRoundTrip) {
  for (View v : kAllViews) EXPECT_EQ(ViewFromString(ToString(v)), v);
  EXPECT_THROW(ViewFromString("back"), Error);
}

}  // namespace
}  // namespace pebbledem::vision
