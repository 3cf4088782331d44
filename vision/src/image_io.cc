#include "image_io.h"

#include <algorithm>
#include <fstream>
#include <iterator>
#include <optional>
#include <utility>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>

#include "pebbledem/core/atomic_file.h"
#include "pebbledem/core/error.h"

namespace pebbledem::vision {
namespace fs = std::filesystem;

namespace {

// The width and height a PNG's IHDR or a JPEG's start-of-frame declares, or nullopt where the
// header does not say (such a file is refused: its decoder would decide how much to allocate).
std::optional<std::pair<long, long>> DeclaredSize(const std::vector<uchar>& bytes) {
  const auto be16 = [&](std::size_t i) { return (long{bytes[i]} << 8) | long{bytes[i + 1]}; };
  const auto be32 = [&](std::size_t i) { return (be16(i) << 16) | be16(i + 2); };
  if (bytes.size() >= 24 && bytes[0] == 0x89 && bytes[12] == 'I' && bytes[13] == 'H' &&
      bytes[14] == 'D' && bytes[15] == 'R') {
    return std::pair{be32(16), be32(20)};
  }
  if (bytes.size() < 4 || bytes[0] != 0xFF || bytes[1] != 0xD8 || bytes[2] != 0xFF) {
    return std::nullopt;
  }
  // JPEG: walk the marker segments to the first start-of-frame (C0-CF but C4, C8, CC).
  std::size_t i = 2;
  while (i + 9 < bytes.size()) {
    if (bytes[i] != 0xFF) return std::nullopt;
    const uchar marker = bytes[i + 1];
    if (marker == 0xFF) {  // fill byte
      ++i;
      continue;
    }
    if (marker == 0x01 || (marker >= 0xD0 && marker <= 0xD8)) {  // no length
      i += 2;
      continue;
    }
    if (marker == 0xDA || marker == 0xD9) return std::nullopt;  // scan data before any frame
    if (marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC) {
      return std::pair{be16(i + 7), be16(i + 5)};  // length, precision, height, width
    }
    i += 2 + static_cast<std::size_t>(be16(i + 2));
  }
  return std::nullopt;
}

}  // namespace

cv::Mat ReadImage(const fs::path& path, int flags, double max_megapixels) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error::BadFile(path.string(), "cannot be opened");
  const std::vector<uchar> bytes((std::istreambuf_iterator<char>(in)),
                                 std::istreambuf_iterator<char>());
  if (bytes.size() < 16) {
    throw Error::BadFile(path.string(), "not an image: expected a PNG or JPEG file");
  }
  // The whole signature of each: OpenCV picks its decoder by content, so a file that begins
  // "\x89PNG" but not with the rest of the PNG signature went to another reader (a fuzzed input
  // with "DICM" at byte 128 reached the DICOM reader, which asked for 3.9 GB), past the pixel
  // limit below, which reads the PNG's and JPEG's own headers.
  static constexpr uchar kPngSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  const bool png = std::equal(kPngSignature, kPngSignature + 8, bytes.begin());
  const bool jpeg = bytes[0] == 0xFF && bytes[1] == 0xD8 && bytes[2] == 0xFF;
  if (png) {
    if (!(bytes[12] == 'I' && bytes[13] == 'H' && bytes[14] == 'D' && bytes[15] == 'R')) {
      throw Error::BadFile(path.string(), "not a PNG: its first chunk is not IHDR");
    }
    // The last chunk is IEND: length 0, type, CRC.
    const auto* tail = bytes.data() + bytes.size() - 8;
    if (!(tail[0] == 'I' && tail[1] == 'E' && tail[2] == 'N' && tail[3] == 'D')) {
      throw Error::BadFile(path.string(), "truncated PNG: the IEND chunk is missing at the end");
    }
  } else if (jpeg) {
    std::size_t end = bytes.size();
    while (end > 2 && bytes[end - 1] == 0x00) --end;  // some writers pad
    if (!(bytes[end - 2] == 0xFF && bytes[end - 1] == 0xD9)) {
      throw Error::BadFile(path.string(),
                           "truncated JPEG: the end-of-image marker (FF D9) is missing");
    }
  } else {
    throw Error::BadFile(path.string(), "not an image: expected a PNG or JPEG file");
  }
  const auto size = DeclaredSize(bytes);
  if (!size) {
    throw Error::BadFile(path.string(),
                         "not a JPEG that can be read: no frame header (start of frame) before "
                         "its image data, so its size is not known before decoding");
  }
  const double megapixels =
      1e-6 * static_cast<double>(size->first) * static_cast<double>(size->second);
  if (megapixels > max_megapixels) {
    throw Error::BadFile(
        path.string(),
        fmt::format("{} x {} pixels ({:.1f} megapixels) is above the limit of "
                    "{} megapixels (--max-megapixels): expected a photograph "
                    "scaled down to it (each megapixel costs about 45 MB of memory)",
                    size->first,
                    size->second,
                    megapixels,
                    max_megapixels));
  }
  cv::Mat image = cv::imdecode(bytes, flags);
  if (image.empty()) throw Error::BadFile(path.string(), "the image data cannot be decoded");
  return image;
}

void WriteImage(const fs::path& path, const cv::Mat& image, const std::vector<int>& params) {
  std::vector<uchar> bytes;
  if (!cv::imencode(path.extension().string(), image, bytes, params)) {
    throw Error::BadFile(path.string(), "the image could not be encoded");
  }
  WriteFileAtomically(path, [&](std::ostream& out) {
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
  });
}

}  // namespace pebbledem::vision
