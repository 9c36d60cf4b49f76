#pragma once

#include <Eigen/Core>
#include <array>

#include "markerservo/core/board.hpp"
#include "markerservo/core/camera.hpp"
#include "markerservo/markers/detection.hpp"
#include "markerservo/servo/servo_settings.hpp"

namespace markerservo {

/// The visual features of one frame: each found marker's centre as a point in normalised
/// image coordinates (eq. 4.6: x = (u - c_u) / f_u, y = (v - c_v) / f_v, distortion removed)
/// and its depth from its apparent size. Predicted markers are not measurements and are
/// left out.
struct PointFeatures {
  std::array<bool, 4> valid{};         ///< A..D: measured in this frame
  std::array<Eigen::Vector2d, 4> s{};  ///< normalised coordinates (x, y) [-]
  std::array<double, 4> Z{};           ///< depth along the optical axis [m]

  /// Number of valid points.
  [[nodiscard]] int count() const;

  /// True when marker i is valid here and in `other`.
  [[nodiscard]] bool shared(const PointFeatures& other, int i) const {
    return valid[i] && other.valid[i];
  }
};

/// Depth of a marker [m] from its apparent outer side [px]: Z = sqrt(f_u f_v) * side / size,
/// exact for a marker facing the camera, 1 / sqrt(cos(tilt)) too far for a tilted one
/// (3 % at 20 degrees). Returns 0 for a size that is not positive.
[[nodiscard]] double depth_from_size(double size_px, const CameraModel& camera,
                                     const BoardModel& board);

/// Normalised image coordinates of a pixel, distortion removed (eq. 4.6).
[[nodiscard]] Eigen::Vector2d normalise_pixel(const Eigen::Vector2d& uv, const CameraModel& camera);

/// The features of a detection: found markers only (with a positive size unless the depth
/// is constant), depths as `mode` says; `constant_depth` [m] for DepthMode::constant.
[[nodiscard]] PointFeatures make_features(const Detection& detection, const CameraModel& camera,
                                          const BoardModel& board, DepthMode mode,
                                          double constant_depth = 0.8);

/// Weights w (sum 1, smallest norm) that place the board centre as the affine combination
/// sum w_i m_i = 0 of the marker positions m_i in the board frame, over the markers in
/// `use`. Needs three markers not on a line; returns false otherwise.
bool board_centre_weights(const BoardModel& board, const std::array<bool, 4>& use,
                          std::array<double, 4>& w);

/// The board centre in the camera frame [m], the weighted sum of the features' back-projected
/// points Z (x, y, 1) with the weights of board_centre_weights; false when that has none.
bool board_centre(const PointFeatures& f, const BoardModel& board, Eigen::Vector3d& centre);

}  // namespace markerservo
