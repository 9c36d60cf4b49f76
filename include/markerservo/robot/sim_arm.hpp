#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "markerservo/core/pose.hpp"
#include "markerservo/kinematics/arm_kinematics.hpp"

namespace markerservo {

/// Tuning of resolved-rate control (damped least squares).
struct ResolvedRateOptions {
  /// Smallest singular value of J below which damping starts [mixed: m, 1]. On the RV-6S
  /// about 9 deg of q5 from the wrist singularity (sigma_min ~ 0.33 q5) and about 20 deg of
  /// q3 from the stretched elbow (q3 = -72.4 deg).
  double singular_threshold = 0.05;
  /// Damping lambda at a singularity (sigma_min = 0) [same units]. A numerical floor, not a
  /// brake: near a singularity the joint speed limits bound the motion (one factor for the
  /// whole vector), so the arm turns its wrist round the wrist singularity, J4 and J6 at their
  /// speed limits and the tool slowed, instead of leaving out the part of the twist it cannot
  /// follow and being dragged into the singularity (with 0.05, the value before, the wrist
  /// went through J5 = 0 and came out in the other configuration).
  double damping_max = 0.002;
  double max_substep_s = 0.002;  ///< longest integration step inside SimArm::step() [s]
  /// Keep the arm's configuration, as a robot controller keeps its configuration flags
  /// (Mitsubishi's ABOVE / BELOW and NONFLIP / FLIP) in a Cartesian motion: SimArm::step()
  /// never carries J5 through the wrist singularity J5 = 0, nor J3 through the stretched
  /// elbow, it stops there as at a position limit.
  bool keep_configuration = true;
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
/// command that moves it away is followed. With options.keep_configuration (the default) the
/// arm keeps the configuration it was put in (constructor, set_q): the side of the stretched
/// elbow J3 is on and the side of the wrist singularity J5 = 0, each held like a position
/// limit, so a Cartesian motion never flips the elbow or the wrist, as a robot controller
/// keeps its configuration flags. An arm put exactly on one takes the side it leaves it to.
class SimArm {
 public:
  /// An arm at joint angles q_home [rad] (within the limits, else throws Error), with the
  /// camera mounted on the flange at T_flange_camera (eye-in-hand; identity by default).
  SimArm(ArmKinematics kinematics, const Vector6d& q_home, const ResolvedRateOptions& options = {},
         const Eigen::Isometry3d& T_flange_camera = Eigen::Isometry3d::Identity());

  /// The RV-6S's default home [rad]: (0, 0, 45, 0, 45, 0) deg, upper arm upright, forearm
  /// 45 deg down, tool pointing straight down at (0.379, 0, 0.393) m; q5 = 45 deg is far
  /// from the wrist singularity (q5 = 0), the wrist centre far from the J1 axis and the
  /// elbow bent (docs/simulated-arm.md).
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
  double q3_stretched_;  ///< J3 of the stretched elbow [rad]
  int elbow_side_ = 0;   ///< side of q3_stretched_ J3 is kept on; 0 not yet (on it)
  int wrist_side_ = 0;   ///< side of J5 = 0 J5 is kept on; 0 not yet (on it)
};

}  // namespace markerservo
