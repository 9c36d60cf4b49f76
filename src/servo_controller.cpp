#include "markerservo/servo_controller.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "markerservo/core/error.hpp"
#include "markerservo/shaping/twist_shaping.hpp"

namespace markerservo {

ServoController::ServoController(const Config& config)
    : ServoController(
          config, make_detector(config.board, config.camera, {"fast", true, config.detector})) {}

ServoController::ServoController(const Config& config, std::unique_ptr<Detector> detector)
    : config_(config),
      detector_(std::move(detector)),
      law_(make_control_law(config.servo, config.camera, config.board)),
      smooth_(config.servo),
      dead_zone_(config.servo),
      // The acceleration limit's dt is capped at the watchdog: a longer gap halts anyway.
      target_filter_(config.limits, config.limits.watchdog_ms / 1000.0) {}

ServoOutput ServoController::update(const cv::Mat& frame) {
  if (!detector_) throw Error("ServoController: made without a detector; give it detections");
  return update(detector_->detect(frame));
}

ServoOutput ServoController::update(const Detection& detection) {
  ServoOutput out;
  out.detection = detection;
  if (arming_) {
    ++arming_updates_;
    if (detection.found() == 4) arm_window_.push_back(detection);
    if (static_cast<int>(arm_window_.size()) >= config_.servo.arm_frames) {
      arming_ = false;
      if (law_->arm_over(arm_window_)) armed_detection_ = arm_window_.back();
    } else if (arming_updates_ >= 3 * config_.servo.arm_frames) {
      arming_ = false;  // the board did not stay in view: stay disarmed
    }
    if (arming_ || !law_->armed()) {
      do_set_target_ = false;
      last_ = out;
      return out;
    }
  }
  const LawResult r = law_->displacement(detection);
  out.status = r.status;
  out.points = r.points;
  if (r.status == LawStatus::ok && r.displacement.allFinite()) {
    out.displacement = r.displacement;
    Vector6d sigma = r.sigma;
    const Vector6d smoothed = smooth_.apply(r.displacement, sigma);
    out.twist = gain_twist(dead_zone_.apply(smoothed, sigma), config_.servo, config_.limits);
  } else if (r.status == LawStatus::ok) {
    out.status = LawStatus::singular;  // never pass a NaN on
  }
  if (!out.valid()) {  // no command: every axis starts again from rest
    dead_zone_.reset();
    smooth_.reset();
  }
  do_set_target_ = out.valid();
  last_ = out;
  return out;
}

bool ServoController::arm() { return arm(last_.detection); }

bool ServoController::arm(const Detection& detection) {
  if (detection.found() < 4) return false;
  if (config_.servo.arm_frames <= 1) {
    if (!law_->arm(detection)) return false;
    armed_detection_ = detection;
    dead_zone_.reset();
    smooth_.reset();
    return true;
  }
  // The previous armed pose commands nothing while the new one is collected; the law keeps
  // its last pose, which the new armed pose is taken nearest to.
  law_->disarm();
  armed_detection_.reset();
  dead_zone_.reset();
  smooth_.reset();
  arming_ = true;
  arming_updates_ = 0;
  arm_window_.clear();
  return true;
}

bool ServoController::arm_over(std::span<const Detection> window) {
  if (!law_->arm_over(window)) return false;
  arming_ = false;
  armed_detection_ = window.back();
  dead_zone_.reset();
  smooth_.reset();
  return true;
}

void ServoController::disarm() {
  law_->disarm();
  armed_detection_.reset();
  arming_ = false;
  dead_zone_.reset();
  smooth_.reset();
}

bool ServoController::armed() const { return law_->armed(); }

Vector6d ServoController::to_robot(const Vector6d& twist_camera) const {
  return map_axes(config_.axes, twist_camera);
}

Eigen::Isometry3d ServoController::new_position(const cv::Mat& frame,
                                                const Eigen::Isometry3d& current, double period_s) {
  if (!detector_) throw Error("ServoController: made without a detector; give it detections");
  const double now_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - epoch_).count();
  return new_position(detector_->detect(frame), current, period_s, now_s, now_s);
}

Eigen::Isometry3d ServoController::new_position(const Detection& detection,
                                                const Eigen::Isometry3d& current, double period_s,
                                                double frame_time_s, double now_s) {
  if (!std::isfinite(period_s) || period_s <= 0) {
    throw Error(fmt::format("period_s = {}: must be a finite number > 0", period_s));
  }
  if (!current.matrix().allFinite()) {
    throw Error("new_position: current must be a finite pose");
  }
  if (!std::isfinite(now_s) || (target_stepped_ && now_s < target_last_s_)) {
    throw Error(fmt::format("now_s = {}: must be finite and not before the previous call ({})",
                            now_s, target_last_s_));
  }
  // The time the returned target covers: what really passed since the previous call, at most
  // the period the caller claims (the first call covers none).
  const double dt = target_stepped_ ? std::min(period_s, now_s - target_last_s_) : 0.0;
  if (target_stepped_ && now_s - target_last_s_ >= config_.limits.watchdog_ms / 1000.0) {
    // A caller silent for a watchdog period: the robot has stood still on its target since,
    // so the previous motion must not resume at speed. The filter halts on the stale input.
    (void)target_filter_.step(now_s);
  }
  target_stepped_ = true;
  target_last_s_ = now_s;

  const ServoOutput out = update(detection);
  target_filter_.submit(out.valid() ? std::optional<Vector6d>(to_robot(out.twist)) : std::nullopt,
                        frame_time_s, now_s);
  const TwistCommand command = target_filter_.step(now_s);
  // The filter's output twist was rate-limited over its own dt; the target integrates it
  // over the time this call covers. Both are capped by the speed limits.
  do_set_target_ = command.valid;
  if (!command.valid) return current;
  Eigen::Isometry3d target = current;
  target.translation() += command.twist.head<3>() * dt;
  target.linear() = exp_so3(command.twist.tail<3>() * dt) * current.linear();
  return target;
}

}  // namespace markerservo
