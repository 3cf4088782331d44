#pragma once
// Image files in and out for the vision module (internal).

#include <filesystem>
#include <vector>

#include <opencv2/core.hpp>

#include "pebbledem/vision/contour.h"

namespace pebbledem::vision {

// Reads a PNG or JPEG whole, refuses a truncated one (a PNG without its IEND chunk, a JPEG
// without its end-of-image marker: decoders would otherwise return a silently grey bottom) and
// one whose header declares more than `max_megapixels` million pixels (before decoding it: a
// 200 KB PNG may declare 16000 x 12000), and decodes it. `flags` as cv::imdecode. Throws
// pebbledem::Error naming the file.
cv::Mat ReadImage(const std::filesystem::path& path,
                  int flags,
                  double max_megapixels = kDefaultMaxMegapixels);

// Encodes by the path's extension and writes the file atomically. Throws pebbledem::Error.
void WriteImage(const std::filesystem::path& path,
                const cv::Mat& image,
                const std::vector<int>& params = {});

}  // namespace pebbledem::vision
