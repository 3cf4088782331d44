#pragma once
// Reading back a pebble's contours as WriteContours wrote them (contours.json, the three
// <view>_curves.csv and <view>_outline.csv): what the clump builder reads, so that a library can be
// built again from a `contours/` folder without the photographs (`pebbledem process CONTOURS`).
// Plain data: no OpenCV. The masks and QA images are not read (the builder reads neither): each
// view's mask stays empty.

#include <filesystem>
#include <string>
#include <vector>

#include "pebbledem/vision/contour_types.h"

namespace pebbledem::vision {

// `folder`/contours.json and its curves and outlines. Every value is checked: a missing or
// malformed field, an id that is not a safe name or not the folder's, a scale or chord that is
// not a positive number, a pebble outside 1 to 1000 mm, views more than 10 % apart (as the
// vision stage refuses them), dimensions that are not the views', curves that do not rise in x
// or leave the chord's frame, mm columns that are not the units times the scale: pebbledem::Error
// naming the file, the field and what was expected.
PebbleContours ReadContours(const std::filesystem::path& folder);

struct ContoursRead {
  std::filesystem::path folder;  // the pebble's folder
  PebbleContours contours;
};
struct ContoursReadFailure {
  std::filesystem::path folder;
  std::string message;  // one line: file and reason
};
struct ContoursFolder {
  std::vector<ContoursRead> pebbles;  // in the order of the folders' names
  std::vector<ContoursReadFailure> failures;
};

// True where `folder` is a vision stage's output: it holds summary.csv, or a sub-folder with a
// contours.json.
bool IsContoursFolder(const std::filesystem::path& folder);

// Every pebble folder of a `contours/` folder (a sub-folder with contours.json; `failed/` is the
// failed sets' QA and is skipped), each read with ReadContours; one that cannot be read is a
// failure and the others go on. So is any other sub-folder (a photo set put among them), and
// each pebble summary.csv lists whose folder is missing. Throws pebbledem::Error when `folder`
// holds none.
ContoursFolder ReadContoursFolder(const std::filesystem::path& folder);

}  // namespace pebbledem::vision
