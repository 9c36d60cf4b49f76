#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <mutex>
#include <string>
#include <vector>

#include "markerservo/core/sink.hpp"
#include "markerservo/robot/sim_arm.hpp"
#include "markerservo/safety/limits_settings.hpp"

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
/// previous command's twist over the time between the two commands (their time_s: the
/// control loop's steady clock in a run, simulated time in SimRobotChain), at most max_hold_s,
/// then takes the new command, its twist first cut to limits.linear_speed and
/// limits.angular_speed. So the tool never moves faster than the limits in the commands' own
/// time, whatever the sender. An invalid command (or a non-finite twist) halts the arm from
/// its time on. Thread-safe: the control loop sends while another thread reads the pose.
class SimArmSink : public Sink {
 public:
  /// Wraps `arm` with the speed limits in force; a command is held for at most `max_hold_s`
  /// [s] (> 0; default 0.1 s, like a controller's communication timeout), so a silent sender
  /// cannot keep the arm moving. The pose log keeps at most `max_log_samples` (>= 2) entries
  /// (see pose_log()). Throws Error for limits that are not finite and > 0 or a bad hold.
  SimArmSink(SimArm arm, const LimitsSettings& limits, double max_hold_s = 0.1,
             std::size_t max_log_samples = 65536);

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

  /// The TCP pose after the commands, in order, for plots of a run: one entry per send()
  /// until max_log_samples, then decimated (every 2nd, 4th, ... command from the first, the
  /// spacing doubling each time the log fills), so a long run keeps its whole span in bounded
  /// memory (72 bytes a sample). The pose after the last command is always the last entry.
  [[nodiscard]] std::vector<ToolPoseSample> pose_log() const;

  /// Path length of the TCP over every command, not only the logged ones [m].
  [[nodiscard]] double travelled_m() const;

  /// What the last integration did (limits, damping).
  [[nodiscard]] ArmStep last_step() const;

  /// Number of commands taken (send() calls before stop()), logged or not.
  [[nodiscard]] std::size_t commands() const;

 private:
  mutable std::mutex mutex_;
  SimArm arm_;
  LimitsSettings limits_;
  double max_hold_s_;
  std::size_t max_log_;
  bool stopped_ = false;
  bool has_previous_ = false;
  TwistCommand previous_;
  ArmStep last_step_;
  std::vector<ToolPoseSample> log_;  // commands 0, stride_, 2 stride_, ...
  std::size_t stride_ = 1;
  std::size_t commands_ = 0;
  ToolPoseSample latest_;
  double travelled_m_ = 0;
};

}  // namespace markerservo
