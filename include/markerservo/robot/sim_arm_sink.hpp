#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <mutex>
#include <string>
#include <vector>

#include "markerservo/robot/sim_arm.hpp"
#include "markerservo/sinks/sink.hpp"

namespace markerservo {

/// One entry of the simulated arm's pose log (for plots).
struct ToolPoseSample {
  double time_s = 0;                                      ///< command time [s]
  Eigen::Vector3d p_base_tool = Eigen::Vector3d::Zero();  ///< TCP position, base frame [m]
  Eigen::Quaterniond q_base_tool = Eigen::Quaterniond::Identity();  ///< TCP orientation
  bool valid = false;  ///< the command received at this time let the arm move
};

/// The built-in simulated robot as a Sink. Each command is held until the next one (as a
/// robot controller holds its last set-point): send() first integrates the arm with the
/// previous command's twist over the time between the two commands, at most max_hold_s, then
/// takes the new command. An invalid command (or a non-finite twist) halts the arm from its
/// time on. Thread-safe: the control loop sends while another thread reads the pose.
class SimArmSink : public Sink {
 public:
  /// Wraps `arm`; a command is held for at most `max_hold_s` [s] (> 0; default 0.1 s, like a
  /// controller's communication timeout), so a silent sender cannot keep the arm moving.
  explicit SimArmSink(SimArm arm, double max_hold_s = 0.1);

  /// "sim".
  [[nodiscard]] std::string name() const override { return "sim"; }

  /// Integrates the previous command up to command.time_s and takes this one (see class).
  void send(const TwistCommand& command) override;

  /// Halts the arm; later send() calls do nothing. Idempotent.
  void stop() override;

  /// Joint angles [rad].
  [[nodiscard]] Vector6d q() const;

  /// T_base_tool [m].
  [[nodiscard]] Eigen::Isometry3d tool_pose() const;

  /// T_base_camera, the flange camera's pose [m].
  [[nodiscard]] Eigen::Isometry3d camera_pose() const;

  /// A copy of the arm's state.
  [[nodiscard]] SimArm arm() const;

  /// The TCP pose after each command, in order: one entry per send(), about 0.4 MB per
  /// minute at 100 Hz (kept whole, for plots of a run).
  [[nodiscard]] std::vector<ToolPoseSample> pose_log() const;

  /// What the last integration did (limits, damping).
  [[nodiscard]] ArmStep last_step() const;

  /// Number of commands taken (send() calls before stop()).
  [[nodiscard]] std::size_t commands() const;

 private:
  mutable std::mutex mutex_;
  SimArm arm_;
  double max_hold_s_;
  bool stopped_ = false;
  bool has_previous_ = false;
  TwistCommand previous_;
  ArmStep last_step_;
  std::vector<ToolPoseSample> log_;
};

}  // namespace markerservo
