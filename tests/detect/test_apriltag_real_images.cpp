// libapriltag through markerservo's apriltag detector on real and reference images with
// known tag corners: Debian's visp-images-data (scripts/test.sh installs it).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>

#include "markerservo/config/config.hpp"
#include "markerservo/detector.hpp"

namespace markerservo {
namespace {

const std::filesystem::path kVispAprilTag = "/usr/share/visp-images-data/ViSP-images/AprilTag";

/// A ground-truth file of ViSP's: per tag a line naming it ("36h11_id:_8", or "3"), its id
/// the number at its end, then four lines of its corners [px]: "v u" (row first, ViSP's
/// vpImagePoint) when `row_first`, else "u v". Pixel centres at +0.5, libapriltag's
/// convention: the corners returned are OpenCV's (centres at +0). Empty when unreadable.
std::map<int, std::vector<Eigen::Vector2d>> read_visp_corners(const std::filesystem::path& p,
                                                              bool row_first) {
  std::map<int, std::vector<Eigen::Vector2d>> tags;
  std::ifstream in(p);
  std::string line;
  int id = -1;
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    double u = 0, v = 0;
    if (fields >> u >> v) {
      if (row_first) std::swap(u, v);
      if (id >= 0) tags[id].emplace_back(u - 0.5, v - 0.5);
      continue;
    }
    const auto last = line.find_last_not_of(" \r");
    if (last == std::string::npos) continue;  // an empty line
    const auto digits = line.find_last_not_of("0123456789", last);
    const std::string number =
        line.substr(digits == std::string::npos ? 0 : digits + 1,
                    last - (digits == std::string::npos ? 0 : digits + 1) + 1);
    id = number.empty() ? -1 : std::stoi(number);
  }
  return tags;
}

/// Where the diagonals of the corners cross: the tag's homography centre [px].
Eigen::Vector2d visp_centre(const std::vector<Eigen::Vector2d>& c) {
  const Eigen::Vector2d u = c[2] - c[0], v = c[3] - c[1], w = c[1] - c[0];
  const double s = (w.x() * v.y() - w.y() * v.x()) / (u.x() * v.y() - u.y() * v.x());
  return c[0] + s * u;
}

/// A board whose four markers are the tags `ids` of `family` (their places on the plate
/// do not matter while all four are found).
BoardModel visp_board(AprilTagFamily family, const std::array<int, 4>& ids) {
  BoardModel b =
      load_config(std::string(MARKERSERVO_SOURCE_DIR) + "/config/apriltag-board.yaml").board;
  b.family = family;
  for (std::size_t k = 0; k < 4; ++k) b.markers[k].id = ids[k];
  return b;
}

/// Each board's tags found in `image`, their centres within `tolerance` [px] of the truth's;
/// the largest error [px].
double worst_centre_error(const std::string& image, const std::string& truth_file, bool row_first,
                          AprilTagFamily family, const std::vector<std::array<int, 4>>& boards,
                          double tolerance) {
  const cv::Mat frame = cv::imread((kVispAprilTag / image).string(), cv::IMREAD_COLOR);
  EXPECT_FALSE(frame.empty()) << image;
  const auto truth = read_visp_corners(kVispAprilTag / truth_file, row_first);
  const CameraModel camera = default_config().camera;
  double worst = 0;
  for (const auto& ids : boards) {
    auto detector = make_detector(visp_board(family, ids), camera, {"fast", false});
    const Detection d = detector->detect(frame);
    for (std::size_t k = 0; k < 4; ++k) {
      const std::string what = fmt::format("{} tag {}", image, ids[k]);
      const auto t = truth.find(ids[k]);
      if (t == truth.end() || t->second.size() != 4) {
        ADD_FAILURE() << what << ": not in " << truth_file;
        continue;
      }
      EXPECT_EQ(d.markers[k].status, MarkerStatus::found) << what;
      if (d.markers[k].status != MarkerStatus::found) continue;
      const double e = (d.markers[k].uv - visp_centre(t->second)).norm();
      EXPECT_LT(e, tolerance) << what;
      worst = std::max(worst, e);
    }
  }
  return worst;
}

class AprilTagRealImages : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!std::filesystem::exists(kVispAprilTag)) {
      GTEST_SKIP() << kVispAprilTag << " missing: install visp-images-data (scripts/test.sh does)";
    }
  }
};

TEST_F(AprilTagRealImages, ReadsViSPsGroundTruth) {
  const auto truth = read_visp_corners(kVispAprilTag / "ground_truth_detection.txt", true);
  ASSERT_EQ(truth.size(), 12u);
  EXPECT_EQ(truth.begin()->first, 8);
  EXPECT_EQ(truth.rbegin()->first, 19);
  // Tag 9's third corner, "107.708 368.459": row 107.708, column 368.459.
  EXPECT_NEAR(truth.at(9)[2].x(), 368.459 - 0.5, 1e-9);
  EXPECT_NEAR(truth.at(9)[2].y(), 107.708 - 0.5, 1e-9);
  const auto bench =
      read_visp_corners(kVispAprilTag / "benchmark/640x480/corners_tag41_12.txt", false);
  EXPECT_EQ(bench.size(), 5u);
}

// A real camera's image: twelve tag36h11 tags (ids 8 to 19) of 30 to 60 px. Its ground truth
// is libapriltag's own corners (ViSP's detection); the edges measured again move the centres
// by up to 0.29 px from those.
TEST_F(AprilTagRealImages, FindsTheTwelveTagsOfACameraImage) {
  const double worst = worst_centre_error(
      "AprilTag.pgm", "ground_truth_detection.txt", true, AprilTagFamily::tag36h11,
      {{8, 9, 10, 11}, {12, 13, 14, 15}, {16, 17, 18, 19}}, 0.4);
  RecordProperty("worst_px", std::to_string(worst));
}

// ViSP's rendered benchmark at 640 x 480: five tags of each family, tilted, with the corners
// of the rendering; the centres measured are within 0.10 (tag36h11) and 0.11 px
// (tagStandard41h12) of its.
TEST_F(AprilTagRealImages, FindsTheBenchmarksTag36h11) {
  const double worst = worst_centre_error(
      "benchmark/640x480/tag36_11_640x480.png", "benchmark/640x480/corners_tag36_11.txt", false,
      AprilTagFamily::tag36h11, {{0, 1, 2, 3}, {1, 2, 3, 4}}, 0.2);
  RecordProperty("worst_px", std::to_string(worst));
}

TEST_F(AprilTagRealImages, FindsTheBenchmarksTagStandard41h12) {
  const double worst = worst_centre_error(
      "benchmark/640x480/tag41_12_640x480.png", "benchmark/640x480/corners_tag41_12.txt", false,
      AprilTagFamily::tagStandard41h12, {{0, 1, 2, 3}, {1, 2, 3, 4}}, 0.2);
  RecordProperty("worst_px", std::to_string(worst));
}

}  // namespace
}  // namespace markerservo
