#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "markerservo/blobs/blob.hpp"
#include "markerservo/classify/colour_lut.hpp"
#include "markerservo/config/config.hpp"
#include "markerservo/markers/marker_finder.hpp"

namespace markerservo {
namespace {

// The default board's prints, as OpenCV's B, G, R.
const cv::Scalar kPlate(240, 245, 245);  // #f5f5f0
const cv::Scalar kBlack(22, 22, 22);     // #161616
const cv::Scalar kRed(42, 42, 212);      // #d42a2a, marker A's inner colour
const cv::Scalar kGreen(74, 160, 35);    // #23a04a, marker B's
const cv::Scalar kBlue(230, 99, 36);     // #2463e6, marker D's

/// The detector's chain below the board model, on a whole frame: classify every pixel,
/// find the blobs of the inner colours, then the markers among them.
class Finder {
 public:
  Finder() : Finder(default_config().board, default_config().board.colours) {}
  Finder(const BoardModel& board, const std::vector<Colour>& colours)
      : lut_(colours), finder_(board, lut_) {}

  [[nodiscard]] std::vector<MarkerCandidate> find(
      const cv::Mat& bgr, std::uint8_t wanted = 0x0f,
      const Eigen::Vector2d& motion = Eigen::Vector2d::Zero(), int step = 1) const {
    cv::Mat classes;
    lut_.classify(bgr, {0, 0, bgr.cols, bgr.rows}, step, classes);
    return finder_.find(bgr, find_blobs(classes, {0, 0}, step, finder_.inner_classes()), wanted,
                        motion);
  }
  [[nodiscard]] const MarkerFinder& finder() const { return finder_; }

 private:
  ColourLut lut_;
  MarkerFinder finder_;
};

/// An axis-aligned marker of the default board's proportions (outer side twice the inner):
/// inner square of `side` pixels whose top-left pixel is `tl`.
void draw_marker(cv::Mat& img, cv::Point tl, int side, const cv::Scalar& inner = kRed,
                 const cv::Scalar& outer = kBlack) {
  const int ring = side / 2;
  cv::rectangle(img, cv::Rect(tl.x - ring, tl.y - ring, side + 2 * ring, side + 2 * ring), outer,
                cv::FILLED);
  cv::rectangle(img, cv::Rect(tl.x, tl.y, side, side), inner, cv::FILLED);
}

cv::Mat plate(int rows = 120, int cols = 160) { return {rows, cols, CV_8UC3, kPlate}; }

/// Linear light [0, 1] (CV_32FC3) as 8-bit sRGB.
cv::Mat encoded_srgb(const cv::Mat& linear) {
  cv::Mat out(linear.size(), CV_8UC3);
  linear.forEach<cv::Vec3f>([&](const cv::Vec3f& p, const int* pos) {
    cv::Vec3b& o = out.at<cv::Vec3b>(pos[0], pos[1]);
    for (int c = 0; c < 3; ++c) {
      const float v = std::clamp(p[c], 0.0f, 1.0f);
      const float s = v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1 / 2.4f) - 0.055f;
      o[c] = static_cast<std::uint8_t>(std::lround(255 * s));
    }
  });
  return out;
}

/// 8-bit sRGB as linear light [0, 1] (CV_32FC3).
cv::Mat decoded_linear(const cv::Mat& srgb) {
  const std::array<float, 256>& to_linear = srgb_to_linear_table();
  cv::Mat linear(srgb.size(), CV_32FC3);
  srgb.forEach<cv::Vec3b>([&](const cv::Vec3b& p, const int* pos) {
    linear.at<cv::Vec3f>(pos[0], pos[1]) = {to_linear[p[0]], to_linear[p[1]], to_linear[p[2]]};
  });
  return linear;
}

/// A marker rotated by `angle` [rad] with its inner square's centre at `centre` [px] and
/// side `side` [px], drawn 8 times finer and averaged down in linear light, as a lens
/// would: edge pixels hold the mix of the colours in proportion to their areas.
cv::Mat subpixel_marker(const Eigen::Vector2d& centre, double side, double angle,
                        cv::Size size = {96, 80}) {
  constexpr int kUp = 8;
  cv::Mat big(size.height * kUp, size.width * kUp, CV_8UC3, kPlate);
  const Eigen::Matrix2d R_square_image = Eigen::Rotation2Dd(-angle).toRotationMatrix();
  big.forEach<cv::Vec3b>([&](cv::Vec3b& p, const int* pos) {
    // Pixel i's centre is at i; the fine pixel I of it covers [I, I + 1) / 8 - 0.5.
    const Eigen::Vector2d uv((pos[1] + 0.5) / kUp - 0.5, (pos[0] + 0.5) / kUp - 0.5);
    const Eigen::Vector2d q = R_square_image * (uv - centre);
    const double reach = q.cwiseAbs().maxCoeff();
    if (reach <= 0.5 * side) {
      p = {static_cast<std::uint8_t>(kRed[0]), static_cast<std::uint8_t>(kRed[1]),
           static_cast<std::uint8_t>(kRed[2])};
    } else if (reach <= side) {
      p = {static_cast<std::uint8_t>(kBlack[0]), static_cast<std::uint8_t>(kBlack[1]),
           static_cast<std::uint8_t>(kBlack[2])};
    }
  });
  cv::Mat small;
  cv::resize(decoded_linear(big), small, size, 0, 0, cv::INTER_AREA);
  return encoded_srgb(small);
}

/// `img` smeared along `along` over `length` px, as a shutter open while the image moves,
/// in linear light.
cv::Mat motion_blurred(const cv::Mat& img, const Eigen::Vector2d& along, int length) {
  const cv::Mat linear = decoded_linear(img);
  const int k = length + 1;
  cv::Mat kernel = cv::Mat::zeros(k, k, CV_32F);
  const Eigen::Vector2d d = along.normalized();
  for (int i = 0; i <= 4 * length; ++i) {
    const Eigen::Vector2d p =
        0.5 * (k - 1) * Eigen::Vector2d::Ones() + (i / 4.0 - 0.5 * length) * d;
    kernel.at<float>(static_cast<int>(std::lround(p.y())), static_cast<int>(std::lround(p.x()))) +=
        1.0f;
  }
  kernel /= cv::sum(kernel)[0];
  cv::Mat smeared;
  cv::filter2D(linear, smeared, -1, kernel, {-1, -1}, 0, cv::BORDER_REPLICATE);
  return encoded_srgb(smeared);
}

// A green marker (inner side 14 px) smeared 12 px along a diagonal, as the evening's
// shutter smears a violent shake: green mixes over most of its black ring. Without the
// motion its ring fails; told how the square moved (as tracking knows), the finder judges
// the ring by its sides across the motion and its band of mixes, and measures the centre.
// A green square with no ring, smeared alike, is still no marker.
TEST(MarkerFinder, AMotionBlurredMarkerWhenTheMotionIsKnown) {
  const Eigen::Vector2d along(1.0, 1.0);
  cv::Mat img = plate();
  draw_marker(img, {73, 53}, 14, kGreen);
  const cv::Mat smeared = motion_blurred(img, along, 12);
  const Finder f;
  EXPECT_TRUE(f.find(smeared).empty());
  const std::vector<MarkerCandidate> c = f.find(smeared, 0x0f, 10.0 * along);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].markers, 0x02);  // B
  EXPECT_LT((c[0].uv - Eigen::Vector2d(79.5, 59.5)).norm(), 0.5);
  cv::Mat bare = plate();
  cv::rectangle(bare, cv::Rect(73, 53, 14, 14), kGreen, cv::FILLED);
  EXPECT_TRUE(f.find(motion_blurred(bare, along, 12), 0x0f, 10.0 * along).empty());
}

/// A marker seen at `tilt` [rad] about the image's u axis, as a camera far from it sees it:
/// its squares foreshortened along v by cos(tilt), the inner square `side` px wide centred at
/// `centre`, the outer square twice as wide, at the top left corner of a plate that ends
/// `margin` px (before the foreshortening) beyond its left and top sides and reaches the
/// image's edge on the right and at the bottom, on `background`; the plate is `plate_colour`.
/// Drawn 8 times finer,
/// averaged down and blurred in linear light as a lens would (sigma 0.6 px), then through a
/// JPEG round trip at quality 80, whose halved chroma spreads each colour over a thin ring.
cv::Mat tilted_marker(const Eigen::Vector2d& centre, double side, double tilt,
                      const cv::Scalar& inner, double margin, const cv::Scalar& background,
                      const cv::Scalar& plate_colour = kPlate, cv::Size size = {96, 64}) {
  constexpr int kUp = 8;
  const double squash = std::cos(tilt);
  cv::Mat big(size.height * kUp, size.width * kUp, CV_8UC3, background);
  const auto bgr = [](const cv::Scalar& c) {
    return cv::Vec3b(static_cast<std::uint8_t>(c[0]), static_cast<std::uint8_t>(c[1]),
                     static_cast<std::uint8_t>(c[2]));
  };
  big.forEach<cv::Vec3b>([&](cv::Vec3b& p, const int* pos) {
    const Eigen::Vector2d uv((pos[1] + 0.5) / kUp - 0.5, (pos[0] + 0.5) / kUp - 0.5);
    const Eigen::Vector2d q((uv.x() - centre.x()), (uv.y() - centre.y()) / squash);
    const double reach = q.cwiseAbs().maxCoeff();
    if (reach <= 0.5 * side) {
      p = bgr(inner);
    } else if (reach <= side) {
      p = bgr(kBlack);
    } else if (q.x() >= -(side + margin) && q.y() >= -(side + margin)) {
      p = bgr(plate_colour);
    }
  });
  cv::Mat small;
  cv::resize(decoded_linear(big), small, size, 0, 0, cv::INTER_AREA);
  cv::GaussianBlur(small, small, {0, 0}, 0.6);
  std::vector<std::uint8_t> jpeg;
  cv::imencode(".jpg", encoded_srgb(small), jpeg, {cv::IMWRITE_JPEG_QUALITY, 80});
  return cv::imdecode(jpeg, cv::IMREAD_COLOR);
}

// A marker at 75 degrees of tilt, found on the full-frame search's grid of every second
// pixel: its green square 24 px wide and 6 px high, its black ring 12 px wide beside it and
// 3 px across the tilt, where the lens and JPEG's halved chroma leave it a band of dark
// green. Its shape is stretched as a blurred one is, but its ring is whole: judged across
// the tilt only, where its samples miss the thin ring, it failed. Its centre within 0.3 px
// (JPEG's chroma blocks move it by 0.23 to 0.26 px across the tilt; 0.01 without JPEG); and
// the same with the plate ending 3 px (2.5 mm) beyond the outer square on the
// left and at the top, as at a board's corner. Without a ring, or on a wall of the outer
// colour, it is no marker.
TEST(MarkerFinder, AMarkerAt75DegreesOfTilt) {
  const Finder f;
  const Eigen::Vector2d centre(47.3, 31.6);
  const double tilt = 75.0 * std::numbers::pi / 180.0;
  const cv::Scalar kRoom(120, 110, 100);  // a grey-blue wall
  for (const double margin : {12.0, 3.0}) {
    const std::vector<MarkerCandidate> c =
        f.find(tilted_marker(centre, 24, tilt, kGreen, margin, kRoom), 0x0f, {0, 0}, 2);
    ASSERT_EQ(c.size(), 1u) << "margin " << margin;
    EXPECT_EQ(c[0].markers, 0x02);
    EXPECT_LT((c[0].uv - centre).norm(), 0.3) << "margin " << margin;
  }
  cv::Mat bare(64, 96, CV_8UC3, kPlate);
  cv::rectangle(bare, cv::Rect(35, 29, 24, 6), kGreen, cv::FILLED);
  EXPECT_TRUE(f.find(bare, 0x0f, {0, 0}, 2).empty());
  EXPECT_TRUE(
      f.find(tilted_marker(centre, 24, tilt, kGreen, 3, kBlack, kBlack), 0x0f, {0, 0}, 2).empty());
}

// A hard-edged square's centre is the mean of its pixels' centres, to rounding; its outer
// side is twice the inner one's; its ring is all of the outer colour; red is marker A.
TEST(MarkerFinder, CentreAndSizeOfADrawnMarker) {
  const Finder f;
  for (const int side : {6, 7, 10, 15, 24}) {
    cv::Mat img = plate();
    draw_marker(img, {50, 40}, side);
    const std::vector<MarkerCandidate> c = f.find(img);
    ASSERT_EQ(c.size(), 1u) << side;
    const double mid = (side - 1) / 2.0;
    EXPECT_NEAR(c[0].uv.x(), 50 + mid, 1e-3) << side;
    EXPECT_NEAR(c[0].uv.y(), 40 + mid, 1e-3) << side;
    EXPECT_NEAR(c[0].size_px, 2.0 * side, 1e-3) << side;
    EXPECT_EQ(c[0].markers, 0x01) << side;
    EXPECT_EQ(c[0].ring, 1.0) << side;
    // The shape maps the unit square onto the inner square: S S^T = side^2 I.
    EXPECT_NEAR(
        (c[0].shape * c[0].shape.transpose() - side * side * Eigen::Matrix2d::Identity()).norm(),
        0.0, 0.02 * side * side)
        << side;
  }
}

// Squares at sub-pixel places and turns, with the mixed edge pixels a lens makes: the
// centre to a fiftieth of a pixel (measured: 0.006 at most), the size to 1 %.
TEST(MarkerFinder, SubPixelCentres) {
  const Finder f;
  double worst = 0;
  for (int i = 0; i < 12; ++i) {
    const Eigen::Vector2d centre(45.0 + 0.137 * i, 38.0 + 0.291 * i);
    const double side = 5.0 + 1.6 * i, angle = 0.13 * i;
    const std::vector<MarkerCandidate> c = f.find(subpixel_marker(centre, side, angle));
    ASSERT_EQ(c.size(), 1u) << "case " << i;
    worst = std::max(worst, (c[0].uv - centre).norm());
    EXPECT_NEAR(c[0].size_px, 2.0 * side, 0.01 * side) << "case " << i;
  }
  EXPECT_LT(worst, 0.02);
}

// An elongated inner square (a square foreshortened along v) has that shape.
TEST(MarkerFinder, ShapeOfAForeshortenedMarker) {
  const Finder f;
  cv::Mat img = plate();
  cv::rectangle(img, cv::Rect(40, 40, 32, 16), kBlack, cv::FILLED);
  cv::rectangle(img, cv::Rect(48, 44, 16, 8), kRed, cv::FILLED);
  const std::vector<MarkerCandidate> c = f.find(img);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_NEAR(c[0].uv.x(), 55.5, 1e-3);
  EXPECT_NEAR(c[0].uv.y(), 47.5, 1e-3);
  const Eigen::Matrix2d S = c[0].shape * c[0].shape.transpose();
  EXPECT_NEAR(S(0, 0), 256.0, 8.0);
  EXPECT_NEAR(S(1, 1), 64.0, 4.0);
  EXPECT_NEAR(S(0, 1), 0.0, 1.0);
}

// The ring: a square of the inner colour with no ring, a ring of another colour, or half
// a ring is no marker.
TEST(MarkerFinder, NeedsARingOfTheOuterColour) {
  const Finder f;
  cv::Mat bare = plate();
  cv::rectangle(bare, cv::Rect(50, 40, 12, 12), kRed, cv::FILLED);
  EXPECT_TRUE(f.find(bare).empty());

  cv::Mat blue_ring = plate();
  draw_marker(blue_ring, {50, 40}, 12, kRed, kBlue);
  EXPECT_TRUE(f.find(blue_ring).empty());

  cv::Mat half = plate();  // the ring's left half only
  cv::rectangle(half, cv::Rect(44, 34, 12, 24), kBlack, cv::FILLED);
  cv::rectangle(half, cv::Rect(50, 40, 12, 12), kRed, cv::FILLED);
  EXPECT_TRUE(f.find(half).empty());

  cv::Mat whole = plate();
  draw_marker(whole, {50, 40}, 12);
  EXPECT_EQ(f.find(whole).size(), 1u);
}

// The plate: a marker on a wall of the outer colour has no plate around it.
TEST(MarkerFinder, NeedsThePlateAroundTheOuterSquare) {
  const Finder f;
  cv::Mat wall(120, 160, CV_8UC3, kBlack);
  draw_marker(wall, {50, 40}, 12);
  EXPECT_TRUE(f.find(wall).empty());
  // On a plate that ends at the outer square's corners it is a marker.
  cv::Mat img = wall.clone();
  cv::rectangle(img, cv::Rect(30, 20, 52, 52), kPlate, cv::FILLED);
  draw_marker(img, {50, 40}, 12);
  EXPECT_EQ(f.find(img).size(), 1u);
}

// The smallest inner square measured is kMinInnerPx wide: 2 x 2 pixels in a ring of one
// is a marker; three pixels of it (an L) or one are too few.
TEST(MarkerFinder, TooSmallABlobIsNoMarker) {
  const Finder f;
  cv::Mat img = plate();
  draw_marker(img, {50, 40}, 2);
  const std::vector<MarkerCandidate> c = f.find(img);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_NEAR((c[0].uv - Eigen::Vector2d(50.5, 40.5)).norm(), 0.0, 1e-3);
  img.at<cv::Vec3b>(41, 51) = {22, 22, 22};
  EXPECT_TRUE(f.find(img).empty());
  img.at<cv::Vec3b>(41, 50) = {22, 22, 22};
  img.at<cv::Vec3b>(40, 51) = {22, 22, 22};
  EXPECT_TRUE(f.find(img).empty());
}

// A square whose inner square ends a pixel before the image's edge is measured, its ring cut
// by the edge; one that reaches the edge, or goes beyond it, is cut: no centre.
TEST(MarkerFinder, AtTheImageBorder) {
  const Finder f;
  for (const int edge : {0, 1, 2, 3}) {  // left, top, right, bottom
    for (const int gap : {1, 0, -3}) {   // pixels between the inner square and the edge
      cv::Mat img = plate(100, 100);
      const int side = 12;
      const int lo = gap, hi = 100 - gap - side;
      const cv::Point tl = edge == 0   ? cv::Point(lo, 44)
                           : edge == 1 ? cv::Point(44, lo)
                           : edge == 2 ? cv::Point(hi, 44)
                                       : cv::Point(44, hi);
      draw_marker(img, tl, side);
      const std::vector<MarkerCandidate> c = f.find(img);
      if (gap > 0) {
        ASSERT_EQ(c.size(), 1u) << "edge " << edge << " gap " << gap;
        EXPECT_NEAR((c[0].uv - Eigen::Vector2d(tl.x + 5.5, tl.y + 5.5)).norm(), 0.0, 1e-3)
            << "edge " << edge << " gap " << gap;
      } else {
        EXPECT_TRUE(c.empty()) << "edge " << edge << " gap " << gap;
      }
    }
  }
}

// Only the markers asked for, and the colours say which: red is A, green is B.
TEST(MarkerFinder, WantedMarkersOnly) {
  const Finder f;
  cv::Mat img = plate();
  draw_marker(img, {20, 20}, 12, kRed);
  draw_marker(img, {100, 60}, 12, kGreen);
  std::vector<MarkerCandidate> c = f.find(img);
  ASSERT_EQ(c.size(), 2u);
  std::sort(c.begin(), c.end(), [](const auto& a, const auto& b) { return a.markers < b.markers; });
  EXPECT_EQ(c[0].markers, 0x01);
  EXPECT_NEAR(c[0].uv.x(), 25.5, 1e-3);
  EXPECT_EQ(c[1].markers, 0x02);
  EXPECT_NEAR(c[1].uv.x(), 105.5, 1e-3);
  const std::vector<MarkerCandidate> only_b = f.find(img, 0x02);
  ASSERT_EQ(only_b.size(), 1u);
  EXPECT_EQ(only_b[0].markers, 0x02);
  EXPECT_TRUE(f.find(img, 0x0c).empty());
}

// Markers alike in colour are each of the markers that have those colours.
TEST(MarkerFinder, IdenticalMarkersCouldBeAnyOfThem) {
  BoardModel board = default_config().board;
  for (MarkerSpec& m : board.markers) m.inner = "red";
  const Finder f(board, default_config().board.colours);
  cv::Mat img = plate();
  draw_marker(img, {50, 40}, 12);
  const std::vector<MarkerCandidate> c = f.find(img);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].markers, 0x0f);
  EXPECT_EQ(f.find(img, 0x04)[0].markers, 0x04);
}

// Degenerate frames find nothing and never throw.
TEST(MarkerFinder, EmptyAndOnePixelImages) {
  const Finder f;
  EXPECT_TRUE(f.find(cv::Mat(0, 0, CV_8UC3)).empty());
  EXPECT_TRUE(f.find(cv::Mat(1, 1, CV_8UC3, kRed)).empty());
  EXPECT_TRUE(f.find(cv::Mat(3, 3, CV_8UC3, kRed)).empty());
  EXPECT_TRUE(f.find(cv::Mat(120, 160, CV_8UC3, kRed)).empty());
  EXPECT_TRUE(f.find(plate()).empty());
  // Blobs that do not belong to the frame (a stale list, a frame of another size) find
  // nothing either.
  cv::Mat img = plate();
  draw_marker(img, {50, 40}, 12);
  cv::Mat classes;
  ColourLut(default_config().board.colours).classify(img, {0, 0, img.cols, img.rows}, 1, classes);
  const std::vector<Blob> blobs = find_blobs(classes, {0, 0}, 1, f.finder().inner_classes());
  ASSERT_FALSE(blobs.empty());
  EXPECT_TRUE(f.finder().find(cv::Mat(0, 0, CV_8UC3), blobs).empty());
  EXPECT_TRUE(f.finder().find(cv::Mat(20, 20, CV_8UC3, kPlate), blobs).empty());
}

}  // namespace
}  // namespace markerservo
