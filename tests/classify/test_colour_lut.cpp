#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <string>
#include <vector>

#include "markerservo/classify/colour_lut.hpp"
#include "markerservo/config/config.hpp"
#include "support/error_of.hpp"

namespace markerservo {
namespace {

Colour colour(const std::string& name, HsvRange hsv) { return {name, {}, hsv}; }

/// What ColourLut replaces: cv::cvtColor to HSV, then cv::inRange per colour (two ranges
/// united where the hue wraps through 0, as the thesis's mask does), the first colour
/// listed winning where they overlap. Class 0 is none, i + 1 is colours[i].
cv::Mat reference_classes(const cv::Mat& bgr, const std::vector<Colour>& colours) {
  cv::Mat hsv;
  cv::cvtColor(bgr, hsv, cv::COLOR_BGR2HSV);
  cv::Mat classes(bgr.size(), CV_8U, cv::Scalar(0));
  for (std::size_t i = colours.size(); i-- > 0;) {
    const HsvRange& r = colours[i].hsv;
    cv::Mat mask;
    if (r.wraps()) {
      cv::Mat high;
      cv::inRange(hsv, cv::Scalar(r.h_lo, r.s_lo, r.v_lo), cv::Scalar(180, r.s_hi, r.v_hi), high);
      cv::inRange(hsv, cv::Scalar(0, r.s_lo, r.v_lo), cv::Scalar(r.h_hi, r.s_hi, r.v_hi), mask);
      mask |= high;
    } else {
      cv::inRange(hsv, cv::Scalar(r.h_lo, r.s_lo, r.v_lo), cv::Scalar(r.h_hi, r.s_hi, r.v_hi),
                  mask);
    }
    classes.setTo(static_cast<int>(i + 1), mask);  // listed later first: the first listed wins
  }
  return classes;
}

cv::Mat random_image(std::mt19937& rng, int rows, int cols) {
  cv::Mat bgr(rows, cols, CV_8UC3);
  for (int j = 0; j < rows; ++j) {
    for (int i = 0; i < cols; ++i) {
      const auto x = rng();
      bgr.at<cv::Vec3b>(j, i) = {static_cast<std::uint8_t>(x), static_cast<std::uint8_t>(x >> 8),
                                 static_cast<std::uint8_t>(x >> 16)};
    }
  }
  return bgr;
}

/// Pixels where classify(b, g, r) differs from the reference, reported by the first few.
int mismatches(const ColourLut& lut, const cv::Mat& bgr, const cv::Mat& want,
               const std::string& what) {
  int n = 0;
  for (int j = 0; j < bgr.rows; ++j) {
    for (int i = 0; i < bgr.cols; ++i) {
      const cv::Vec3b p = bgr.at<cv::Vec3b>(j, i);
      const int got = lut.classify(p[0], p[1], p[2]);
      const int expected = want.at<std::uint8_t>(j, i);
      if (got != expected && ++n <= 3) {
        ADD_FAILURE() << what << ": bgr " << int(p[0]) << "," << int(p[1]) << "," << int(p[2])
                      << " class " << got << ", cvtColor + inRange say " << expected;
      }
    }
  }
  return n;
}

/// Hue ranges at and across every edge of OpenCV's 0..180 hue circle, wrapping and not,
/// packed into one table: each in a saturation band of its own (so that the first listed
/// never hides another), with value bounds that vary too.
std::vector<Colour> hue_edges() {
  const std::vector<std::pair<int, int>> hues{{170, 10},   // red, wrapping through 0
                                              {179, 0},    // wraps: 179 and 0
                                              {180, 0},    // wraps: hue 0 only
                                              {180, 179},  // wraps: every hue
                                              {1, 0},      // wraps: every hue
                                              {100, 99},   // wraps: all but nothing
                                              {0, 0},     {179, 180}, {180, 180} /* no 8-bit hue */,
                                              {0, 180},   {90, 90},   {30, 150}};
  std::vector<Colour> out;
  for (std::size_t i = 0; i < hues.size(); ++i) {
    const int k = static_cast<int>(i);
    out.push_back(colour("hue" + std::to_string(i),
                         {hues[i].first, hues[i].second, 21 * k,
                          k + 1 == static_cast<int>(hues.size()) ? 255 : 21 * k + 20, 8 * (k % 4),
                          255 - 8 * (k % 3)}));
  }
  return out;
}

/// Ranges that overlap across the hue's wrap, the first listed winning where they do; then
/// an empty saturation range and one of a single saturation and value.
std::vector<Colour> overlapping() {
  return {colour("wide", {160, 20, 50, 255, 50, 255}), colour("inside", {175, 5, 0, 255, 0, 255}),
          colour("other side", {0, 40, 0, 255, 0, 255}),
          colour("empty", {0, 180, 200, 100, 0, 255}),
          colour("one point", {60, 60, 255, 255, 255, 255})};
}

/// Every hue at every saturation and eight values, drawn as an HSV image and converted to
/// BGR: the pixels where the hue's edges decide, most of them in mixed table cells.
cv::Mat hue_circle() {
  cv::Mat hsv(180, 256 * 8, CV_8UC3);
  for (int h = 0; h < 180; ++h) {
    for (int i = 0; i < hsv.cols; ++i) {
      hsv.at<cv::Vec3b>(h, i) = {static_cast<std::uint8_t>(h), static_cast<std::uint8_t>(i / 8),
                                 static_cast<std::uint8_t>(255 - 32 * (i % 8))};
    }
  }
  cv::Mat bgr;
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
  return bgr;
}

/// Exact equality with OpenCV, on random colours and along the hue circle: both the fast
/// path of a uniform table cell and the exact test of a mixed one.
void expect_equals_opencv(const std::vector<Colour>& colours) {
  const ColourLut lut(colours);
  std::mt19937 rng(42);
  std::vector<int> wins(colours.size() + 1, 0);
  for (const cv::Mat& bgr : {random_image(rng, 512, 512), hue_circle()}) {
    const cv::Mat want = reference_classes(bgr, colours);
    EXPECT_EQ(mismatches(lut, bgr, want, "image " + std::to_string(bgr.cols)), 0);
    for (std::size_t i = 0; i <= colours.size(); ++i)
      wins[i] += cv::countNonZero(want == static_cast<int>(i));
  }
  // Each colour wins somewhere (the cases do not hide one another), but for the ranges no
  // 8-bit pixel can fall in.
  for (std::size_t i = 0; i < colours.size(); ++i) {
    const HsvRange& r = colours[i].hsv;
    const bool possible = !(r.h_lo == 180 && r.h_hi == 180) && r.s_lo <= r.s_hi;
    EXPECT_EQ(wins[i + 1] > 0, possible) << colours[i].name << ": " << wins[i + 1] << " pixels";
  }
}

TEST(ColourLut, EqualsCvtColorAndInRangeAtEveryHueEdge) { expect_equals_opencv(hue_edges()); }

TEST(ColourLut, EqualsCvtColorAndInRangeWhereRangesOverlap) { expect_equals_opencv(overlapping()); }

TEST(ColourLut, EqualsCvtColorAndInRangeForTheDefaultColours) {
  expect_equals_opencv(default_config().board.colours);
}

TEST(ColourLut, ExactAgreesWithClassify) {
  std::mt19937 rng(7);
  const ColourLut lut(default_config().board.colours);
  for (int i = 0; i < 100000; ++i) {
    const auto x = rng();
    const auto b = static_cast<std::uint8_t>(x), g = static_cast<std::uint8_t>(x >> 8),
               r = static_cast<std::uint8_t>(x >> 16);
    ASSERT_EQ(lut.classify(b, g, r), lut.exact(b, g, r))
        << int(b) << "," << int(g) << "," << int(r);
  }
}

/// The majority class of the 8 x 8 x 8 block of colours (the table's cell) holding `p`,
/// ties to the lower class, from OpenCV's conversion; and whether all 512 agree.
std::pair<int, bool> cell_majority(const cv::Vec3b& p, const std::vector<Colour>& colours) {
  cv::Mat block(8, 64, CV_8UC3);
  for (int k = 0; k < 512; ++k) {
    block.at<cv::Vec3b>(k / 64, k % 64) = {static_cast<std::uint8_t>((p[0] & ~7) + (k >> 6)),
                                           static_cast<std::uint8_t>((p[1] & ~7) + ((k >> 3) & 7)),
                                           static_cast<std::uint8_t>((p[2] & ~7) + (k & 7))};
  }
  const cv::Mat cls = reference_classes(block, colours);
  std::vector<int> votes(colours.size() + 1, 0);
  for (int k = 0; k < 512; ++k) ++votes[cls.at<std::uint8_t>(k / 64, k % 64)];
  const auto most = std::max_element(votes.begin(), votes.end());
  return {static_cast<int>(most - votes.begin()), *most == 512};
}

// The grid classification takes every step-th pixel of the (clipped) region, into a class
// image of its size divided by the step, rounded up; a pixel of a uniform cell gets its
// exact class, one of a mixed cell its cell's majority.
TEST(ColourLut, GridClassifiesEveryStepthPixelByItsCellsMajority) {
  std::mt19937 rng(3);
  const std::vector<Colour> colours = overlapping();
  const ColourLut lut(colours);
  const cv::Mat bgr = random_image(rng, 61, 83);
  const cv::Mat exact = reference_classes(bgr, colours);
  int uniform = 0, mixed = 0;
  for (const auto& [roi, step] : std::vector<std::pair<cv::Rect, int>>{{{0, 0, 83, 61}, 1},
                                                                       {{5, 7, 40, 30}, 3},
                                                                       {{-10, -10, 200, 200}, 4},
                                                                       {{80, 58, 10, 10}, 2}}) {
    cv::Mat classes;
    lut.classify(bgr, roi, step, classes);
    const cv::Rect r = roi & cv::Rect(0, 0, bgr.cols, bgr.rows);
    ASSERT_EQ(classes.cols, (r.width + step - 1) / step);
    ASSERT_EQ(classes.rows, (r.height + step - 1) / step);
    for (int j = 0; j < classes.rows; ++j) {
      for (int i = 0; i < classes.cols; ++i) {
        const cv::Point px(r.x + step * i, r.y + step * j);
        const auto [majority, all] = cell_majority(bgr.at<cv::Vec3b>(px), colours);
        const int got = classes.at<std::uint8_t>(j, i);
        ASSERT_EQ(got, majority) << "pixel " << px << " step " << step;
        if (all) {
          ASSERT_EQ(got, exact.at<std::uint8_t>(px)) << "pixel " << px;
          ++uniform;
        } else {
          ++mixed;
        }
      }
    }
  }
  EXPECT_GT(uniform, 1000);
  EXPECT_GT(mixed, 100);
}

TEST(ColourLut, EmptyRegionsAndImages) {
  const ColourLut lut(default_config().board.colours);
  cv::Mat classes;
  lut.classify(cv::Mat(0, 0, CV_8UC3), {0, 0, 10, 10}, 1, classes);
  EXPECT_TRUE(classes.empty());
  lut.classify(cv::Mat(4, 4, CV_8UC3, cv::Scalar(0, 0, 0)), {10, 10, 5, 5}, 2, classes);
  EXPECT_TRUE(classes.empty());
  lut.classify(cv::Mat(1, 1, CV_8UC3, cv::Scalar(0, 0, 0)), {0, 0, 1, 1}, 3, classes);
  ASSERT_EQ(classes.size(), cv::Size(1, 1));
  EXPECT_EQ(classes.at<std::uint8_t>(0, 0), lut.class_of("black"));
}

TEST(ColourLut, ClassesNumberTheColoursFromOne) {
  const std::vector<Colour> colours = default_config().board.colours;
  const ColourLut lut(colours);
  for (std::size_t i = 0; i < colours.size(); ++i) EXPECT_EQ(lut.class_of(colours[i].name), i + 1);
  EXPECT_EQ(lut.class_of("violet"), 0);
  EXPECT_EQ(ColourLut({}).classify(0, 0, 255), 0);
}

TEST(ColourLut, AtMost127Colours) {
  const std::vector<Colour> many(128, colour("c", {}));
  EXPECT_EQ(test::error_of([&] { const ColourLut lut(many); }),
            "colours: 128 colours defined; at most 127 are allowed");
  const std::vector<Colour> enough(127, colour("c", {0, 180, 0, 255, 0, 255}));
  EXPECT_EQ(ColourLut(enough).classify(1, 2, 3), 1);
}

}  // namespace
}  // namespace markerservo
