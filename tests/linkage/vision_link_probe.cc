// Links pebbledem::vision and calls OpenCV: the negative control of the linkage check.
#include <cstdio>

#include <opencv2/core.hpp>

#include "pebbledem/vision/photo_set.h"

int main() {
  const cv::Mat m = cv::Mat::eye(3, 3, CV_64F);
  std::printf("%s %g\n",
              std::string(pebbledem::vision::ToString(pebbledem::vision::View::kTop)).c_str(),
              cv::sum(m)[0]);
  return 0;
}
