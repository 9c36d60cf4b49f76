#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/core/persistence.hpp>

#include "../support/error_of.hpp"
#include "../support/temp_dir.hpp"
#include "markerservo/config/config.hpp"
#include "markerservo/core/camera_file.hpp"
#include "markerservo/core/error.hpp"

namespace markerservo {
namespace {

using test::error_of;
using test::test_dir;

/// A camera as a calibration gives one: non-square pixels, an off-centre principal point, a
/// distortion in every term.
CameraModel calibrated() {
  CameraModel c;
  c.width = 1280;
  c.height = 720;
  c.fx = 912.25;
  c.fy = 910.5;
  c.cx = 641.75;
  c.cy = 357.125;
  c.distortion = {-0.2, 0.05, 0.001, -0.0005, -0.01};
  return c;
}

/// What OpenCV's calibration sample (and most tools built on calib3d) writes.
void write_opencv(const std::filesystem::path& path, const CameraModel& c, cv::Mat distortion) {
  cv::FileStorage fs(path.string(), cv::FileStorage::WRITE);
  fs << "image_width" << c.width << "image_height" << c.height;
  fs << "camera_matrix" << cv::Mat(cv::Matx33d(c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1));
  fs << "distortion_coefficients" << distortion;
  fs << "avg_reprojection_error" << 0.21;
}

cv::Mat column(const CameraModel& c) { return cv::Mat(cv::Vec<double, 5>(c.distortion.data())); }

void write_text(const std::filesystem::path& path, const std::string& text) {
  std::ofstream(path) << text;
}

/// A camera_info file as ROS's camera_calibration writes it.
const char* kRosYaml = R"(image_width: 1280
image_height: 720
camera_name: workcell_cam
camera_matrix:
  rows: 3
  cols: 3
  data: [912.25, 0, 641.75, 0, 910.5, 357.125, 0, 0, 1]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.2, 0.05, 0.001, -0.0005, -0.01]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
projection_matrix:
  rows: 3
  cols: 4
  data: [900.1, 0, 640.2, 0, 0, 905.3, 356.9, 0, 0, 0, 1, 0]
)";

TEST(CameraFile, ReadsOpenCvYamlXmlAndJson) {
  const auto dir = test_dir("camera_file");
  for (const char* name : {"camera.yaml", "camera.xml", "camera.json"}) {
    write_opencv(dir / name, calibrated(), column(calibrated()));
    EXPECT_EQ(read_camera_file(dir / name), calibrated()) << name;
  }
  // A row of distortion coefficients reads as a column does.
  write_opencv(dir / "row.yml", calibrated(), column(calibrated()).t());
  EXPECT_EQ(read_camera_file(dir / "row.yml"), calibrated());
}

TEST(CameraFile, ReadsRosCameraInfo) {
  const auto dir = test_dir("camera_file");
  write_text(dir / "ost.yaml", kRosYaml);
  EXPECT_EQ(read_camera_file(dir / "ost.yaml"), calibrated());
}

TEST(CameraFile, TakesFourCoefficientsAndZeroHigherTerms) {
  const auto dir = test_dir("camera_file");
  CameraModel c = calibrated();
  c.distortion[4] = 0;
  write_opencv(dir / "four.yaml", c, cv::Mat(cv::Vec4d(-0.2, 0.05, 0.001, -0.0005)));
  EXPECT_EQ(read_camera_file(dir / "four.yaml"), c);
  cv::Mat eight = cv::Mat::zeros(8, 1, CV_64F);
  for (int i = 0; i < 5; ++i) eight.at<double>(i) = calibrated().distortion[i];
  write_opencv(dir / "eight.yaml", calibrated(), eight);
  EXPECT_EQ(read_camera_file(dir / "eight.yaml"), calibrated());
  eight.at<double>(5) = 0.3;  // k4: the rational model, which the product does not have
  write_opencv(dir / "rational.yaml", calibrated(), eight);
  EXPECT_EQ(error_of([&] { (void)read_camera_file(dir / "rational.yaml"); }),
            (dir / "rational.yaml").string() +
                ": distortion_coefficients has term 6 = 0.3: only k1, k2, p1, p2, k3 are "
                "supported (the terms beyond must be 0)");
}

TEST(CameraFile, RefusesWhatItCannotUseNamingTheKey) {
  const auto dir = test_dir("camera_file");
  const auto error = [&](const std::string& text) {
    write_text(dir / "bad.yaml", text);
    const std::string e = error_of([&] { (void)read_camera_file(dir / "bad.yaml"); });
    const std::string prefix = (dir / "bad.yaml").string() + ": ";
    return e.rfind(prefix, 0) == 0 ? e.substr(prefix.size()) : e;
  };
  const auto replace = [](std::string text, const std::string& from, const std::string& to) {
    const std::size_t at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return text.replace(at, from.size(), to);
  };
  const std::string ros = kRosYaml;
  EXPECT_EQ(error(replace(ros, "image_width: 1280\n", "")), "image_width is missing");
  EXPECT_EQ(error(replace(ros, "image_height: 720", "image_height: -3")),
            "image_height must be an integer >= 1");
  EXPECT_EQ(error(replace(ros, "  rows: 3\n  cols: 3\n  data: [912.25",
                          "  rows: 2\n  cols: 3\n  data: [912.25")),
            "camera_matrix has 9 numbers in data for 2 rows and 3 cols");
  EXPECT_EQ(error(replace(ros, "data: [912.25, 0,", "data: [912.25, 1.5,")),
            "camera_matrix has a skew of 1.5: only cameras without skew (0) are supported");
  EXPECT_EQ(error(replace(ros, "data: [912.25,", "data: [.nan,")),
            "camera_matrix data[0] must be a finite number");
  EXPECT_EQ(error(replace(ros, "641.75", "1641.75")),
            "camera_matrix has its principal point at (1641.75, 357.125): outside the 1280x720 "
            "image");
  EXPECT_EQ(error(replace(ros, "plumb_bob", "equidistant")),
            "distortion_model is \"equidistant\": only plumb_bob (OpenCV's k1, k2, p1, p2, k3) "
            "is supported");
  EXPECT_EQ(error(replace(ros, "  rows: 1\n  cols: 5", "  rows: 1\n  cols: 3")),
            "distortion_coefficients has 5 numbers in data for 1 rows and 3 cols");
  EXPECT_EQ(error(replace(ros, "camera_matrix:\n  rows: 3", "camera_matrix: [1, 2]\nx:\n  r: 3")),
            "camera_matrix must be a matrix {rows, cols, data}");
  // Not a calibration file at all, and no file.
  EXPECT_NE(error("{{{ not yaml"), "no error");
  EXPECT_EQ(error_of([&] { (void)read_camera_file(dir / "missing.yaml"); }),
            (dir / "missing.yaml").string() + ": no such calibration file");
}

TEST(CameraFile, ConfigTakesItRelativeToTheConfigFile) {
  const auto dir = test_dir("camera_file");
  std::filesystem::create_directories(dir / "cell");
  write_text(dir / "cell" / "ost.yaml", kRosYaml);
  write_text(dir / "cell" / "markerservo.yaml", "camera:\n  calibration_file: ost.yaml\n");
  EXPECT_EQ(load_config(dir / "cell" / "markerservo.yaml").camera, calibrated());
  // The file's values are the config's: they survive a round trip without the file.
  const Config c = load_config(dir / "cell" / "markerservo.yaml");
  EXPECT_EQ(parse_config(to_yaml(c)), c);

  EXPECT_EQ(
      error_of([] { (void)parse_config("camera:\n  calibration_file: ost.yaml\n  fx: 900\n"); }),
      "camera.fx: give either camera.calibration_file or the size, intrinsics and "
      "distortion, not both (the file holds them)");
  const std::string missing = error_of(
      [&] { (void)parse_config("camera:\n  calibration_file: nowhere.yaml\n", "cfg", dir); });
  EXPECT_EQ(missing, "camera.calibration_file: " + (dir / "nowhere.yaml").string() +
                         ": no such calibration file");
}

TEST(CameraModel, ScalesToFramesOfTheSameAspectOnly) {
  const CameraModel c = calibrated();
  const std::optional<CameraModel> half = c.scaled_to(640, 360);
  ASSERT_TRUE(half);
  EXPECT_DOUBLE_EQ(half->fx, c.fx / 2);
  EXPECT_DOUBLE_EQ(half->fy, c.fy / 2);
  EXPECT_DOUBLE_EQ(half->cx, (c.cx + 0.5) / 2 - 0.5);
  EXPECT_DOUBLE_EQ(half->cy, (c.cy + 0.5) / 2 - 0.5);
  EXPECT_EQ(half->distortion, c.distortion);
  // A point projects to the same place in the image, measured in image widths.
  const Eigen::Vector3d p(0.12, -0.05, 0.9);
  EXPECT_NEAR((half->project(p).x() + 0.5) / 640, (c.project(p).x() + 0.5) / 1280, 1e-12);
  EXPECT_NEAR((half->project(p).y() + 0.5) / 360, (c.project(p).y() + 0.5) / 720, 1e-12);
  EXPECT_EQ(c.scaled_to(1280, 720), c);
  // 4:3 from 16:9 is a crop, and 1920x1088 a padded 1080p: no scaling fits either.
  EXPECT_FALSE(c.scaled_to(640, 480));
  EXPECT_FALSE(c.scaled_to(1920, 1088));
  EXPECT_FALSE(c.scaled_to(0, 0));
}

}  // namespace
}  // namespace markerservo
