#include "markerservo/eval/sim_run.hpp"

#include <cmath>

#include "markerservo/core/error.hpp"
#include "markerservo/safety/safety_filter.hpp"

namespace markerservo {

SimRunResult simulate_run(const Config& config, const std::vector<Detection>& detections,
                          const SimRunOptions& options) {
  if (!(options.fps > 0) || !std::isfinite(options.fps)) {
    throw Error("simulated run: the frame rate must be a positive number");
  }
  ServoController controller(config, nullptr);
  const double period = 1.0 / config.robot.rate_hz;
  SafetyFilter safety(config.limits, period);
  safety.set_enabled(options.enabled);
  const Vector6d q_home = SimArm::joints_from_degrees(config.robot.home_deg);
  SimArmSink arm(SimArm(ArmKinematics::rv6s(), q_home));

  SimRunResult r;
  double next_tick = 0;
  for (std::size_t i = 0; i < detections.size(); ++i) {
    const double t = static_cast<double>(i) / options.fps;
    if (r.arm_frame < 0 && static_cast<int>(i) >= options.arm_frame &&
        controller.arm(detections[i])) {
      r.arm_frame = static_cast<int>(i);
    }
    const ServoOutput out = controller.update(detections[i]);
    r.outputs.push_back(out);
    safety.submit(
        out.valid() ? std::optional<Vector6d>(controller.to_robot(out.twist)) : std::nullopt, t, t);
    // The control loop's ticks until the next frame.
    const double t_next = static_cast<double>(i + 1) / options.fps;
    while (next_tick < t_next) {
      const TwistCommand c = safety.step(next_tick);
      arm.send(c);
      r.commands.push_back(c);
      r.halted += c.valid ? 0 : 1;
      next_tick += period;
    }
  }
  arm.stop();
  r.tool_path = arm.pose_log();
  return r;
}

}  // namespace markerservo
