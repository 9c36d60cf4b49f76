#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <opencv2/core.hpp>
#include <vector>

#include "markerservo/core/camera.hpp"
#include "markerservo/core/camera_calibration.hpp"

namespace markerservo {

/// How calibration views are rendered.
struct CalibrationRenderOptions {
  int supersample = 3;      ///< rays per pixel along each axis, 1..8 [-]
  double noise_grey = 1.5;  ///< sensor noise, one standard deviation [grey levels of 255]
  double blur_px = 0;       ///< Gaussian blur of the whole view, sigma [px]; 0 for none
};

/// Poses of the target for `count` views that a calibration can use: spread over the frame
/// (its centre, corners and edges in turn), tilted up to about 35 degrees, the target about
/// half the frame wide and whole inside it with a margin. Seeded: same seed, same poses.
/// T_camera_target maps the target's frame (target_points) into the camera frame [m].
[[nodiscard]] std::vector<Eigen::Isometry3d> calibration_poses(const CameraModel& camera,
                                                               const CalibrationTarget& target,
                                                               int count, std::uint64_t seed = 1);

/// Renders the target printed on a white sheet (a margin of 1.5 spacings around its points)
/// in front of a grey wall, seen by `camera` with its distortion: every subsample's ray is
/// traced back through the distortion (OpenCV's model, inverted by fixed-point iteration) to
/// the target's plane. A grey BGR 8-bit image of the camera's size.
class CalibrationViewRenderer {
 public:
  /// Throws Error naming the key for a bad target or supersample.
  CalibrationViewRenderer(const CameraModel& camera, const CalibrationTarget& target,
                          const CalibrationRenderOptions& options = {});

  /// The view of the target at `T_camera_target`; `seed` draws its noise.
  [[nodiscard]] cv::Mat render(const Eigen::Isometry3d& T_camera_target,
                               std::uint64_t seed = 1) const;

 private:
  CameraModel camera_;
  CalibrationTarget target_;
  CalibrationRenderOptions options_;
  std::vector<cv::Point2d> rays_;  // normalised undistorted coordinates of the pixels' corners
};

/// Renders `count` views (calibration_poses) into `folder` as view_000.png, view_001.png, ...
/// and returns their paths. Throws Failure naming the folder or file that cannot be written.
std::vector<std::filesystem::path> write_calibration_views(
    const CameraModel& camera, const CalibrationTarget& target, int count,
    const std::filesystem::path& folder, std::uint64_t seed = 1,
    const CalibrationRenderOptions& options = {});

}  // namespace markerservo
