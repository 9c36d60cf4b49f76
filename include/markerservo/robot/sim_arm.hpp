#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "markerservo/core/pose.hpp"
#include "markerservo/robot/arm_kinematics.hpp"

namespace markerservo {

/// Tuning of resolved-rate control (damped least squares).
struct ResolvedRateOptions {
  /// Smallest singular value of J below which damping starts [mixed: m, 1]. On the RV-6S
  /// about 9 deg of q5 from the wrist singularity (sigma_min ~ 0.33 q5) and about 20 deg of
  /// q3 from the stretched elbow (q3 = -72.4 deg).
  double singular_threshold = 0.05;
  double damping_max = 0.05;     ///< damping lambda at a singularity (sigma_min = 0) [same units]
  double max_substep_s = 0.002;  ///< longest integration step inside SimArm::step() [s]
};

/// Joint velocities for a tool twist by damped least squares:
/// q_dot = sum_i sigma_i / (sigma_i^2 + lambda^2) v_i u_i^T twist, with lambda = 0 while the
/// smallest singular value sigma_min >= singular_threshold and
/// lambda^2 = damping_max^2 (1 - (sigma_min / singular_threshold)^2) below it (Nakamura and
/// Hanafusa; Chiaverini): exact tracking away from singularities, |q_dot| <= |twist| /
/// (2 lambda) at them. `twist`: vx vy vz [m/s], wx wy wz [rad/s] of the TCP, base frame.
struct DampedSolution {
  Vector6d q_dot = Vector6d::Zero();  ///< joint velocities [rad/s]
  double sigma_min = 0;               ///< smallest singular value of J
  double damping = 0;                 ///< lambda used
};

/// See DampedSolution. Precondition: J and twist finite.
[[nodiscard]] DampedSolution damped_least_squares(const Matrix6d& J, const Vector6d& twist,
                                                  const ResolvedRateOptions& options);

/// What one SimArm::step() did.
struct ArmStep {
  double sigma_min = 0;     ///< smallest singular value of J met during the step
  double damping = 0;       ///< largest damping lambda used during the step
  double scale = 1;         ///< smallest factor applied to q_dot by the speed and position limits
  int limiting_joint = -1;  ///< joint (0-based) that set `scale` when < 1, else -1
  bool at_joint_limit = false;  ///< a joint reached a position limit and stopped the arm
};

/// A simulated 6-axis arm under resolved-rate control: state q, integrated by step().
/// Joint speed limits and position limits scale the whole q_dot vector, so the tool keeps
/// the commanded direction: slower, never sideways. A joint at a position limit that the
/// command would push further stops the whole arm there (it never passes the limit); a
/// command that moves it away is followed.
class SimArm {
 public:
  /// An arm at joint angles q_home [rad] (within the limits, else throws Error), with the
  /// camera mounted on the flange at T_flange_camera (eye-in-hand; identity by default).
  SimArm(ArmKinematics kinematics, const Vector6d& q_home, const ResolvedRateOptions& options = {},
         const Eigen::Isometry3d& T_flange_camera = Eigen::Isometry3d::Identity());

  /// The RV-6S's default home [rad]: (0, 0, 45, 0, 45, 0) deg, upper arm upright, forearm
  /// 45 deg down, tool pointing straight down at (0.379, 0, 0.393) m; q5 = 45 deg is far
  /// from the wrist singularity (q5 = 0), the wrist centre far from the J1 axis and the
  /// elbow bent (README.md, "Simulated arm").
  [[nodiscard]] static Vector6d rv6s_home();

  /// Joint angles [rad] from degrees, J1..J6, e.g. robot.home_deg.
  [[nodiscard]] static Vector6d joints_from_degrees(const std::array<double, 6>& degrees);

  /// Integrates the arm over dt [s] (in [0, 60]) following `twist_base` (vx vy vz [m/s],
  /// wx wy wz [rad/s] of the TCP in the base frame), in substeps of at most
  /// options.max_substep_s. A non-finite twist or dt is a broken contract: throws Error.
  ArmStep step(const Vector6d& twist_base, double dt);

  /// Moves the arm to q [rad] at once (within the limits, else throws Error).
  void set_q(const Vector6d& q);

  /// Joint angles [rad].
  [[nodiscard]] const Vector6d& q() const { return q_; }

  /// Joint velocities of the last substep [rad/s]; zero after a step with a zero twist.
  [[nodiscard]] const Vector6d& q_dot() const { return q_dot_; }

  /// T_base_tool: the TCP pose in the base frame [m].
  [[nodiscard]] Eigen::Isometry3d tool_pose() const;

  /// T_base_camera = T_base_flange * T_flange_camera [m].
  [[nodiscard]] Eigen::Isometry3d camera_pose() const;

  /// The kinematic model.
  [[nodiscard]] const ArmKinematics& kinematics() const { return kinematics_; }

  /// The flange-mounted camera's transform.
  [[nodiscard]] const Eigen::Isometry3d& T_flange_camera() const { return T_flange_camera_; }

 private:
  ArmKinematics kinematics_;
  ResolvedRateOptions options_;
  Eigen::Isometry3d T_flange_camera_;
  Vector6d q_;
  Vector6d q_dot_ = Vector6d::Zero();
};

}  // namespace markerservo
