// Intrinsic calibration from rendered views of a known camera (issue 16, "Known intrinsics"),
// and the views it refuses: not found, blurred, duplicate, too few.
#include <gtest/gtest.h>

#include <algorithm>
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

// 7 x 5 squares of 30 mm with 21 mm codes of OpenCV's DICT_4X4_50: cells of 3.5 mm, about
// 5 px in the rendered views.
const CalibrationTarget kCharuco{TargetPattern::charuco, 4, 6, 0.03, 0.7, ArucoDictionary::d4x4_50};

TEST(CameraCalibration, KnownIntrinsicsFromACharucoBoard) {
  const Recovered r = calibrate_rendered(kCharuco, 12);
  EXPECT_EQ(r.taken, 12);
  expect_known_intrinsics(r.result.camera);
  EXPECT_LT(r.result.rms_px, 0.3);
}

/// The image of each of the target's points at T, through the true camera.
std::vector<cv::Point2f> projected_points(const CalibrationTarget& target,
                                          const Eigen::Isometry3d& T) {
  std::vector<cv::Point2f> uv;
  for (const cv::Point3f& p : target_points(target)) {
    const Eigen::Vector2d q = true_camera().project(T * Eigen::Vector3d(p.x, p.y, p.z));
    uv.emplace_back(static_cast<float>(q.x()), static_cast<float>(q.y()));
  }
  return uv;
}

TEST(CameraCalibration, APartlySeenCharucoBoardGivesTheCornersInView) {
  const CameraModel truth = true_camera();
  const CalibrationViewRenderer renderer(truth, kCharuco, {.supersample = 2});
  Eigen::Isometry3d T = calibration_poses(truth, kCharuco, 1, 3)[0];
  // The first pose (the frame's centre, tilted), pushed right until about a third of the
  // board leaves the frame.
  T.translation().x() += 0.18;
  const std::vector<cv::Point2f> truth_uv = projected_points(kCharuco, T);
  const std::optional<TargetImage> found = find_target(renderer.render(T, 4), kCharuco);
  ASSERT_TRUE(found.has_value());
  const auto inside = static_cast<std::size_t>(
      std::count_if(truth_uv.begin(), truth_uv.end(), [&](const cv::Point2f& p) {
        return p.x > 8 && p.x < static_cast<float>(truth.width - 8) && p.y > 8 &&
               p.y < static_cast<float>(truth.height - 8);
      }));
  ASSERT_LT(inside, truth_uv.size());  // the view really shows only part of it
  // Each corner needs two whole codes beside it: the column of corners at the frame's edge
  // may lack them.
  EXPECT_GE(found->points.size(), inside - static_cast<std::size_t>(kCharuco.rows));
  EXPECT_LE(found->points.size(), inside);
  ASSERT_EQ(found->ids.size(), found->points.size());
  EXPECT_TRUE(std::is_sorted(found->ids.begin(), found->ids.end()));
  for (std::size_t k = 0; k < found->ids.size(); ++k) {
    // Each corner is the one its number says, within a quarter of a pixel (OpenCV's own
    // refinement leaves them half a pixel off).
    const cv::Point2f e = found->points[k] - truth_uv[static_cast<std::size_t>(found->ids[k])];
    EXPECT_LT(std::hypot(e.x, e.y), 0.3)
        << "corner " << found->ids[k] << ": " << e.x << ", " << e.y;
  }
  // The calibrator takes it, and a view of the board's other part, which shares only a few
  // corners with it, moved far, is new.
  CameraCalibrator calibrator(kCharuco);
  EXPECT_EQ(calibrator.add_view(renderer.render(T, 5)).status, ViewStatus::taken);
  T.translation().x() -= 0.36;
  const CalibrationView& other = calibrator.add_view(renderer.render(T, 6));
  EXPECT_EQ(other.status, ViewStatus::taken) << enum_name(other.status);
}

TEST(CameraCalibration, TooLittleOfACharucoBoardIsNotFound) {
  const CameraModel truth = true_camera();
  const CalibrationViewRenderer renderer(truth, kCharuco, {.supersample = 2});
  Eigen::Isometry3d T = calibration_poses(truth, kCharuco, 1, 3)[0];
  T.translation().x() += 0.28;  // one column of corners left in view
  EXPECT_FALSE(find_target(renderer.render(T, 4), kCharuco).has_value());
  // Another board's codes (a dictionary of other bits) are not this board's.
  CalibrationTarget other = kCharuco;
  other.dictionary = ArucoDictionary::d5x5_50;
  EXPECT_FALSE(find_target(CalibrationViewRenderer(truth, other, {.supersample = 2})
                               .render(calibration_poses(truth, other, 1, 3)[0]),
                           kCharuco)
                   .has_value());
}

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
  EXPECT_EQ(test::error_of([] {
              check_target({TargetPattern::charuco, 5, 6, 0.03});
            }),
            "rows = 5: must be even for a ChArUco target (an odd number of lines of squares down "
            "it); OpenCV 4.6 lays out a board with an even number of them unlike its earlier "
            "versions and other tools");
  EXPECT_EQ(test::error_of([] {
              check_target({TargetPattern::charuco, 4, 6, 0.03, 0.95});
            }),
            "marker_ratio = 0.95: must be a number in [0.3, 0.9]");
  EXPECT_EQ(test::error_of([] {
              check_target({TargetPattern::charuco, 10, 12, 0.02, 0.7, ArucoDictionary::d4x4_50});
            }),
            "dictionary = 4x4_50: holds 50 codes, fewer than the 71 white squares of 13 x 11 "
            "squares");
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
