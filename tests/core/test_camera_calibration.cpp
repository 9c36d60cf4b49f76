// Intrinsic calibration from rendered views of a known camera (issue 16, "Known intrinsics"),
// and the views it refuses: not found, blurred, duplicate, too few.
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "markerservo/core/camera_calibration.hpp"
#include "markerservo/core/error.hpp"
#include "markerservo/synth/calibration_views.hpp"
#include "support/error_of.hpp"

namespace markerservo {
namespace {

/// The truth: not square pixels, the principal point off the centre, k1 = -0.2 (barrel).
CameraModel true_camera() {
  CameraModel c;
  c.width = 640;
  c.height = 480;
  c.fx = 600.0;
  c.fy = 606.0;
  c.cx = 324.5;
  c.cy = 236.0;
  c.distortion = {-0.2, 0, 0, 0, 0};
  return c;
}

struct Recovered {
  CameraCalibration result;
  int taken = 0;
};

Recovered calibrate_rendered(const CalibrationTarget& target, int views) {
  const CameraModel truth = true_camera();
  // Two rays per pixel along each axis: enough for sub-pixel edges, and quick under the
  // sanitizers.
  const CalibrationViewRenderer renderer(truth, target, {.supersample = 2});
  CameraCalibrator calibrator(target);
  int k = 0;
  for (const Eigen::Isometry3d& T : calibration_poses(truth, target, views, 7)) {
    const CalibrationView& v = calibrator.add_view(renderer.render(T, 100 + k++));
    EXPECT_EQ(v.status, ViewStatus::taken)
        << "view " << v.index << ": " << enum_name(v.status) << ", edge " << v.edge_width_px
        << " px, shift " << v.shift_px << " px";
  }
  std::optional<CameraCalibration> result = calibrator.calibrate();
  if (!result) throw Error("no calibration");
  EXPECT_TRUE(calibrator.accepted(*result)) << "rms " << result->rms_px;
  return {*result, calibrator.taken()};
}

void expect_known_intrinsics(const CameraModel& c) {
  const CameraModel truth = true_camera();
  EXPECT_NEAR(c.fx, truth.fx, 0.005 * truth.fx);
  EXPECT_NEAR(c.fy, truth.fy, 0.005 * truth.fy);
  EXPECT_NEAR(c.cx, truth.cx, 2.0);
  EXPECT_NEAR(c.cy, truth.cy, 2.0);
  EXPECT_NEAR(c.distortion[0], truth.distortion[0], 0.02);
  EXPECT_EQ(c.width, truth.width);
  EXPECT_EQ(c.height, truth.height);
}

TEST(CameraCalibration, KnownIntrinsicsFromAChessboard) {
  const CalibrationTarget target{TargetPattern::chessboard, 6, 9, 0.025};
  const Recovered r = calibrate_rendered(target, 9);
  EXPECT_EQ(r.taken, 9);
  expect_known_intrinsics(r.result.camera);
  EXPECT_LT(r.result.rms_px, 0.3);
  ASSERT_EQ(r.result.view_rms_px.size(), 9U);
}

TEST(CameraCalibration, KnownIntrinsicsFromACircleGrid) {
  const CalibrationTarget target{TargetPattern::circles, 5, 7, 0.03};
  const Recovered r = calibrate_rendered(target, 9);
  EXPECT_EQ(r.taken, 9);
  expect_known_intrinsics(r.result.camera);
}

TEST(CameraCalibration, KnownIntrinsicsFromAnAsymmetricCircleGrid) {
  const CalibrationTarget target{TargetPattern::asymmetric_circles, 7, 4, 0.02};
  const Recovered r = calibrate_rendered(target, 9);
  expect_known_intrinsics(r.result.camera);
}

const CalibrationTarget kChessboard{TargetPattern::chessboard, 6, 9, 0.025};

TEST(CameraCalibration, ABlurredViewIsRejected) {
  const CameraModel truth = true_camera();
  const std::vector<Eigen::Isometry3d> poses = calibration_poses(truth, kChessboard, 2, 3);
  CalibrationRenderOptions blurred;
  blurred.blur_px = 2.5;
  CameraCalibrator calibrator(kChessboard);
  const CalibrationView& sharp =
      calibrator.add_view(CalibrationViewRenderer(truth, kChessboard).render(poses[0]));
  EXPECT_EQ(sharp.status, ViewStatus::taken);
  EXPECT_LT(sharp.edge_width_px, 3.0);
  // Found all the same (OpenCV finds a blurred chessboard), but its edges are 2.5 sigma wide.
  const CalibrationView& soft =
      calibrator.add_view(CalibrationViewRenderer(truth, kChessboard, blurred).render(poses[1]));
  EXPECT_EQ(soft.status, ViewStatus::blurred) << enum_name(soft.status);
  EXPECT_GT(soft.edge_width_px, calibrator.options().max_edge_width_px);
  // sigma sqrt(2 pi) across the edge, up to sqrt(2) more along the least sharp direction.
  EXPECT_GT(soft.edge_width_px, 2.5 * std::sqrt(2 * 3.14159265));
  EXPECT_LT(soft.edge_width_px, 1.5 * 2.5 * std::sqrt(2 * 3.14159265));
  EXPECT_EQ(calibrator.taken(), 1);
}

TEST(CameraCalibration, ADuplicateViewIsRejected) {
  const CameraModel truth = true_camera();
  const CalibrationViewRenderer renderer(truth, kChessboard, {.supersample = 2});
  const std::vector<Eigen::Isometry3d> poses = calibration_poses(truth, kChessboard, 2, 3);
  CameraCalibrator calibrator(kChessboard);
  EXPECT_EQ(calibrator.add_view(renderer.render(poses[0], 1)).status, ViewStatus::taken);
  EXPECT_EQ(calibrator.add_view(renderer.render(poses[1], 2)).status, ViewStatus::taken);
  // The first pose again, moved 2 mm at about 0.3 m (4 px), with other noise.
  Eigen::Isometry3d again = poses[0];
  again.translation().x() += 0.002;
  const CalibrationView& v = calibrator.add_view(renderer.render(again, 3));
  EXPECT_EQ(v.status, ViewStatus::duplicate) << enum_name(v.status);
  EXPECT_EQ(v.nearest, 0);
  EXPECT_GT(v.shift_px, 0.5);
  EXPECT_LT(v.shift_px, calibrator.options().min_shift_px);
  // Moved 3 cm it is a new view.
  again.translation().x() += 0.03;
  EXPECT_EQ(calibrator.add_view(renderer.render(again, 4)).status, ViewStatus::taken);
  EXPECT_EQ(calibrator.taken(), 3);
}

TEST(CameraCalibration, FewerThanThreeViewsAreRefused) {
  const CameraModel truth = true_camera();
  const CalibrationViewRenderer renderer(truth, kChessboard, {.supersample = 2});
  const std::vector<Eigen::Isometry3d> poses = calibration_poses(truth, kChessboard, 3, 5);
  CameraCalibrator calibrator(kChessboard);
  EXPECT_EQ(calibrator.add_view(renderer.render(poses[0])).status, ViewStatus::taken);
  EXPECT_EQ(calibrator.add_view(renderer.render(poses[1])).status, ViewStatus::taken);
  // No target, a 1x1 image, another size: views not taken, and no exception.
  EXPECT_EQ(calibrator.add_view(cv::Mat(480, 640, CV_8UC3, cv::Scalar(128, 128, 128))).status,
            ViewStatus::not_found);
  EXPECT_EQ(calibrator.add_view(cv::Mat(320, 240, CV_8UC3, cv::Scalar(0, 0, 0))).status,
            ViewStatus::wrong_size);
  EXPECT_EQ(calibrator.add_view(cv::Mat()).status, ViewStatus::not_found);
  EXPECT_FALSE(calibrator.calibrate().has_value());
  EXPECT_EQ(calibrator.add_view(renderer.render(poses[2])).status, ViewStatus::taken);
  EXPECT_TRUE(calibrator.calibrate().has_value());
  // A 1x1 image first does not set the size the views must have.
  CameraCalibrator tiny(kChessboard);
  EXPECT_EQ(tiny.add_view(cv::Mat(1, 1, CV_8UC3, cv::Scalar(0, 0, 0))).status,
            ViewStatus::not_found);
  EXPECT_EQ(tiny.add_view(renderer.render(poses[0])).status, ViewStatus::taken);
  EXPECT_EQ(tiny.image_size(), cv::Size(640, 480));
}

TEST(CameraCalibration, TheRmsThresholdJudgesTheResult) {
  const CameraModel truth = true_camera();
  const CalibrationViewRenderer renderer(truth, kChessboard, {.supersample = 2});
  CameraCalibrationOptions strict;
  strict.max_rms_px = 0.01;  // below what sub-pixel corners reach
  CameraCalibrator calibrator(kChessboard, strict);
  for (const Eigen::Isometry3d& T : calibration_poses(truth, kChessboard, 4, 9)) {
    static_cast<void>(calibrator.add_view(renderer.render(T)));
  }
  const std::optional<CameraCalibration> result = calibrator.calibrate();
  ASSERT_TRUE(result.has_value());
  EXPECT_GT(result->rms_px, 0.01);
  EXPECT_FALSE(calibrator.accepted(*result));
  ASSERT_EQ(result->view_rms_px.size(), 4U);
  for (double rms : result->view_rms_px) EXPECT_LT(rms, 0.5);
}

TEST(CameraCalibration, BadTargetsAndOptionsNameTheKey) {
  EXPECT_EQ(test::error_of([] {
              check_target({TargetPattern::chessboard, 1, 9, 0.025});
            }),
            "rows = 1: must be an integer in [2, 50]");
  EXPECT_EQ(test::error_of([] {
              check_target({TargetPattern::circles, 4, 51, 0.025});
            }),
            "columns = 51: must be an integer in [2, 50]");
  EXPECT_EQ(test::error_of([] {
              check_target({TargetPattern::asymmetric_circles, 2, 4, 0.02});
            }),
            "rows = 2: must be an integer in [3, 50]");
  EXPECT_EQ(test::error_of([] {
              check_target({TargetPattern::chessboard, 6, 9, 0});
            }),
            "spacing = 0: must be a number in [0.001, 1] m");
  CameraCalibrationOptions o;
  o.max_rms_px = 0;
  EXPECT_EQ(test::error_of([&] { check_calibration_options(o); }),
            "max_rms_px = 0: must be a number > 0");
}

TEST(CameraCalibration, AsymmetricTargetPointsFollowOpenCvsLayout) {
  const std::vector<cv::Point3f> p =
      target_points({TargetPattern::asymmetric_circles, 3, 2, 0.01F});
  ASSERT_EQ(p.size(), 6U);
  EXPECT_FLOAT_EQ(p[1].x, 0.02F);  // a row's dots two spacings apart
  EXPECT_FLOAT_EQ(p[2].x, 0.01F);  // the second row shifted by one
  EXPECT_FLOAT_EQ(p[2].y, 0.01F);
  EXPECT_FLOAT_EQ(p[4].x, 0.0F);
}

}  // namespace
}  // namespace markerservo
