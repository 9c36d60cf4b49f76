#pragma once

#include <Eigen/Geometry>
#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "markerservo/core/board.hpp"
#include "markerservo/core/camera.hpp"
#include "markerservo/core/pose.hpp"
#include "markerservo/markers/detection.hpp"
#include "markerservo/synth/scenario.hpp"

namespace markerservo {

/// What a perfect detector would report for one marker in one frame.
struct MarkerTruth {
  Eigen::Vector2d uv{0, 0};  ///< projection of the marker centre, mid-exposure [px]
  double visibility = 0;     ///< fraction of the inner square inside the image and not covered [0..1]
};

/// The ground truth of one synthetic frame.
struct FrameTruth {
  int frame = 0;
  double time = 0;                    ///< mid-exposure time [s]
  std::string phase;                  ///< scenario segment
  Eigen::Isometry3d T_camera_board = Eigen::Isometry3d::Identity();  ///< board pose [m]
  Vector6d displacement = Vector6d::Zero();  ///< from the armed (first) pose, twist convention
  std::array<MarkerTruth, 4> markers;  ///< A..D
  double blur_px = 0;                 ///< largest marker travel during the exposure [px]
};

/// A marker counts as visible, for evaluation, from this fraction of its inner square on.
inline constexpr double kVisibleFraction = 0.75;

/// Ground truth of a frame from the scene at mid-exposure, the armed pose and the blur.
[[nodiscard]] FrameTruth compute_truth(const CameraModel& camera, const BoardModel& board,
                                       const SceneState& mid, const Eigen::Isometry3d& armed,
                                       int frame, double time, double blur_px);

/// What a perfect detector reports for the board at T_camera_board: each centre projected
/// (found when it falls inside the image, else missing) and each size the outer side at that
/// marker's depth [px].
[[nodiscard]] Detection ideal_detection(const CameraModel& camera, const BoardModel& board,
                                        const Eigen::Isometry3d& T_camera_board);

/// Writes the truth CSV: frame,time,phase, board pose (tx..tz [m], qw..qz), displacement
/// (dx..dz [m], rx..rz [rad]), per marker M_u,M_v [px] and M_vis [0..1], blur_px.
void write_truth_csv(const std::filesystem::path& path, const std::vector<FrameTruth>& frames);

/// Reads a truth CSV written by write_truth_csv; throws Error naming the line on bad input.
[[nodiscard]] std::vector<FrameTruth> read_truth_csv(const std::filesystem::path& path);

}  // namespace markerservo
