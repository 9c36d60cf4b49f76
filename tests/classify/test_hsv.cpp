#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "markerservo/classify/hsv.hpp"

namespace markerservo {
namespace {

// Every one of the 2^24 colours, against OpenCV's own conversion.
TEST(Hsv, AgreesWithOpenCvOnEveryColour) {
  cv::Mat bgr(4096, 4096, CV_8UC3);
  for (int i = 0; i < 1 << 24; ++i) {
    auto& p = bgr.at<cv::Vec3b>(i >> 12, i & 4095);
    p = {static_cast<std::uint8_t>(i >> 16), static_cast<std::uint8_t>(i >> 8),
         static_cast<std::uint8_t>(i)};
  }
  cv::Mat hsv;
  cv::cvtColor(bgr, hsv, cv::COLOR_BGR2HSV);
  int mismatches = 0;
  for (int i = 0; i < 1 << 24; ++i) {
    const cv::Vec3b p = bgr.at<cv::Vec3b>(i >> 12, i & 4095);
    const cv::Vec3b want = hsv.at<cv::Vec3b>(i >> 12, i & 4095);
    const Hsv8 got = bgr_to_hsv(p[0], p[1], p[2]);
    if (got.h != want[0] || got.s != want[1] || got.v != want[2]) {
      if (++mismatches <= 5) {
        ADD_FAILURE() << "bgr " << int(p[0]) << "," << int(p[1]) << "," << int(p[2]) << ": got "
                      << int(got.h) << "," << int(got.s) << "," << int(got.v) << " want "
                      << int(want[0]) << "," << int(want[1]) << "," << int(want[2]);
      }
    }
  }
  EXPECT_EQ(mismatches, 0);
}

}  // namespace
}  // namespace markerservo
