#include "image_io.h"

#include <fstream>
#include <iterator>

#include <opencv2/imgcodecs.hpp>

#include "pebbledem/core/atomic_file.h"
#include "pebbledem/core/error.h"

namespace pebbledem::vision {
namespace fs = std::filesystem;

cv::Mat ReadImage(const fs::path& path, int flags) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error::BadFile(path.string(), "cannot be opened");
  const std::vector<uchar> bytes((std::istreambuf_iterator<char>(in)),
                                 std::istreambuf_iterator<char>());
  if (bytes.size() < 16) {
    throw Error::BadFile(path.string(), "not an image: expected a PNG or JPEG file");
  }
  const bool png = bytes[0] == 0x89 && bytes[1] == 'P' && bytes[2] == 'N' && bytes[3] == 'G';
  const bool jpeg = bytes[0] == 0xFF && bytes[1] == 0xD8;
  if (png) {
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
