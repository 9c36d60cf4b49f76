#include "markerservo/robot/sim_arm_sink.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "markerservo/core/error.hpp"

namespace markerservo {

SimArmSink::SimArmSink(SimArm arm, double max_hold_s)
    : arm_(std::move(arm)), max_hold_s_(max_hold_s) {
  if (!std::isfinite(max_hold_s) || max_hold_s <= 0) {
    throw Error(fmt::format("max_hold_s = {}: must be a finite number > 0", max_hold_s));
  }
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
  if (!previous_.valid) previous_.twist.setZero();
  has_previous_ = true;
  const Eigen::Isometry3d T_base_tool = arm_.tool_pose();
  log_.push_back({command.time_s, T_base_tool.translation(),
                  Eigen::Quaterniond(T_base_tool.linear()), previous_.valid});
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
  return log_;
}

ArmStep SimArmSink::last_step() const {
  const std::lock_guard lock(mutex_);
  return last_step_;
}

std::size_t SimArmSink::commands() const {
  const std::lock_guard lock(mutex_);
  return log_.size();
}

}  // namespace markerservo
