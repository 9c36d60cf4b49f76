#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <vector>

namespace markerservo {

using Vector6d = Eigen::Matrix<double, 6, 1>;

/// Rotation vector (axis times angle [rad]) of a rotation matrix; the inverse of exp_so3.
[[nodiscard]] Eigen::Vector3d log_so3(const Eigen::Matrix3d& R);

/// Rotation matrix of a rotation vector [rad] (Rodrigues).
[[nodiscard]] Eigen::Matrix3d exp_so3(const Eigen::Vector3d& w);

/// Displacement of the board from its armed pose in the twist convention of the product:
/// (dx, dy, dz) the board centre's translation in camera axes [m], (rx, ry, rz) the rotation
/// vector of R * R_armed^T in camera axes [rad], i.e. about the board centre. Moving the board
/// right gives +dx, away from the camera +dz; a turn about its own centre changes r only.
[[nodiscard]] Vector6d board_displacement(const Eigen::Isometry3d& T_camera_board_armed,
                                          const Eigen::Isometry3d& T_camera_board);

/// The inverse of board_displacement: the pose reached from the armed pose by d.
[[nodiscard]] Eigen::Isometry3d apply_displacement(const Eigen::Isometry3d& T_camera_board_armed,
                                                   const Vector6d& d);

/// The mean of the poses of a board held still, outliers rejected: per axis of the
/// displacement from the first pose, a pose beyond 4 robust standard deviations (1.4826 times
/// the median absolute deviation) of the median, and beyond `linear_floor` [m] or
/// `angular_floor` [rad], is left out; the rest are averaged. std::nullopt when `poses` is
/// empty or fewer than half of them remain.
[[nodiscard]] std::optional<Eigen::Isometry3d> robust_mean_pose(
    const std::vector<Eigen::Isometry3d>& poses, double linear_floor = 0.002,
    double angular_floor = 0.01);

}  // namespace markerservo
