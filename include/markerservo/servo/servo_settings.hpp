#pragma once

#include <array>

#include "markerservo/core/enum_names.hpp"

namespace markerservo {

/// The control laws of the thesis and their successors (`servo.law`).
enum class LawKind {
  triangles,      ///< the thesis's four triangles, each a 6x6 solve, median of the solutions
  least_squares,  ///< damped pseudo-inverse of the interaction matrix of every visible point
  pose,           ///< board pose by PnP with the board model; displacement from the poses
  geometric,      ///< the thesis's chapter 4.1: centre shift, triangle angle, distance ratios
};

/// servo.law's names.
constexpr std::array<EnumName<LawKind>, 4> enum_names(LawKind) {
  return {{{LawKind::triangles, "triangles"},
           {LawKind::least_squares, "least_squares"},
           {LawKind::pose, "pose"},
           {LawKind::geometric, "geometric"}}};
}
static_assert(enum_names_valid<LawKind>());

/// Where L_e is evaluated (chapter 4.2.2, `servo.interaction`).
enum class InteractionAt {
  current,  ///< L_x: the current features and depths
  desired,  ///< L_e*: the armed features and depths (the thesis's choice)
  mean,     ///< (L_x + L_e*) / 2
};

/// servo.interaction's names.
constexpr std::array<EnumName<InteractionAt>, 3> enum_names(InteractionAt) {
  return {{{InteractionAt::current, "current"},
           {InteractionAt::desired, "desired"},
           {InteractionAt::mean, "mean"}}};
}
static_assert(enum_names_valid<InteractionAt>());

/// Where the depth of each point comes from (`servo.depth`).
enum class DepthMode {
  measured,    ///< the mean of the markers' depths from their sizes, for every
               ///< point: the sizes measure the distance well but their differences, which
               ///< carry the tilt, are below their noise (see docs/control-laws.md)
  per_marker,  ///< each marker's own depth from its size
  constant,    ///< one assumed depth for every point, the thesis's choice
};

/// servo.depth's names.
constexpr std::array<EnumName<DepthMode>, 3> enum_names(DepthMode) {
  return {{{DepthMode::measured, "measured"},
           {DepthMode::per_marker, "per_marker"},
           {DepthMode::constant, "constant"}}};
}
static_assert(enum_names_valid<DepthMode>());

/// How the control law turns feature errors into a twist, and how shaping treats it: the
/// `servo` section (ServoController, make_control_law, shaping).
struct ServoSettings {
  LawKind law = LawKind::pose;                      ///< the control law
  InteractionAt interaction = InteractionAt::mean;  ///< where L_s is evaluated
  DepthMode depth = DepthMode::measured;  ///< the points' depths; measured: from the marker sizes
  double constant_depth = 0.8;            ///< depth used when depth = constant [m]
  double gain_linear = 1.0;               ///< commanded speed per displacement [1/s]
  double gain_angular = 1.0;              ///< commanded rate per rotation [1/s]
  double dead_zone_linear = 0.01;         ///< displacement below which an axis reads zero [m]
  double dead_zone_angular = 0.035;       ///< rotation below which an axis reads zero [rad]
  /// Frames the armed pose is averaged over, outliers rejected (1: the arming frame alone) [-]
  int arm_frames = 10;
  /// Least standard deviation of a marker centre's noise the pose law assumes; it measures
  /// the noise from the pose fit's residuals and takes the larger [px]
  double noise_px = 0.02;
  /// An axis starts commanding when its displacement exceeds hypot(dead zone, this many of
  /// its own standard deviations) [-]
  double start_sigmas = 3.0;
  /// A commanding axis stops when its displacement falls start_sigmas - stop_sigmas of its
  /// standard deviations below its start [-]
  double stop_sigmas = 1.0;
  /// The One Euro filter (Casiez et al., CHI 2012) on the displacement before the dead zones:
  /// its cut-off at rest; 0 turns it off [Hz]
  double smooth_min_cutoff_hz = 0.0;
  /// How fast the cut-off rises with the axis's speed, in dead zones per second [Hz s / zone]
  double smooth_beta = 0.0;
  double smooth_d_cutoff_hz = 1.0;  ///< cut-off of the speed the filter adapts to [Hz]
  double frame_rate_hz = 30.0;      ///< frames per second the controller is given [Hz]
  std::array<double, 6> sensitivity{1, 1, 1, 1, 1, 1};  ///< per-axis factor on the gains x..rz [-]
  bool normalise = false;  ///< the thesis's normalisation: each part at its maximum speed
  bool operator==(const ServoSettings&) const = default;
};

}  // namespace markerservo
