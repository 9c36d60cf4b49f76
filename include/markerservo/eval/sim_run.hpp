#pragma once

#include <vector>

#include "markerservo/config/config.hpp"
#include "markerservo/robot/sim_arm_sink.hpp"
#include "markerservo/servo_controller.hpp"
#include "markerservo/sinks/sink.hpp"

namespace markerservo {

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
