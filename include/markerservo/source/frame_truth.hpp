#pragma once

#include <Eigen/Geometry>
#include <array>
#include <string>

#include "markerservo/core/pose.hpp"

namespace markerservo {

// The ground truth a frame source may carry beside its frames (FrameSource::truth). The
// simulation layer's renderer computes it (synth/truth.hpp); a source here only passes it on.

/// What a perfect detector would report for one marker in one frame.
struct MarkerTruth {
  Eigen::Vector2d uv{0, 0};  ///< projection of the marker centre, mid-exposure [px]
  double visibility = 0;  ///< fraction of the inner square inside the image and not covered [0..1]
};

/// The ground truth of one frame: where the board and its markers really were.
struct FrameTruth {
  int frame = 0;
  double time = 0;                                                   ///< mid-exposure time [s]
  std::string phase;                                                 ///< scenario segment
  Eigen::Isometry3d T_camera_board = Eigen::Isometry3d::Identity();  ///< board pose [m]
  Vector6d displacement = Vector6d::Zero();  ///< from the armed (first) pose, twist convention
  std::array<MarkerTruth, 4> markers;        ///< A..D
  double blur_px = 0;                        ///< largest marker travel during the exposure [px]
};

/// A marker counts as visible, for evaluation, from this fraction of its inner square on.
inline constexpr double kVisibleFraction = 0.75;

}  // namespace markerservo
