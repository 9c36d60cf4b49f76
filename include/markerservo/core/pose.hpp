#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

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

}  // namespace markerservo
