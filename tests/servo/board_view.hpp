#pragma once

#include <Eigen/Geometry>
#include <cmath>

#include "markerservo/config/config.hpp"
#include "markerservo/markers/detection.hpp"

namespace markerservo::testing {

/// The board pose the synthetic scenarios arm at: upright, facing the camera, 0.8 m away.
inline Eigen::Isometry3d home_pose() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(0, 0, 0.8);
  return T;
}

/// What a perfect detector reports for the board at T_camera_board: each centre projected,
/// each size the outer side at that marker's depth.
inline Detection perfect_detection(const Config& config, const Eigen::Isometry3d& T_camera_board) {
  Detection d;
  const auto points = config.board.marker_points();
  const double f = std::sqrt(config.camera.fx * config.camera.fy);
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector3d p = T_camera_board * points[i];
    d.markers[i].status = MarkerStatus::found;
    d.markers[i].uv = config.camera.project(p);
    d.markers[i].size_px = f * config.board.outer_size / p.z();
  }
  return d;
}

}  // namespace markerservo::testing
