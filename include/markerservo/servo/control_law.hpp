#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <span>

#include "markerservo/core/board.hpp"
#include "markerservo/core/camera.hpp"
#include "markerservo/core/pose.hpp"
#include "markerservo/features/point_features.hpp"
#include "markerservo/markers/detection.hpp"
#include "markerservo/servo/interaction.hpp"
#include "markerservo/servo/servo_settings.hpp"

namespace markerservo {

/// Why a law gave no answer, or that it gave one.
enum class LawStatus {
  ok,               ///< the displacement is valid
  not_armed,        ///< arm() has not succeeded yet
  too_few_markers,  ///< fewer than three measured markers shared with the armed pose (four
                    ///< for the geometric law)
  singular,         ///< the features do not determine a displacement (degenerate layout)
};

/// A short lower-case name of a status, as written in CSV files.
[[nodiscard]] const char* status_name(LawStatus status);

/// A law's answer for one frame.
struct LawResult {
  LawStatus status = LawStatus::not_armed;
  /// The board's displacement from its armed pose in the product's twist convention: the
  /// board centre's translation in camera axes [m] and the rotation vector about it [rad]
  /// (see board_displacement). IBVS laws give the camera velocity of one unit step of
  /// v_c = -L_e^+ e (eq. 4.5, lambda = 1 per second), moved to the board centre.
  Vector6d displacement = Vector6d::Zero();
  int points = 0;  ///< measured markers the law used
  /// Standard deviation of each displacement axis from the centres' noise (noise_px), the
  /// armed pose's included [m, rad]: the pose law's from its fit's Jacobian, the other laws'
  /// from their answer to draws of the noise on the armed centres (their spread at rest).
  Vector6d sigma = Vector6d::Zero();
  /// The centres' noise sigma assumes: measured from a pose fit's residuals (CentreNoise),
  /// at least servo.noise_px [px].
  double noise_px = 0;
};

/// Turns the markers of a frame into the board's displacement from the armed pose.
class ControlLaw {
 public:
  virtual ~ControlLaw() = default;

  /// Takes the detection as the desired pose s* (the thesis's resetInitial). Needs all four
  /// markers found; returns false, and stays as it was, otherwise.
  virtual bool arm(const Detection& detection) = 0;

  /// Takes the board held still over `window` (consecutive detections) as the armed pose;
  /// detections without all four markers are skipped and outlier frames rejected. This
  /// default arms on the per-marker median of the centres and sizes. Returns false, and
  /// stays as it was, when no detection has all four markers.
  virtual bool arm_over(std::span<const Detection> window);

  /// The displacement of the board in `detection` from the armed pose.
  [[nodiscard]] virtual LawResult displacement(const Detection& detection) = 0;

  /// Forgets the armed pose.
  virtual void disarm() = 0;

  [[nodiscard]] virtual bool armed() const = 0;
};

/// The law `servo.law` names, with the configured interaction and depth, for `board` seen by
/// `camera`.
[[nodiscard]] std::unique_ptr<ControlLaw> make_control_law(const ServoSettings& servo,
                                                           const CameraModel& camera,
                                                           const BoardModel& board);

}  // namespace markerservo
