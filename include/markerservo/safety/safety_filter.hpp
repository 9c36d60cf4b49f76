#pragma once

#include <cstdint>
#include <limits>
#include <optional>
#include <string_view>

#include "markerservo/core/pose.hpp"
#include "markerservo/core/sink.hpp"
#include "markerservo/safety/limits_settings.hpp"

namespace markerservo {

/// Why the safety layer commands zero (halts the robot), or `none` when it lets motion through.
enum class HaltReason {
  none,      ///< moving (or standing still on a zero twist): the command is valid
  watchdog,  ///< no input yet, or the last frame or twist is older than limits.watchdog_ms
  invalid,   ///< the last input held NaN or infinity, or its times were inconsistent
  not_seen,  ///< the controller (board) was not seen in the last frame
  disabled,  ///< the dead-man input is released
};

/// Short lower-case name of a reason, e.g. "watchdog", for messages and logs.
[[nodiscard]] std::string_view to_string(HaltReason reason);

/// The safety layer's logic, pure and clock-free: every time is passed in, so tests drive it
/// with injected time and nothing sleeps. Between the control law and every sink.
///
/// Guarantees, for every sequence of inputs (including NaN, infinity and huge values):
/// - every output twist is finite, |v| <= limits.linear_speed and |w| <= limits.angular_speed;
/// - between two consecutive valid outputs, |v_k - v_(k-1)| <= limits.linear_accel * dt and
///   |w_k - w_(k-1)| <= limits.angular_accel * dt, with dt = min(time between the steps,
///   period_s); a halted (zero) output counts as the previous output of zero;
/// - the output is zero and invalid at once (no deceleration ramp) when the input is stale
///   (watchdog), invalid, not seen, or the dead-man is released. A robot's own controller
///   brakes a zero command within its limits; the safety layer never keeps a motion alive
///   on input it cannot trust. Motion restarts from zero under the acceleration limit.
class SafetyFilter {
 public:
  /// Checks the limits (each finite and > 0, watchdog_ms > 0) and the nominal control period
  /// [s] (finite, > 0), which also caps the dt of the acceleration limit. Throws Error naming
  /// the bad value, e.g. "limits.linear_speed = 0: must be > 0".
  SafetyFilter(const LimitsSettings& limits, double period_s);

  /// Hands in the latest output of the control law: `twist` (vx vy vz [m/s], wx wy wz [rad/s],
  /// robot base frame), or nullopt when the controller was not seen. `frame_time_s` is the
  /// capture time of the frame it came from and `submit_time_s` the time of this call, both
  /// on the clock of step() [s]. A non-finite value anywhere, or a frame newer than its
  /// submission, marks the input invalid (not an exception: a bad frame is an expected event).
  void submit(const std::optional<Vector6d>& twist, double frame_time_s, double submit_time_s);

  /// The dead-man: motion only while enabled. Starts disabled. set_enabled(true) is a lease
  /// without end, set_enabled(false) revokes any lease.
  void set_enabled(bool enabled);

  /// The dead-man as a lease: motion only at steps with now_s < until_s [s, the clock of
  /// step()]; NaN never enables. Judged at every step, so an input that stops renewing its
  /// lease (a released key, a hung thread) halts at the first step past the deadline.
  /// Replaces the state set_enabled() left.
  void set_enabled_until(double until_s);

  /// One control period at time `now_s` [s]: the command for every sink, numbered from 0,
  /// with time_s = now_s. Precondition: now_s finite and not before the previous step's;
  /// otherwise throws Error (a clock that jumps back is a broken contract).
  [[nodiscard]] TwistCommand step(double now_s);

  /// Why the last step() halted, or HaltReason::none when it let motion through.
  [[nodiscard]] HaltReason halt_reason() const { return reason_; }

  /// The limits in force.
  [[nodiscard]] const LimitsSettings& limits() const { return limits_; }

 private:
  [[nodiscard]] HaltReason check(double now_s) const;

  LimitsSettings limits_;
  double period_s_;
  double watchdog_s_;

  double enabled_until_s_ = -std::numeric_limits<double>::infinity();
  bool has_input_ = false;
  bool input_invalid_ = false;
  std::optional<Vector6d> input_twist_;
  double input_frame_s_ = 0;
  double input_submit_s_ = 0;

  std::uint64_t sequence_ = 0;
  bool has_stepped_ = false;
  double last_step_s_ = 0;
  Vector6d last_output_ = Vector6d::Zero();
  HaltReason reason_ = HaltReason::watchdog;
};

/// Scales v down to norm `max_norm` when it is longer, keeping its direction; robust to huge
/// finite components (no overflow). Precondition: v finite, max_norm >= 0.
[[nodiscard]] Eigen::Vector3d limit_norm(const Eigen::Vector3d& v, double max_norm);

}  // namespace markerservo
