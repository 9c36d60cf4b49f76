#include "markerservo/sinks/sink_factory.hpp"

#include <fmt/format.h>

#include <numbers>

#include "markerservo/core/error.hpp"
#include "markerservo/robot/sim_arm.hpp"
#include "markerservo/robot/sim_arm_sink.hpp"

namespace markerservo {

std::string sink_forms() { return "sim"; }

std::unique_ptr<Sink> make_sink(const std::string& spec, const Config& config) {
  if (spec == "sim") {
    Vector6d q_home;
    for (int i = 0; i < 6; ++i) {
      q_home[i] = config.robot.home_deg[static_cast<std::size_t>(i)] * std::numbers::pi / 180.0;
    }
    return std::make_unique<SimArmSink>(SimArm(ArmKinematics::rv6s(), q_home));
  }
  throw Error(fmt::format("--sink = {}: unknown sink; use {}", spec, sink_forms()));
}

}  // namespace markerservo
