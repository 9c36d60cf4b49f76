#include <gtest/gtest.h>

#include <algorithm>
#include <opencv2/imgproc.hpp>
#include <random>
#include <tuple>
#include <vector>

#include "markerservo/blobs/blob.hpp"

namespace markerservo {
namespace {

ClassSet classes_of(std::initializer_list<int> cls) {
  ClassSet s;
  for (int c : cls) s.set(static_cast<std::size_t>(c));
  return s;
}

/// A class image from rows of text: '.' is class 0, a digit its class.
cv::Mat cells(const std::vector<std::string>& rows) {
  cv::Mat m(static_cast<int>(rows.size()), static_cast<int>(rows.front().size()), CV_8U);
  for (int j = 0; j < m.rows; ++j) {
    for (int i = 0; i < m.cols; ++i) {
      const char c = rows[static_cast<std::size_t>(j)][static_cast<std::size_t>(i)];
      m.at<std::uint8_t>(j, i) = c == '.' ? 0 : static_cast<std::uint8_t>(c - '0');
    }
  }
  return m;
}

std::vector<Blob> blobs_of(const cv::Mat& m, ClassSet wanted = classes_of({1, 2, 3}),
                           int min_cells = 1) {
  return find_blobs(m, {0, 0}, 1, wanted, min_cells);
}

/// The blobs OpenCV's connected components give (8-connected, one class at a time), in the
/// terms find_blobs promises: cells of `step` pixels sampled from `origin`.
std::vector<Blob> reference_blobs(const cv::Mat& classes, cv::Point origin, int step,
                                  const ClassSet& wanted, int min_cells) {
  std::vector<Blob> out;
  const double s = step;
  for (int cls = 1; cls < 256; ++cls) {
    if (!wanted[static_cast<std::size_t>(cls)]) continue;
    const cv::Mat mask = classes == cls;
    cv::Mat labels, stats, centroids;
    const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
    for (int l = 1; l < n; ++l) {
      const int area = stats.at<int>(l, cv::CC_STAT_AREA);
      if (area < min_cells) continue;
      const cv::Rect box(stats.at<int>(l, cv::CC_STAT_LEFT), stats.at<int>(l, cv::CC_STAT_TOP),
                         stats.at<int>(l, cv::CC_STAT_WIDTH), stats.at<int>(l, cv::CC_STAT_HEIGHT));
      const cv::Moments m = cv::moments(labels(box) == l, true);
      Blob b;
      b.cls = static_cast<std::uint8_t>(cls);
      b.area = area * s * s;
      b.centroid = {origin.x + s * centroids.at<double>(l, 0),
                    origin.y + s * centroids.at<double>(l, 1)};
      const double cell_var = (s * s - 1) / 12;
      b.covariance << s * s * m.mu20 / m.m00 + cell_var, s * s * m.mu11 / m.m00,
          s * s * m.mu11 / m.m00, s * s * m.mu02 / m.m00 + cell_var;
      b.box = cv::Rect(origin.x + step * box.x, origin.y + step * box.y, step * (box.width - 1) + 1,
                       step * (box.height - 1) + 1);
      b.touches_border =
          box.x == 0 || box.y == 0 || box.br().x == classes.cols || box.br().y == classes.rows;
      out.push_back(b);
    }
  }
  return out;
}

void sort_blobs(std::vector<Blob>& blobs) {
  std::sort(blobs.begin(), blobs.end(), [](const Blob& a, const Blob& b) {
    return std::tuple(a.cls, a.box.y, a.box.x, a.box.width, a.box.height, a.area, a.centroid.y(),
                      a.centroid.x()) < std::tuple(b.cls, b.box.y, b.box.x, b.box.width,
                                                   b.box.height, b.area, b.centroid.y(),
                                                   b.centroid.x());
  });
}

/// Every blob field against the reference's, the moments to rounding.
void expect_same_blobs(std::vector<Blob> got, std::vector<Blob> want, const std::string& where) {
  sort_blobs(got);
  sort_blobs(want);
  ASSERT_EQ(got.size(), want.size()) << where;
  for (std::size_t i = 0; i < got.size(); ++i) {
    const Blob& g = got[i];
    const Blob& w = want[i];
    EXPECT_EQ(g.cls, w.cls) << where << " blob " << i;
    EXPECT_EQ(g.area, w.area) << where << " blob " << i;
    EXPECT_EQ(g.box, w.box) << where << " blob " << i;
    EXPECT_EQ(g.touches_border, w.touches_border) << where << " blob " << i;
    EXPECT_NEAR((g.centroid - w.centroid).norm(), 0.0, 1e-9) << where << " blob " << i;
    EXPECT_NEAR((g.covariance - w.covariance).norm(), 0.0, 1e-6 * (1.0 + w.covariance.norm()))
        << where << " blob " << i << "\n"
        << g.covariance << "\nwant\n"
        << w.covariance;
  }
}

TEST(RunBlobs, OnePixel) {
  const std::vector<Blob> b = blobs_of(cells({".....", ".....", "...1.", "....."}));
  ASSERT_EQ(b.size(), 1u);
  EXPECT_EQ(b[0].cls, 1);
  EXPECT_EQ(b[0].area, 1.0);
  EXPECT_EQ(b[0].centroid, Eigen::Vector2d(3, 2));  // (column, row)
  EXPECT_EQ(b[0].covariance, Eigen::Matrix2d::Zero());
  EXPECT_EQ(b[0].box, cv::Rect(3, 2, 1, 1));
  EXPECT_FALSE(b[0].touches_border);
}

// 8-connected: cells that touch at a corner only are one region, on either diagonal.
TEST(RunBlobs, DiagonalNeighboursAreOneBlob) {
  EXPECT_EQ(blobs_of(cells({"1....", ".1...", "..1..", "....."})).size(), 1u);
  EXPECT_EQ(blobs_of(cells({"....1", "...1.", "..1..", "....."})).size(), 1u);
  // A gap of one cell on the row below is not a touch.
  EXPECT_EQ(blobs_of(cells({"11...", "...11", "....."})).size(), 2u);
}

TEST(RunBlobs, TouchingRegionsOfDifferentClassesStaySeparate) {
  const std::vector<Blob> b = blobs_of(cells({"1122", "1122"}));
  ASSERT_EQ(b.size(), 2u);
  EXPECT_EQ(b[0].area, 4.0);
  EXPECT_EQ(b[1].area, 4.0);
  EXPECT_NE(b[0].cls, b[1].cls);
  // A checkerboard: each class joins across the other's corners, never with it.
  const std::vector<Blob> checker = blobs_of(cells({"1212", "2121", "1212"}));
  ASSERT_EQ(checker.size(), 2u);
  EXPECT_EQ(checker[0].area + checker[1].area, 12.0);
  EXPECT_EQ(checker[0].area, 6.0);
}

TEST(RunBlobs, ClassZeroAndClassesNotWantedAreNoBlobs) {
  const cv::Mat m = cells({"1.2.3", "....."});
  const std::vector<Blob> b = blobs_of(m, classes_of({0, 2}));
  ASSERT_EQ(b.size(), 1u);
  EXPECT_EQ(b[0].cls, 2);
  EXPECT_TRUE(blobs_of(cv::Mat::zeros(4, 4, CV_8U), classes_of({0})).empty());
}

// A ring is one blob whose area leaves the hole out and whose centroid is the ring's centre;
// what fills the hole is a blob of its own.
TEST(RunBlobs, ARingWithAHole) {
  const cv::Mat m = cells({".........", ".1111111.", ".1111111.", ".11...11.", ".11.2.11.",
                           ".11...11.", ".1111111.", ".1111111.", "........."});
  std::vector<Blob> b = blobs_of(m);
  sort_blobs(b);
  ASSERT_EQ(b.size(), 2u);
  EXPECT_EQ(b[0].cls, 1);
  EXPECT_EQ(b[0].area, 49.0 - 9.0);
  EXPECT_NEAR((b[0].centroid - Eigen::Vector2d(4, 4)).norm(), 0.0, 1e-12);
  EXPECT_EQ(b[0].box, cv::Rect(1, 1, 7, 7));
  EXPECT_NEAR(b[0].covariance(0, 1), 0.0, 1e-12);
  EXPECT_EQ(b[1].cls, 2);
  EXPECT_EQ(b[1].area, 1.0);
  expect_same_blobs(blobs_of(m), reference_blobs(m, {0, 0}, 1, classes_of({1, 2, 3}), 1), "ring");
}

// Regions whose parts meet only on a later row: the union of runs seen apart.
TEST(RunBlobs, ArmsThatMeetBelowAreOneBlob) {
  EXPECT_EQ(blobs_of(cells({"1.1.1.1", "1.1.1.1", "1111111"})).size(), 1u);
  EXPECT_EQ(blobs_of(cells({"1...1...1", ".1.1.1.1.", "..1...1.."})).size(), 1u);
  const cv::Mat spiral =
      cells({"1111111", "1.....1", "1.111.1", "1.1.1.1", "1.1...1", "1.11111", "1......"});
  const std::vector<Blob> b = blobs_of(spiral);
  ASSERT_EQ(b.size(), 1u);
  EXPECT_EQ(b[0].area, static_cast<double>(cv::countNonZero(spiral)));
  expect_same_blobs(b, reference_blobs(spiral, {0, 0}, 1, classes_of({1}), 1), "spiral");
}

TEST(RunBlobs, TouchesBorderOnEachEdgeOnly) {
  for (const auto& [rows, touches] : std::vector<std::pair<std::vector<std::string>, bool>>{
           {{"1....", ".....", "....."}, true},
           {{".....", ".....", "..1.."}, true},
           {{".....", "....1", "....."}, true},
           {{".....", "1....", "....."}, true},
           {{".....", ".111.", "....."}, false}}) {
    const std::vector<Blob> b = blobs_of(cells(rows));
    ASSERT_EQ(b.size(), 1u);
    EXPECT_EQ(b[0].touches_border, touches) << rows[0] << "/" << rows[1] << "/" << rows[2];
  }
}

TEST(RunBlobs, TheWholeImageIsOneBlob) {
  const cv::Mat m(10, 20, CV_8U, cv::Scalar(3));
  const std::vector<Blob> b = blobs_of(m);
  ASSERT_EQ(b.size(), 1u);
  EXPECT_EQ(b[0].area, 200.0);
  EXPECT_EQ(b[0].box, cv::Rect(0, 0, 20, 10));
  EXPECT_TRUE(b[0].touches_border);
  EXPECT_NEAR((b[0].centroid - Eigen::Vector2d(9.5, 4.5)).norm(), 0.0, 1e-12);
  // A w x h rectangle of cells has variances (w^2 - 1) / 12 and (h^2 - 1) / 12.
  EXPECT_NEAR(b[0].covariance(0, 0), (20.0 * 20 - 1) / 12, 1e-9);
  EXPECT_NEAR(b[0].covariance(1, 1), (10.0 * 10 - 1) / 12, 1e-9);
  EXPECT_NEAR(b[0].covariance(0, 1), 0.0, 1e-9);
}

TEST(RunBlobs, EmptyAndOneCellImages) {
  EXPECT_TRUE(blobs_of(cv::Mat(0, 0, CV_8U)).empty());
  EXPECT_TRUE(blobs_of(cv::Mat(1, 1, CV_8U, cv::Scalar(0))).empty());
  const std::vector<Blob> b = blobs_of(cv::Mat(1, 1, CV_8U, cv::Scalar(2)));
  ASSERT_EQ(b.size(), 1u);
  EXPECT_EQ(b[0].box, cv::Rect(0, 0, 1, 1));
  EXPECT_TRUE(b[0].touches_border);
}

TEST(RunBlobs, FewerThanMinCellsAreDropped) {
  const cv::Mat m = cells({"11..1", "1....", "...11"});
  EXPECT_EQ(blobs_of(m, classes_of({1}), 1).size(), 3u);
  EXPECT_EQ(blobs_of(m, classes_of({1}), 2).size(), 2u);
  EXPECT_EQ(blobs_of(m, classes_of({1}), 3).size(), 1u);
  EXPECT_EQ(blobs_of(m, classes_of({1}), 4).size(), 0u);
}

// A cell of a sparse grid stands for step x step pixels: a single cell has the variance of
// a step-pixel square, and its box is the one sampled pixel, placed from the origin.
TEST(RunBlobs, GridStepAndOriginPlaceCellsInPixels) {
  const cv::Mat m = cells({"....", "..1.", "...."});
  const std::vector<Blob> b = find_blobs(m, {10, 20}, 3, classes_of({1}));
  ASSERT_EQ(b.size(), 1u);
  EXPECT_EQ(b[0].area, 9.0);
  EXPECT_EQ(b[0].centroid, Eigen::Vector2d(16, 23));
  EXPECT_NEAR(b[0].covariance(0, 0), (3.0 * 3 - 1) / 12, 1e-12);
  EXPECT_NEAR(b[0].covariance(1, 1), (3.0 * 3 - 1) / 12, 1e-12);
  EXPECT_EQ(b[0].box, cv::Rect(16, 23, 1, 1));
  EXPECT_FALSE(b[0].touches_border);
}

// Seeded random class images, from sparse specks to percolating mazes, three classes of
// which two are wanted: every field against OpenCV's connected components.
TEST(RunBlobs, RandomImagesAgreeWithConnectedComponentsWithStats) {
  std::mt19937 rng(42);
  int compared = 0;
  for (int trial = 0; trial < 120; ++trial) {
    const int rows = 1 + static_cast<int>(rng() % 60), cols = 1 + static_cast<int>(rng() % 90);
    const double density = std::uniform_real_distribution<double>(0.05, 0.95)(rng);
    cv::Mat m(rows, cols, CV_8U);
    for (int j = 0; j < rows; ++j) {
      for (int i = 0; i < cols; ++i) {
        const bool set = std::uniform_real_distribution<double>(0, 1)(rng) < density;
        m.at<std::uint8_t>(j, i) = set ? static_cast<std::uint8_t>(1 + rng() % 3) : 0;
      }
    }
    const int step = 1 + trial % 3;
    const cv::Point origin(static_cast<int>(rng() % 50), static_cast<int>(rng() % 50));
    const int min_cells = 1 + trial % 4;
    const ClassSet wanted = classes_of({1, 3});
    const std::vector<Blob> got = find_blobs(m, origin, step, wanted, min_cells);
    const std::vector<Blob> want = reference_blobs(m, origin, step, wanted, min_cells);
    compared += static_cast<int>(want.size());
    expect_same_blobs(got, want, "trial " + std::to_string(trial));
    if (HasFailure()) break;
  }
  EXPECT_GT(compared, 2000);  // the trials reach many blobs, not a few
}

}  // namespace
}  // namespace markerservo
