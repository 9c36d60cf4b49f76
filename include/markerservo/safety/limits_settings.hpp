#pragma once

namespace markerservo {

/// Limits enforced by the safety layer between the control law and every sink: the `limits`
/// section (SafetyFilter, ControlLoop, and the sinks that scale by the limits).
struct LimitsSettings {
  double linear_speed = 0.25;  ///< maximum linear speed [m/s]
  double angular_speed = 0.5;  ///< maximum angular speed [rad/s]
  double linear_accel = 1.0;   ///< maximum linear acceleration [m/s^2]
  double angular_accel = 2.0;  ///< maximum angular acceleration [rad/s^2]
  double watchdog_ms = 100.0;  ///< stale frame or twist age that halts every sink [ms]
  bool operator==(const LimitsSettings&) const = default;
};

}  // namespace markerservo
