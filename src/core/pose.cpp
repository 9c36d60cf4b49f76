#include "markerservo/core/pose.hpp"

#include <algorithm>
#include <cmath>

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

std::optional<Eigen::Isometry3d> robust_mean_pose(const std::vector<Eigen::Isometry3d>& poses,
                                                  double linear_floor, double angular_floor) {
  if (poses.empty()) return std::nullopt;
  const std::size_t n = poses.size();
  std::vector<Vector6d> d;
  for (const Eigen::Isometry3d& T : poses) d.push_back(board_displacement(poses.front(), T));
  const auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  // Per axis the median and a robust spread (1.4826 MAD, a standard deviation for normal
  // noise): a frame beyond 4 of them on some axis, and beyond the floor, is an outlier.
  Vector6d med, limit;
  for (int a = 0; a < 6; ++a) {
    std::vector<double> v, dev;
    for (const Vector6d& x : d) v.push_back(x[a]);
    med[a] = median(v);
    for (const Vector6d& x : d) dev.push_back(std::abs(x[a] - med[a]));
    limit[a] = std::max(4 * 1.4826 * median(dev), a < 3 ? linear_floor : angular_floor);
  }
  Vector6d sum = Vector6d::Zero();
  std::size_t kept = 0;
  for (const Vector6d& x : d) {
    if (((x - med).cwiseAbs().array() <= limit.array()).all()) {
      sum += x;
      ++kept;
    }
  }
  if (2 * kept < n) return std::nullopt;
  return apply_displacement(poses.front(), sum / static_cast<double>(kept));
}

}  // namespace markerservo
