#include "markerservo/sim/sim_run.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "markerservo/core/error.hpp"

namespace markerservo {

SimRobotChain::SimRobotChain(const Config& config, SimArm arm, bool enabled)
    : safety_(config.limits, 1.0 / config.robot.rate_hz),
      arm_(std::move(arm), config.limits),
      period_s_(1.0 / config.robot.rate_hz) {
  safety_.set_enabled(enabled);
}

SimRobotFrame SimRobotChain::frame(const ServoController& controller, const ServoOutput& out,
                                   double t_s, double t_next_s,
                                   std::vector<TwistCommand>* commands) {
  safety_.submit(
      out.valid() ? std::optional<Vector6d>(controller.to_robot(out.twist)) : std::nullopt, t_s,
      t_s);
  SimRobotFrame f;
  f.q_start = arm_.q();
  f.arm.sigma_min = std::numeric_limits<double>::infinity();
  // The control loop's ticks until the next frame.
  // Tick times from their index, and a tick at a frame's time belongs to that frame: a sum of
  // periods would drift by rounding and give a frame three ticks or five instead of four.
  while (static_cast<double>(ticks_) * period_s_ < t_next_s - 1e-9 * period_s_) {
    const TwistCommand c = safety_.step(static_cast<double>(ticks_) * period_s_);
    arm_.send(c);
    if (commands) commands->push_back(c);
    ++f.commands;
    f.halted += c.valid ? 0 : 1;
    // The sink integrated the previous command only if that one was valid.
    const bool integrated = previous_valid_;
    previous_valid_ = c.valid;
    ++ticks_;
    if (!integrated) continue;
    const ArmStep s = arm_.last_step();
    f.arm.sigma_min = std::min(f.arm.sigma_min, s.sigma_min);
    f.arm.damping = std::max(f.arm.damping, s.damping);
    if (s.scale < f.arm.scale) {
      f.arm.scale = s.scale;
      f.arm.limiting_joint = s.limiting_joint;
    }
    f.arm.at_joint_limit = f.arm.at_joint_limit || s.at_joint_limit;
  }
  f.q_end = arm_.q();
  return f;
}

SimRunResult simulate_run(const Config& config, const std::vector<Detection>& detections,
                          const SimRunOptions& options) {
  if (!(options.fps > 0) || !std::isfinite(options.fps)) {
    throw Error("simulated run: the frame rate must be a positive number");
  }
  ServoController controller(config, nullptr);
  const Vector6d q_home = SimArm::joints_from_degrees(config.robot.home_deg);
  SimRobotChain chain(config, SimArm(ArmKinematics::rv6s(), q_home), options.enabled);

  SimRunResult r;
  for (std::size_t i = 0; i < detections.size(); ++i) {
    const double t = static_cast<double>(i) / options.fps;
    if (r.arm_frame < 0 && static_cast<int>(i) >= options.arm_frame &&
        controller.arm(detections[i])) {
      r.arm_frame = static_cast<int>(i);
    }
    const ServoOutput out = controller.update(detections[i]);
    r.outputs.push_back(out);
    const double t_next = static_cast<double>(i + 1) / options.fps;
    r.halted += chain.frame(controller, out, t, t_next, &r.commands).halted;
  }
  chain.stop();
  r.tool_path = chain.arm().pose_log();
  return r;
}

}  // namespace markerservo
