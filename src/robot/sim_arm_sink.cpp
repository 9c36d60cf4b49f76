#include "markerservo/robot/sim_arm_sink.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "markerservo/core/error.hpp"
#include "markerservo/safety/safety_filter.hpp"

namespace markerservo {

SimArmSink::SimArmSink(SimArm arm, const LimitsSettings& limits, double max_hold_s,
                       std::size_t max_log_samples)
    : arm_(std::move(arm)), limits_(limits), max_hold_s_(max_hold_s), max_log_(max_log_samples) {
  const auto positive = [](const char* key, double v) {
    if (!std::isfinite(v) || v <= 0) {
      throw Error(fmt::format("{} = {}: must be a finite number > 0", key, v));
    }
  };
  positive("limits.linear_speed", limits.linear_speed);
  positive("limits.angular_speed", limits.angular_speed);
  positive("max_hold_s", max_hold_s);
  if (max_log_samples < 2) {
    throw Error(fmt::format("max_log_samples = {}: must be >= 2", max_log_samples));
  }
  latest_.p_base_tool = arm_.tool_pose().translation();
}

void SimArmSink::send(const TwistCommand& command) {
  const std::lock_guard lock(mutex_);
  if (stopped_) return;
  if (has_previous_ && previous_.valid && std::isfinite(command.time_s)) {
    const double dt = std::clamp(command.time_s - previous_.time_s, 0.0, max_hold_s_);
    if (dt > 0) last_step_ = arm_.step(previous_.twist, dt);
  }
  previous_ = command;
  // Only a valid, finite command moves the arm; anything else halts it.
  previous_.valid = command.valid && command.twist.allFinite() && std::isfinite(command.time_s);
  if (!previous_.valid) {
    previous_.twist.setZero();
  } else {
    // Whatever the sender did, never faster than the limits.
    previous_.twist.head<3>() = limit_norm(command.twist.head<3>(), limits_.linear_speed);
    previous_.twist.tail<3>() = limit_norm(command.twist.tail<3>(), limits_.angular_speed);
  }
  has_previous_ = true;
  const Eigen::Isometry3d T_base_tool = arm_.tool_pose();
  const ToolPoseSample sample{command.time_s, T_base_tool.translation(),
                              Eigen::Quaterniond(T_base_tool.linear()), previous_.valid};
  travelled_m_ += (sample.p_base_tool - latest_.p_base_tool).norm();
  latest_ = sample;
  if (commands_++ % stride_ == 0) {
    log_.push_back(sample);
    if (log_.size() >= max_log_) {
      // Full: keep every other entry and log half as often from now on.
      for (std::size_t i = 0; 2 * i < log_.size(); ++i) log_[i] = log_[2 * i];
      log_.resize((log_.size() + 1) / 2);
      stride_ *= 2;
    }
  }
}

void SimArmSink::stop() {
  const std::lock_guard lock(mutex_);
  stopped_ = true;
  previous_.valid = false;
  previous_.twist.setZero();
}

Vector6d SimArmSink::q() const {
  const std::lock_guard lock(mutex_);
  return arm_.q();
}

Eigen::Isometry3d SimArmSink::tool_pose() const {
  const std::lock_guard lock(mutex_);
  return arm_.tool_pose();
}

Eigen::Isometry3d SimArmSink::camera_pose() const {
  const std::lock_guard lock(mutex_);
  return arm_.camera_pose();
}

SimArm SimArmSink::arm() const {
  const std::lock_guard lock(mutex_);
  return arm_;
}

std::vector<ToolPoseSample> SimArmSink::pose_log() const {
  const std::lock_guard lock(mutex_);
  std::vector<ToolPoseSample> out = log_;
  // The latest command is logged only when it fell on the stride.
  if (commands_ > 0 && (commands_ - 1) % stride_ != 0) out.push_back(latest_);
  return out;
}

double SimArmSink::travelled_m() const {
  const std::lock_guard lock(mutex_);
  return travelled_m_;
}

ArmStep SimArmSink::last_step() const {
  const std::lock_guard lock(mutex_);
  return last_step_;
}

std::size_t SimArmSink::commands() const {
  const std::lock_guard lock(mutex_);
  return commands_;
}

}  // namespace markerservo
