#pragma once

#include <array>

#include "markerservo/core/pose.hpp"
#include "markerservo/safety/limits_settings.hpp"
#include "markerservo/servo/servo_settings.hpp"
#include "markerservo/shaping/axes_settings.hpp"

namespace markerservo {

/// Per-axis dead zone, continuous: an axis within its zone reads zero, beyond it the zone is
/// subtracted, so the command starts from zero instead of jumping (the thesis's movement
/// thresholds, without their step). `linear` [m] for x, y, z; `angular` [rad] for rx..rz.
[[nodiscard]] Vector6d apply_dead_zone(const Vector6d& displacement, double linear, double angular);

/// The controller twist from the board's displacement (camera axes, about the board centre):
/// dead zones, then the gains times each axis's sensitivity (m/s per m, rad/s per rad), or,
/// with servo.normalise, the thesis's normalisation: the translation and the rotation each
/// scaled to the configured maximum speed in their own direction.
[[nodiscard]] Vector6d shape_twist(const Vector6d& displacement, const ServoSettings& servo,
                                   const LimitsSettings& limits);

/// The gains of shape_twist on a displacement already past its dead zones.
[[nodiscard]] Vector6d gain_twist(const Vector6d& beyond_zone, const ServoSettings& servo,
                                  const LimitsSettings& limits);

/// The noise-aware dead zone with hysteresis. Per axis, a resting axis starts commanding when
/// |displacement| exceeds start = hypot(dead zone, servo.start_sigmas * sigma) and a
/// commanding one stops when it falls below start - (start_sigmas - stop_sigmas) * sigma,
/// sigma the axis's own standard deviation [m, rad] (zero: the fixed dead zones alone). The
/// dead zone covers what a still hand does (tremor, sway, the armed pose's offset) and the
/// sigmas the frame's noise, independent, hence in quadrature; the hysteresis is in sigmas,
/// so it stays wide when the dead zone dominates. While commanding, the stop zone is
/// subtracted, so the command ends at zero; it starts with the step between the two zones.
class DeadZone {
 public:
  explicit DeadZone(const ServoSettings& servo);

  /// The displacement past the zones of each axis [m, rad]; updates which axes command.
  Vector6d apply(const Vector6d& displacement, const Vector6d& sigma);

  /// Every axis at rest (after a frame without a command, or arming).
  void reset() { active_.fill(false); }

  /// Whether axis i commands.
  [[nodiscard]] bool active(int i) const { return active_[static_cast<std::size_t>(i)]; }

 private:
  ServoSettings servo_;
  std::array<bool, 6> active_{};
};

/// The One Euro filter (Casiez, Roussel and Vogel, CHI 2012) per displacement axis: a
/// first-order low-pass whose cut-off rises with the axis's speed, servo.smooth_min_cutoff_hz
/// at rest plus servo.smooth_beta per dead zone per second of (low-passed) speed, so a board
/// at rest or moving slowly is smoothed and a fast move is followed with little delay. Steps
/// of 1 / servo.frame_rate_hz. Off (the input passed through) with smooth_min_cutoff_hz 0.
class OneEuroFilter {
 public:
  explicit OneEuroFilter(const ServoSettings& servo);

  /// The filtered displacement [m, rad]; scales each axis's `sigma` to the noise left after
  /// the filter (a low-pass with step factor a keeps sqrt(a / (2 - a)) of white noise).
  Vector6d apply(const Vector6d& displacement, Vector6d& sigma);

  /// Forgets the past: the next frame passes unfiltered (after arming or a lost frame).
  void reset() { primed_ = false; }

  [[nodiscard]] bool enabled() const { return servo_.smooth_min_cutoff_hz > 0; }

 private:
  ServoSettings servo_;
  bool primed_ = false;
  Vector6d x_ = Vector6d::Zero();   // filtered displacement [m, rad]
  Vector6d dx_ = Vector6d::Zero();  // filtered speed [m/s, rad/s]
};

/// The twist in the robot's base axes: robot axis i takes the signed camera axis
/// axes.map[i] (e.g. "-x").
[[nodiscard]] Vector6d map_axes(const AxesSettings& axes, const Vector6d& twist_camera);

/// The axis map of a camera whose axes are the robot's base axes up to order and sign, as
/// R_base_camera says (columns: the camera's x, y, z in base axes): map_axes with it is the
/// twist (v, w) rotated into the base frame, (R v, R w). Throws Error when R is not within
/// `tolerance` (per entry) of a signed permutation matrix with determinant +1.
[[nodiscard]] AxesSettings axes_from_rotation(const Eigen::Matrix3d& R_base_camera,
                                              double tolerance = 1e-6);

}  // namespace markerservo
