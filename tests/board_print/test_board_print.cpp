#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <png.h>

#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <regex>
#include <sstream>
#include <string>

#include "markerservo/board_print/board_print.hpp"
#include "markerservo/config/config.hpp"
#include "markerservo/core/error.hpp"
#include "markerservo/detector.hpp"
#include "support/temp_dir.hpp"

namespace markerservo {
namespace {

namespace fs = std::filesystem;
using test::read_text;
using ::testing::HasSubstr;
using ::testing::StartsWith;

constexpr double kMetresPerInch = 0.0254;

struct Phys {
  png_uint_32 x = 0;
  png_uint_32 y = 0;
  int unit = -1;
  bool present = false;
};

// Reads only the header chunks; libpng leaves through longjmp, hence the plain locals.
bool read_phys(const char* path, Phys& out) {
  std::FILE* file = std::fopen(path, "rb");
  if (file == nullptr) return false;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    std::fclose(file);
    return false;
  }
  png_init_io(png, file);
  png_read_info(png, info);
  out.present = png_get_pHYs(png, info, &out.x, &out.y, &out.unit) != 0;
  png_destroy_read_struct(&png, &info, nullptr);
  std::fclose(file);
  return true;
}

cv::Scalar bgr(const Rgb& c) {
  return {static_cast<double>(c.b), static_cast<double>(c.g), static_cast<double>(c.r)};
}

// Pixels within `tol` of the colour in every channel.
cv::Mat colour_mask(const cv::Mat& image, const Rgb& c, int tol = 12) {
  const cv::Scalar centre = bgr(c);
  cv::Mat mask;
  cv::inRange(image, centre - cv::Scalar::all(tol), centre + cv::Scalar::all(tol), mask);
  return mask;
}

cv::Point2d centroid(const cv::Mat& mask) {
  const cv::Moments m = cv::moments(mask, true);
  return {m.m10 / m.m00, m.m01 / m.m00};
}

// The board with a third, outermost filter square on each marker.
BoardModel filter_board() {
  BoardModel board = default_config().board;
  board.filter_size = 0.056;
  board.colours.push_back({"teal", {48, 176, 176}, {}});
  board.colours.push_back({"violet", {120, 60, 200}, {}});
  // A chromatic outer colour, so that colour masks of it cannot pick up the dark cut line
  // that the filter squares of the corner markers come near.
  for (MarkerSpec& m : board.markers) {
    m.filter = "teal";
    m.outer = "violet";
  }
  return board;
}

// The first page's /MediaBox [0 0 w h] in points.
bool media_box(const std::string& pdf, double& w, double& h) {
  static const std::regex box(R"(/MediaBox\s*\[\s*0\s+0\s+([0-9.]+)\s+([0-9.]+)\s*\])");
  std::smatch match;
  if (!std::regex_search(pdf, match, box)) return false;
  w = std::stod(match[1]);
  h = std::stod(match[2]);
  return true;
}

class BoardPng : public ::testing::TestWithParam<double> {};

TEST_P(BoardPng, PhysChunkCarriesTheDpi) {
  const double dpi = GetParam();
  const fs::path path = test::test_dir("board_print") / "board.png";
  write_board_png(default_config().board, path, {.dpi = dpi});
  Phys phys;
  ASSERT_TRUE(read_phys(path.c_str(), phys));
  ASSERT_TRUE(phys.present);
  EXPECT_EQ(phys.unit, PNG_RESOLUTION_METER);
  EXPECT_EQ(phys.x, std::lround(dpi / kMetresPerInch));
  EXPECT_EQ(phys.y, std::lround(dpi / kMetresPerInch));
}

TEST_P(BoardPng, MarkersAreAtTrueScaleOnAnA4LandscapePage) {
  const double dpi = GetParam();
  const double px_per_m = dpi / kMetresPerInch;
  const BoardModel board = default_config().board;
  const fs::path path = test::test_dir("board_print") / "board.png";
  write_board_png(board, path, {.dpi = dpi});
  const cv::Mat image = cv::imread(path.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(image.empty());
  EXPECT_EQ(image.cols, std::lround(0.297 * px_per_m));
  EXPECT_EQ(image.rows, std::lround(0.210 * px_per_m));

  const auto& a = board.markers[0];
  const auto& b = board.markers[1];
  const cv::Mat mask_a = colour_mask(image, board.colour(a.inner).print);
  const cv::Mat mask_b = colour_mask(image, board.colour(b.inner).print);
  const double area_a = cv::countNonZero(mask_a);
  const double area_b = cv::countNonZero(mask_b);
  ASSERT_GT(area_a, 0);
  ASSERT_GT(area_b, 0);

  const cv::Point2d ca = centroid(mask_a);
  const cv::Point2d cb = centroid(mask_b);
  EXPECT_NEAR(cv::norm(cb - ca), (b.position.x() - a.position.x()) * px_per_m, 1.0);
  EXPECT_NEAR(cb.y, ca.y, 0.5);
  // The plate, hence the pair of markers, is centred across the page.
  EXPECT_NEAR((ca.x + cb.x) / 2, (image.cols - 1) / 2.0, 1.0);

  const double side = board.inner_size * px_per_m;
  EXPECT_NEAR(std::sqrt(area_a), side, 1.5);
  EXPECT_NEAR(std::sqrt(area_b), side, 1.5);
  const cv::Rect box_a = cv::boundingRect(mask_a);
  EXPECT_NEAR(box_a.width, side, 1.5);
  EXPECT_NEAR(box_a.height, side, 1.5);
}

INSTANTIATE_TEST_SUITE_P(Dpi, BoardPng, ::testing::Values(150.0, 300.0));

// Inside each marker's largest square only the marker's colours appear (no name over
// it), and beside each marker its name is printed in dark grey.
void expect_names_beside_squares(const BoardModel& board, const cv::Mat& image, double dpi) {
  const double px_per_m = dpi / kMetresPerInch;
  const auto pixel = [](double x) { return static_cast<int>(std::lround(x)); };
  const MarkerSpec& a = board.markers[0];
  const cv::Point2d origin = centroid(colour_mask(image, board.colour(a.inner).print)) -
                             cv::Point2d(a.position.x(), a.position.y()) * px_per_m;
  // The plate less 1 mm: the cut line's blended rim is never mistaken for a name.
  const cv::Point2d plate_half(board.width * px_per_m / 2 - 0.001 * px_per_m,
                               board.height * px_per_m / 2 - 0.001 * px_per_m);
  const cv::Rect plate(cv::Point(pixel(origin.x - plate_half.x), pixel(origin.y - plate_half.y)),
                       cv::Point(pixel(origin.x + plate_half.x), pixel(origin.y + plate_half.y)));
  for (const MarkerSpec& m : board.markers) {
    const cv::Point2d c = origin + cv::Point2d(m.position.x(), m.position.y()) * px_per_m;
    const double half = board.marker_extent() * px_per_m / 2;
    const cv::Rect square(cv::Point(pixel(c.x - half + 2), pixel(c.y - half + 2)),
                          cv::Point(pixel(c.x + half - 2), pixel(c.y + half - 2)));
    const cv::Mat roi = image(square);
    cv::Mat known = colour_mask(roi, board.colour(m.inner).print) |
                    colour_mask(roi, board.colour(m.outer).print);
    if (m.filter) known |= colour_mask(roi, board.colour(*m.filter).print);
    EXPECT_EQ(cv::countNonZero(~known), 0) << "something drawn over marker " << m.name;

    const double reach = half + 0.012 * px_per_m;
    const cv::Rect around = cv::Rect(cv::Point(pixel(c.x - reach), pixel(c.y - reach)),
                                     cv::Point(pixel(c.x + reach), pixel(c.y + reach))) &
                            plate;
    const cv::Mat grey = colour_mask(image(around), {64, 64, 64}, 8);
    EXPECT_GT(cv::countNonZero(grey), 20) << "no name beside marker " << m.name;
  }
}

// An ArUco board prints its tags as OpenCV draws them: the tag detector finds all four in
// the PNG, a board's spacing apart at its resolution.
TEST(BoardPng, AnArucoBoardsTagsAreFoundAtTrueScale) {
  const double dpi = 150;
  const double px_per_m = dpi / kMetresPerInch;
  const Config c = load_config(std::string(MARKERSERVO_SOURCE_DIR) + "/config/aruco-board.yaml");
  ASSERT_EQ(c.board.kind, BoardKind::aruco);
  const fs::path path = test::test_dir("board_print") / "aruco_board.png";
  write_board_png(c.board, path, {.dpi = dpi});
  const cv::Mat image = cv::imread(path.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(image.empty());
  const Detection d = make_detector(c.board, c.camera)->detect(image);
  ASSERT_EQ(d.found(), 4);
  const auto& m = c.board.markers;
  EXPECT_NEAR((d.markers[1].uv - d.markers[0].uv).norm(),
              (m[1].position - m[0].position).norm() * px_per_m, 1.0);
  EXPECT_NEAR((d.markers[3].uv - d.markers[0].uv).norm(),
              (m[3].position - m[0].position).norm() * px_per_m, 1.0);
  EXPECT_NEAR(d.markers[0].size_px, c.board.outer_size * px_per_m, 1.5);
}

// Both families: tag36h11's 8 cells and tagStandard41h12's 9 are each outer_size across.
TEST(BoardPng, AnAprilTagBoardsTagsAreFoundAtTrueScale) {
  const double dpi = 150;
  const double px_per_m = dpi / kMetresPerInch;
  Config c = load_config(std::string(MARKERSERVO_SOURCE_DIR) + "/config/apriltag-board.yaml");
  ASSERT_EQ(c.board.kind, BoardKind::apriltag);
  for (const AprilTagFamily family : {AprilTagFamily::tag36h11, AprilTagFamily::tagStandard41h12}) {
    c.board.family = family;
    const fs::path path = test::test_dir("board_print") / "apriltag_board.png";
    write_board_png(c.board, path, {.dpi = dpi});
    const cv::Mat image = cv::imread(path.string(), cv::IMREAD_COLOR);
    ASSERT_FALSE(image.empty());
    const Detection d = make_detector(c.board, c.camera)->detect(image);
    ASSERT_EQ(d.found(), 4) << enum_name(family);
    const auto& m = c.board.markers;
    EXPECT_NEAR((d.markers[1].uv - d.markers[0].uv).norm(),
                (m[1].position - m[0].position).norm() * px_per_m, 1.0);
    EXPECT_NEAR((d.markers[3].uv - d.markers[0].uv).norm(),
                (m[3].position - m[0].position).norm() * px_per_m, 1.0);
    EXPECT_NEAR(d.markers[0].size_px, c.board.outer_size * px_per_m, 1.5) << enum_name(family);
  }
}

TEST(BoardPng, NamesArePrintedBesideTheMarkersNotOverThem) {
  const BoardModel board = default_config().board;
  const fs::path path = test::test_dir("board_print") / "board.png";
  write_board_png(board, path, {.dpi = 300});
  const cv::Mat image = cv::imread(path.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(image.empty());
  expect_names_beside_squares(board, image, 300);
}

TEST(BoardPng, FilterSquaresAreDrawnAroundTheOuterSquares) {
  const BoardModel board = filter_board();
  const double dpi = 150;
  const double px_per_m = dpi / kMetresPerInch;
  const fs::path path = test::test_dir("board_print") / "filter.png";
  write_board_png(board, path, {.dpi = dpi});
  const cv::Mat image = cv::imread(path.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(image.empty());

  const cv::Mat filter = colour_mask(image, board.colour("teal").print);
  const double ring = board.filter_size * board.filter_size - board.outer_size * board.outer_size;
  EXPECT_NEAR(cv::countNonZero(filter), 4 * ring * px_per_m * px_per_m,
              0.02 * 4 * ring * px_per_m * px_per_m);
  // Each filter square is centred on its marker: around each inner square, the square
  // filled by the ring, outer and inner colours has the inner square's centroid. (A ring's
  // own centroid would magnify the pixel rounding of its edges.)
  for (const MarkerSpec& m : board.markers) {
    const cv::Mat inner = colour_mask(image, board.colour(m.inner).print);
    const cv::Point2d c = centroid(inner);
    const int reach = static_cast<int>((board.filter_size / 2 + 0.003) * px_per_m);
    const cv::Rect around(static_cast<int>(c.x) - reach, static_cast<int>(c.y) - reach, 2 * reach,
                          2 * reach);
    const cv::Mat square =
        filter(around) | inner(around) | colour_mask(image(around), board.colour(m.outer).print);
    const cv::Point2d offset(around.x, around.y);
    EXPECT_NEAR(cv::norm(centroid(square) + offset - c), 0.0, 1.0) << "marker " << m.name;
    EXPECT_NEAR(std::sqrt(cv::countNonZero(square)), board.filter_size * px_per_m, 1.5)
        << "marker " << m.name;
  }
  expect_names_beside_squares(board, image, dpi);
}

TEST(BoardPdf, IsAnA4PdfForTheDefaultBoard) {
  const fs::path path = test::test_dir("board_print") / "board.pdf";
  write_board_pdf(default_config().board, path);
  const std::string pdf = read_text(path);
  ASSERT_GE(pdf.size(), 4u);
  EXPECT_EQ(pdf.substr(0, 4), "%PDF");
  double w = 0;
  double h = 0;
  ASSERT_TRUE(media_box(pdf, w, h));
  const double long_pt = 297.0 / 25.4 * 72;
  const double short_pt = 210.0 / 25.4 * 72;
  EXPECT_NEAR(std::max(w, h), long_pt, 0.05);
  EXPECT_NEAR(std::min(w, h), short_pt, 0.05);
  EXPECT_GT(w, h) << "a 210 mm wide plate needs A4 landscape";
}

TEST(BoardPdf, ABoardLargerThanA4GetsItsOwnPageWithMargins) {
  BoardModel board = filter_board();
  board.width = 0.40;
  board.height = 0.30;
  const fs::path path = test::test_dir("board_print") / "large.pdf";
  write_board_pdf(board, path);
  double w = 0;
  double h = 0;
  ASSERT_TRUE(media_box(read_text(path), w, h));
  EXPECT_NEAR(w, (400.0 + 30.0) / 25.4 * 72, 0.05);
  EXPECT_GT(h, (300.0 + 30.0) / 25.4 * 72);
}

TEST(BoardPrint, DpiOutOfRangeIsRejectedWithTheAllowedRange) {
  const fs::path path = test::test_dir("board_print") / "board.png";
  try {
    write_board_png(default_config().board, path, {.dpi = 20});
    FAIL() << "no Error thrown";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("dpi = 20"));
    EXPECT_THAT(e.what(), HasSubstr("[50, 2400]"));
  }
  EXPECT_FALSE(fs::exists(path));
  EXPECT_THROW(write_board_pdf(default_config().board, test::test_dir("board_print") / "b.pdf",
                               {.dpi = 5000}),
               Error);
}

TEST(BoardPrint, ScaleBarOutOfRangeIsRejectedWithTheAllowedRange) {
  try {
    write_board_pdf(default_config().board, test::test_dir("board_print") / "board.pdf",
                    {.dpi = 300, .scale_bar_mm = 5});
    FAIL() << "no Error thrown";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("scale_bar_mm = 5"));
    EXPECT_THAT(e.what(), HasSubstr("[10, 250]"));
  }
}

TEST(BoardPrint, UnwritablePathIsNamedInTheError) {
  const fs::path dir = test::test_dir("board_print") / "missing_dir";
  const fs::path png = dir / "board.png";
  const fs::path pdf = dir / "board.pdf";
  try {
    write_board_png(default_config().board, png, {.dpi = 50});
    FAIL() << "no Error thrown";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), StartsWith(png.string() + ": cannot write this file"));
    EXPECT_EQ(e.kind(), ErrorKind::failure);
  }
  try {
    write_board_pdf(default_config().board, pdf);
    FAIL() << "no Error thrown";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), StartsWith(pdf.string() + ": cannot write this file"));
    EXPECT_EQ(e.kind(), ErrorKind::failure);
  }
}

// The printed target is found by calibrate-camera's finder, its points a spacing apart at
// the PNG's resolution: true scale.
void expect_found_at_true_scale(const CalibrationTarget& target, double dpi) {
  const fs::path path = test::test_dir("board_print") / "target.png";
  write_target_png(target, path, {.dpi = dpi});
  const cv::Mat image = cv::imread(path.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(image.empty());
  const Eigen::Vector2d page = target_page_size_mm(target, {.dpi = dpi});
  EXPECT_EQ(image.cols, std::lround(page.x() / 25.4 * dpi));
  EXPECT_EQ(image.rows, std::lround(page.y() / 25.4 * dpi));
  const std::optional<TargetImage> found = find_target(image, target);
  ASSERT_TRUE(found.has_value()) << enum_name(target.pattern);
  // Every point, in order: the sheet shows the whole target.
  ASSERT_EQ(found->points.size(), static_cast<std::size_t>(target.rows * target.columns));
  const std::vector<cv::Point2f>* points = &found->points;
  const double px_per_m = dpi / kMetresPerInch;
  const std::vector<cv::Point3f> object = target_points(target);
  // The first point to the last of its row and to the first of the last row.
  const auto far = [&](std::size_t i) {
    return std::hypot(object[i].x - object[0].x, object[i].y - object[0].y) * px_per_m;
  };
  const std::size_t row_end = static_cast<std::size_t>(target.columns) - 1;
  const std::size_t last_row = static_cast<std::size_t>((target.rows - 1) * target.columns);
  EXPECT_NEAR(cv::norm((*points)[row_end] - (*points)[0]), far(row_end), 1.0);
  EXPECT_NEAR(cv::norm((*points)[last_row] - (*points)[0]), far(last_row), 1.0);
}

TEST(TargetPng, TheDefaultChessboardIsFoundAtTrueScaleOnAnA4LandscapePage) {
  const CalibrationTarget chessboard{TargetPattern::chessboard, 6, 9, 0.018};
  expect_found_at_true_scale(chessboard, 100);
  const Eigen::Vector2d page = target_page_size_mm(chessboard);
  EXPECT_DOUBLE_EQ(page.x(), 297);
  EXPECT_DOUBLE_EQ(page.y(), 210);
}

TEST(TargetPng, CircleGridsAreFoundAtTrueScale) {
  expect_found_at_true_scale({TargetPattern::circles, 5, 7, 0.02}, 100);
  expect_found_at_true_scale({TargetPattern::asymmetric_circles, 7, 4, 0.015}, 100);
}

TEST(TargetPng, TheCharucoBoardIsFoundAtTrueScaleWithItsCornersInOrder) {
  // The default sheet: 10 x 7 squares of 18 mm with 12.6 mm codes of DICT_4X4_50.
  expect_found_at_true_scale({TargetPattern::charuco, 6, 9, 0.018, 0.7, ArucoDictionary::d4x4_50},
                             150);
  expect_found_at_true_scale({TargetPattern::charuco, 4, 5, 0.03, 0.5, ArucoDictionary::d6x6_250},
                             100);
}

TEST(TargetPdf, IsAPageOfTheTargetsSize) {
  const fs::path path = test::test_dir("board_print") / "target.pdf";
  const CalibrationTarget big{TargetPattern::chessboard, 9, 12, 0.03};
  write_target_pdf(big, path);
  double w = 0, h = 0;
  ASSERT_TRUE(media_box(read_text(path), w, h));
  // 13 x 10 squares and half a square of margin around them: 420 x 330 mm, 15 mm margins.
  EXPECT_NEAR(w, 450 / 25.4 * 72, 0.5);
  EXPECT_GT(h, 360 / 25.4 * 72);
  try {
    write_target_pdf({TargetPattern::chessboard, 1, 9, 0.02}, path);
    FAIL() << "no Error thrown";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "rows = 1: must be an integer in [2, 50]");
  }
}

}  // namespace
}  // namespace markerservo
