#include "markerservo/core/pose.hpp"

namespace markerservo {

Eigen::Vector3d log_so3(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.axis() * aa.angle();
}

Eigen::Matrix3d exp_so3(const Eigen::Vector3d& w) {
  const double angle = w.norm();
  if (angle < 1e-12) {
    return Eigen::Matrix3d::Identity();
  }
  return Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
}

Vector6d board_displacement(const Eigen::Isometry3d& T_camera_board_armed,
                            const Eigen::Isometry3d& T_camera_board) {
  Vector6d d;
  d.head<3>() = T_camera_board.translation() - T_camera_board_armed.translation();
  d.tail<3>() = log_so3(T_camera_board.linear() * T_camera_board_armed.linear().transpose());
  return d;
}

Eigen::Isometry3d apply_displacement(const Eigen::Isometry3d& T_camera_board_armed,
                                     const Vector6d& d) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = exp_so3(d.tail<3>()) * T_camera_board_armed.linear();
  T.translation() = T_camera_board_armed.translation() + d.head<3>();
  return T;
}

}  // namespace markerservo
