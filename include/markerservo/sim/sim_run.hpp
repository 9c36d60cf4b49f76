#pragma once

#include <cstdint>
#include <vector>

#include "markerservo/config/config.hpp"
#include "markerservo/core/sink.hpp"
#include "markerservo/robot/sim_arm_sink.hpp"
#include "markerservo/safety/safety_filter.hpp"
#include "markerservo/servo_controller.hpp"

namespace markerservo {

/// What the robot side did over one frame of SimRobotChain::frame().
struct SimRobotFrame {
  int commands = 0;  ///< control periods run (commands sent to the arm)
  int halted = 0;    ///< of them with valid false
  /// The arm's integrations in the frame merged (none: sigma_min infinite): the smallest sigma_min,
  /// the largest damping, the smallest limit scale with its joint, and whether a joint limit
  /// stopped the arm in any of them.
  ArmStep arm;
  Vector6d q_start = Vector6d::Zero();  ///< joint angles before the frame [rad]
  Vector6d q_end = Vector6d::Zero();    ///< joint angles after it [rad]
};

/// The robot side of `markerservo run --sink sim` in simulated time: each frame's controller
/// output into the robot's base axes (ServoController::to_robot: the config's axis map), the
/// safety layer ticking at robot.rate_hz, and every tick's command sent to the simulated arm
/// (a SimArmSink, which holds it until the next). Deterministic; one per run.
class SimRobotChain {
 public:
  /// The chain at time 0 with the dead-man held (`enabled`) or released; throws Error for bad
  /// limits or rate (see SafetyFilter).
  SimRobotChain(const Config& config, SimArm arm, bool enabled = true);

  /// Hands in `out`, the controller's output for a frame captured at t_s [s], and runs every
  /// control period that starts before t_next_s [s]. Precondition: frames in time order.
  SimRobotFrame frame(const ServoController& controller, const ServoOutput& out, double t_s,
                      double t_next_s, std::vector<TwistCommand>* commands = nullptr);

  /// Halts the arm (SimArmSink::stop).
  void stop() { arm_.stop(); }

  /// The arm as a sink: its pose, joints, pose log.
  [[nodiscard]] const SimArmSink& arm() const { return arm_; }

 private:
  SafetyFilter safety_;
  SimArmSink arm_;
  double period_s_;
  std::int64_t ticks_ = 0;       ///< control periods run; the next starts at ticks_ * period_s_
  bool previous_valid_ = false;  ///< the last command sent moved the arm on the next send
};

/// How simulate_run paces the chain.
struct SimRunOptions {
  double fps = 30.0;    ///< frame rate of the detections [1/s]
  bool enabled = true;  ///< the dead-man held for the whole run
  int arm_frame = 0;    ///< arm at this frame, or the first after it with all four markers
};

/// The chain of `markerservo run --sink sim` in simulated time.
struct SimRunResult {
  int arm_frame = -1;                     ///< -1 when no frame showed all four markers
  std::vector<ServoOutput> outputs;       ///< per frame
  std::vector<TwistCommand> commands;     ///< the safety layer's output, one per control period
  std::vector<ToolPoseSample> tool_path;  ///< the simulated arm after each command
  int halted = 0;                         ///< commands with valid false
};

/// Runs the controller on the detections (frame i at i / fps seconds), the safety layer at
/// robot.rate_hz in the same simulated time, and the simulated RV-6S on its commands:
/// deterministic and as fast as the computer allows, for the demo and the tests. Throws
/// Error for a frame rate that is not positive.
[[nodiscard]] SimRunResult simulate_run(const Config& config,
                                        const std::vector<Detection>& detections,
                                        const SimRunOptions& options = {});

}  // namespace markerservo
