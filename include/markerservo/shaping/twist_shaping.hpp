#pragma once

#include "markerservo/config/config.hpp"
#include "markerservo/core/pose.hpp"

namespace markerservo {

/// Per-axis dead zone, continuous: an axis within its zone reads zero, beyond it the zone is
/// subtracted, so the command starts from zero instead of jumping (the thesis's movement
/// thresholds, without their step). `linear` [m] for x, y, z; `angular` [rad] for rx..rz.
[[nodiscard]] Vector6d apply_dead_zone(const Vector6d& displacement, double linear, double angular);

/// The controller twist from the board's displacement (camera axes, about the board centre):
/// dead zones, then the gains times each axis's sensitivity (m/s per m, rad/s per rad), or,
/// with servo.normalise, the thesis's normalisation: the translation and the rotation each
/// scaled to the configured maximum speed in their own direction.
[[nodiscard]] Vector6d shape_twist(const Vector6d& displacement, const ServoConfig& servo,
                                   const LimitsConfig& limits);

/// The twist in the robot's base axes: robot axis i takes the signed camera axis
/// axes.map[i] (e.g. "-x").
[[nodiscard]] Vector6d map_axes(const AxesConfig& axes, const Vector6d& twist_camera);

/// The axis map of a camera whose axes are the robot's base axes up to order and sign, as
/// R_base_camera says (columns: the camera's x, y, z in base axes): map_axes with it is the
/// twist (v, w) rotated into the base frame, (R v, R w). Throws Error when R is not within
/// `tolerance` (per entry) of a signed permutation matrix with determinant +1.
[[nodiscard]] AxesConfig axes_from_rotation(const Eigen::Matrix3d& R_base_camera,
                                            double tolerance = 1e-6);

}  // namespace markerservo
