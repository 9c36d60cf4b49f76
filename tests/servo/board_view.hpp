#pragma once

#include <Eigen/Geometry>
#include <cmath>

#include "markerservo/config/config.hpp"
#include "markerservo/synth/truth.hpp"

namespace markerservo::testing {

/// The board pose the synthetic scenarios arm at: upright, facing the camera, 0.8 m away.
inline Eigen::Isometry3d home_pose() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(0, 0, 0.8);
  return T;
}

/// What a perfect detector reports for the board at T_camera_board.
inline Detection perfect_detection(const Config& config, const Eigen::Isometry3d& T_camera_board) {
  return ideal_detection(config.camera, config.board, T_camera_board);
}

}  // namespace markerservo::testing
