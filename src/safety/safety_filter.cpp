#include "markerservo/safety/safety_filter.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "markerservo/core/error.hpp"

namespace markerservo {
namespace {

void require_positive(const char* key, double value) {
  if (!std::isfinite(value) || value <= 0) {
    throw Error(fmt::format("{} = {}: must be a finite number > 0", key, value));
  }
}

bool all_finite(const Vector6d& v) { return v.allFinite(); }

}  // namespace

std::string_view to_string(HaltReason reason) {
  switch (reason) {
    case HaltReason::none:
      return "none";
    case HaltReason::watchdog:
      return "watchdog";
    case HaltReason::invalid:
      return "invalid";
    case HaltReason::not_seen:
      return "not_seen";
    case HaltReason::disabled:
      return "disabled";
  }
  return "unknown";
}

Eigen::Vector3d limit_norm(const Eigen::Vector3d& v, double max_norm) {
  // Divide by the largest component first: the norm of (1e300, 1e300, 0) overflows.
  const double m = v.cwiseAbs().maxCoeff();
  if (m == 0) return v;
  const Eigen::Vector3d u = v / m;
  const double n_u = u.norm();  // in [1, sqrt(3)]
  if (m <= max_norm / n_u) return v;
  return u * (max_norm / n_u);
}

SafetyFilter::SafetyFilter(const LimitsSettings& limits, double period_s)
    : limits_(limits), period_s_(period_s), watchdog_s_(limits.watchdog_ms / 1000.0) {
  require_positive("limits.linear_speed", limits.linear_speed);
  require_positive("limits.angular_speed", limits.angular_speed);
  require_positive("limits.linear_accel", limits.linear_accel);
  require_positive("limits.angular_accel", limits.angular_accel);
  require_positive("limits.watchdog_ms", limits.watchdog_ms);
  require_positive("period_s", period_s);
}

void SafetyFilter::submit(const std::optional<Vector6d>& twist, double frame_time_s,
                          double submit_time_s) {
  has_input_ = true;
  input_twist_ = twist;
  input_frame_s_ = frame_time_s;
  input_submit_s_ = submit_time_s;
  input_invalid_ = !std::isfinite(frame_time_s) || !std::isfinite(submit_time_s) ||
                   frame_time_s > submit_time_s || (twist && !all_finite(*twist));
}

void SafetyFilter::set_enabled(bool enabled) {
  enabled_until_s_ =
      enabled ? std::numeric_limits<double>::infinity() : -std::numeric_limits<double>::infinity();
}

void SafetyFilter::set_enabled_until(double until_s) { enabled_until_s_ = until_s; }

HaltReason SafetyFilter::check(double now_s) const {
  if (!has_input_) return HaltReason::watchdog;
  if (input_invalid_) return HaltReason::invalid;
  // Both the frame and the twist must be fresh: a pipeline that re-sends an old frame's
  // twist is as stalled as one that sends nothing.
  if (now_s - input_frame_s_ >= watchdog_s_ || now_s - input_submit_s_ >= watchdog_s_) {
    return HaltReason::watchdog;
  }
  if (!input_twist_) return HaltReason::not_seen;
  // Written so that a NaN deadline halts.
  if (!(now_s < enabled_until_s_)) return HaltReason::disabled;
  return HaltReason::none;
}

TwistCommand SafetyFilter::step(double now_s) {
  if (!std::isfinite(now_s) || (has_stepped_ && now_s < last_step_s_)) {
    throw Error(fmt::format("now_s = {}: must be finite and not before the previous step ({})",
                            now_s, last_step_s_));
  }
  const double dt = has_stepped_ ? std::min(now_s - last_step_s_, period_s_) : 0.0;
  has_stepped_ = true;
  last_step_s_ = now_s;

  TwistCommand c;
  c.sequence = sequence_++;
  c.time_s = now_s;
  reason_ = check(now_s);
  if (reason_ != HaltReason::none) {
    // Stop at once; a later start ramps up from zero.
    last_output_.setZero();
    c.valid = false;
    c.twist.setZero();
    return c;
  }

  Vector6d target;
  target.head<3>() = limit_norm(input_twist_->head<3>(), limits_.linear_speed);
  target.tail<3>() = limit_norm(input_twist_->tail<3>(), limits_.angular_speed);
  // The previous output and the target both lie in the speed balls (convex), so the
  // rate-limited step between them does too.
  Vector6d out;
  out.head<3>() = last_output_.head<3>() +
                  limit_norm(target.head<3>() - last_output_.head<3>(), limits_.linear_accel * dt);
  out.tail<3>() = last_output_.tail<3>() +
                  limit_norm(target.tail<3>() - last_output_.tail<3>(), limits_.angular_accel * dt);
  if (!all_finite(out)) {  // cannot happen with finite, limited inputs; never let it out
    reason_ = HaltReason::invalid;
    last_output_.setZero();
    c.valid = false;
    return c;
  }
  last_output_ = out;
  c.valid = true;
  c.twist = out;
  return c;
}

}  // namespace markerservo
