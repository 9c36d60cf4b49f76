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
#include "markerservo/source/frame_truth.hpp"
#include "markerservo/synth/scenario.hpp"

namespace markerservo {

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
