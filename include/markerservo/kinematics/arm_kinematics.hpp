#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>

#include "markerservo/core/pose.hpp"

namespace markerservo {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

/// One revolute joint in standard Denavit-Hartenberg form, with its limits:
/// T_(i-1)_i = Rz(q + theta_offset) Tz(d) Tx(a) Rx(alpha).
struct DhJoint {
  double d = 0;             ///< offset along the previous z [m]
  double a = 0;             ///< length along the new x [m]
  double alpha = 0;         ///< twist about the new x [rad]
  double theta_offset = 0;  ///< added to the joint angle q [rad]
  double q_min = 0;         ///< lower position limit [rad]
  double q_max = 0;         ///< upper position limit [rad]
  double q_dot_max = 0;     ///< speed limit [rad/s], > 0
};

/// Forward kinematics and the geometric Jacobian of a 6-axis serial arm with revolute joints.
/// The tool centre point (TCP) is the flange frame moved by T_flange_tool.
class ArmKinematics {
 public:
  /// An arm from its DH table (base to flange) and tool transform. Throws Error when a joint's
  /// limits are not ordered or a speed limit is not > 0.
  explicit ArmKinematics(const std::array<DhJoint, 6>& joints,
                         const Eigen::Isometry3d& T_flange_tool = Eigen::Isometry3d::Identity());

  /// The Mitsubishi RV-6S: standard DH after ARTE (robots/MITSUBISHI/rv-6s), Mitsubishi's
  /// joint limits and speeds, J4 -160..160 deg (docs/simulated-arm.md); optional tool.
  [[nodiscard]] static ArmKinematics rv6s(
      const Eigen::Isometry3d& T_flange_tool = Eigen::Isometry3d::Identity());

  /// The DH table with the limits.
  [[nodiscard]] const std::array<DhJoint, 6>& joints() const { return joints_; }

  /// Flange to tool transform.
  [[nodiscard]] const Eigen::Isometry3d& T_flange_tool() const { return T_flange_tool_; }

  /// Pose of the flange in the base frame at joint angles q [rad].
  [[nodiscard]] Eigen::Isometry3d T_base_flange(const Vector6d& q) const;

  /// Pose of the TCP in the base frame at joint angles q [rad].
  [[nodiscard]] Eigen::Isometry3d T_base_tool(const Vector6d& q) const;

  /// Geometric Jacobian of the TCP in the base frame at q: rows 0-2 map q_dot [rad/s] to the
  /// TCP's linear velocity [m/s], rows 3-5 to the angular velocity [rad/s].
  [[nodiscard]] Matrix6d jacobian(const Vector6d& q) const;

  /// True when every q_i lies within [q_min, q_max].
  [[nodiscard]] bool within_limits(const Vector6d& q) const;

  /// An upper bound on the TCP's distance from the shoulder circle [m]: the circle that the
  /// origin of joint 2 sweeps about the base z axis, at height shoulder_height() and radius
  /// shoulder_radius(). The sum of the rigid lengths from there to the TCP, whatever the joint
  /// angles (0.6955 m for the bare RV-6S: a2 + sqrt(a3^2 + d4^2) + d6).
  [[nodiscard]] double reach() const;

  /// Height of the shoulder circle above the base [m] (d1 + d2 cos(alpha1)).
  [[nodiscard]] double shoulder_height() const;

  /// Radius of the shoulder circle [m] (sqrt(a1^2 + (d2 sin(alpha1))^2)).
  [[nodiscard]] double shoulder_radius() const;

  /// True when `p_base_tool` [m] is finite and no further than reach() + margin_m from the
  /// shoulder circle: a necessary condition for a pose the arm can take (the joint limits may
  /// still exclude it). margin_m [m] >= 0 allows for a tool the controller adds.
  [[nodiscard]] bool within_reach(const Eigen::Vector3d& p_base_tool, double margin_m = 0) const;

 private:
  std::array<DhJoint, 6> joints_;
  Eigen::Isometry3d T_flange_tool_;
};

}  // namespace markerservo
