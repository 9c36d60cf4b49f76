#pragma once

#include <array>

namespace markerservo {

/// The robot side, the `robot` section: the control loop's rate (for every sink) and the
/// simulated arm's home pose (within ArmKinematics::rv6s()'s joint limits).
struct RobotSettings {
  double rate_hz = 100.0;  ///< control loop rate, commands per second to every sink [Hz]
  /// Home joint angles of the simulated RV-6S, J1..J6 [deg], within its joint limits.
  std::array<double, 6> home_deg{0, 0, 45, 0, 45, 0};
  bool operator==(const RobotSettings&) const = default;
};

}  // namespace markerservo
