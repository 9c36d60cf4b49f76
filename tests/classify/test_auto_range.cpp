// The automatic colour range of a marker's pixels (classify/auto_range.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>

#include "markerservo/classify/auto_range.hpp"
#include "markerservo/core/error.hpp"

namespace {

using markerservo::estimate_hsv_range;
using markerservo::fraction_inside;
using markerservo::HsvRange;

/// A patch of HSV pixels: hue normal around h (on the 0..180 circle), s and v normal.
cv::Mat patch(double h, double h_sd, double s, double v, int seed, int n = 4000) {
  std::mt19937 rng(static_cast<unsigned>(seed));
  std::normal_distribution<double> dh(0, h_sd), ds(s, 15), dv(v, 20);
  cv::Mat out(1, n, CV_8UC3);
  for (int k = 0; k < n; ++k) {
    const long hue = std::lround(h + dh(rng));
    out.at<cv::Vec3b>(0, k) = {static_cast<uchar>(((hue % 180) + 180) % 180),
                               cv::saturate_cast<uchar>(ds(rng)),
                               cv::saturate_cast<uchar>(dv(rng))};
  }
  return out;
}

TEST(AutoRange, ARedPatchAcrossTheHueWrapGetsAWrappedRange) {
  for (int seed = 1; seed <= 20; ++seed) {
    const cv::Mat red = patch(178, 3, 200, 170, seed);
    const HsvRange r = estimate_hsv_range(red);
    EXPECT_TRUE(r.wraps()) << "seed " << seed << ": h [" << r.h_lo << ", " << r.h_hi << "]";
    EXPECT_GE(fraction_inside(red, r), 0.99) << "seed " << seed;
    // An orange distractor (hue 18) and a magenta one (hue 150) stay out.
    EXPECT_LT(fraction_inside(patch(18, 2, 200, 170, seed + 100), r), 0.01) << "seed " << seed;
    EXPECT_LT(fraction_inside(patch(150, 2, 200, 170, seed + 200), r), 0.01) << "seed " << seed;
  }
}

TEST(AutoRange, ABluePatchGetsAPlainRangeAroundItsHue) {
  const cv::Mat blue = patch(112, 2, 180, 150, 42);
  const HsvRange r = estimate_hsv_range(blue);
  EXPECT_FALSE(r.wraps());
  EXPECT_LE(r.h_lo, 112);
  EXPECT_GE(r.h_hi, 112);
  EXPECT_LT(r.h_hi - r.h_lo, 30);
  EXPECT_GE(fraction_inside(blue, r), 0.99);
  EXPECT_LT(fraction_inside(patch(90, 2, 180, 150, 43), r), 0.01);  // green-cyan
  // s and v: lower bounds below the patch, upper bounds open.
  EXPECT_LT(r.s_lo, 150);
  EXPECT_GT(r.s_lo, 60);
  EXPECT_EQ(r.s_hi, 255);
  EXPECT_EQ(r.v_hi, 255);
}

TEST(AutoRange, AGreySampleGetsEveryHue) {
  const cv::Mat grey(8, 8, CV_8UC3, cv::Scalar(90, 5, 40));
  const HsvRange r = estimate_hsv_range(grey);
  EXPECT_EQ(r.h_lo, 0);
  EXPECT_EQ(r.h_hi, 180);
  EXPECT_LE(r.v_lo, 40);
}

TEST(AutoRange, ABadSampleIsAnError) {
  try {
    (void)estimate_hsv_range(cv::Mat(4, 4, CV_8UC1, cv::Scalar(0)));
    FAIL() << "no error";
  } catch (const markerservo::Error& e) {
    EXPECT_STREQ(e.what(),
                 "auto range: sample = 4x4 of type 0: must be a non-empty CV_8UC3 HSV image");
  }
}

}  // namespace
