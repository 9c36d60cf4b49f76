#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>

#include "markerservo/config/config.hpp"
#include "markerservo/detector.hpp"
#include "markerservo/servo/control_law.hpp"

namespace markerservo {

/// The controller in one frame.
struct ServoOutput {
  LawStatus status = LawStatus::not_armed;   ///< ok when the twist is a command
  Vector6d displacement = Vector6d::Zero();  ///< the law's estimate of the board's displacement
                                             ///< from the armed pose [m, rad]; zero unless ok
  Vector6d twist = Vector6d::Zero();  ///< the controller twist: vx vy vz [m/s], wx wy wz [rad/s]
                                      ///< in camera axes about the board centre, after dead
                                      ///< zones and gains; zero unless ok
  int points = 0;                     ///< measured markers the law used
  Detection detection;                ///< what the detector saw

  [[nodiscard]] bool valid() const { return status == LawStatus::ok; }
};

/// The library's front door: frames in, the board's twist out. Owns a detector and the
/// configured control law and shaping. Not thread-safe; one per camera.
class ServoController {
 public:
  /// The fast detector with tracking, the law, gains and dead zones of `config`.
  explicit ServoController(const Config& config);

  /// As above with a detector of the caller's; with none (nullptr) it takes detections made
  /// elsewhere only, and update(frame) throws Error.
  ServoController(const Config& config, std::unique_ptr<Detector> detector);

  /// Detects the board in the next frame of a sequence and computes its twist.
  ServoOutput update(const cv::Mat& frame);

  /// Computes the twist from a detection made elsewhere.
  ServoOutput update(const Detection& detection);

  /// Takes the last detection as the armed pose (the thesis's resetInitial). Needs all four
  /// markers found in it; returns false and keeps the previous armed pose otherwise.
  bool arm();

  /// Takes `detection` as the armed pose; as arm().
  bool arm(const Detection& detection);

  /// Forgets the armed pose: no command until the next arm().
  void disarm();

  [[nodiscard]] bool armed() const;

  /// The detection the controller was armed on (the red squares of the live view).
  [[nodiscard]] const std::optional<Detection>& armed_detection() const { return armed_detection_; }

  /// A controller twist in the robot's base axes (the config's axis map).
  [[nodiscard]] Vector6d to_robot(const Vector6d& twist_camera) const;

  /// The thesis's target mode (newPosition): detects the board in `frame` and returns the
  /// robot target `current` moved by the robot-axis twist for `period_s` [s] (translation
  /// in the base frame, rotation about the tool point in base axes), the twist first capped
  /// at limits.linear_speed and limits.angular_speed. Returns `current` when the board is
  /// not seen; do_set_target() tells which.
  Eigen::Isometry3d new_position(const cv::Mat& frame, const Eigen::Isometry3d& current,
                                 double period_s);

  /// Whether the last new_position() (or update()) saw the controller and commanded motion
  /// (the thesis's doSetTarget).
  [[nodiscard]] bool do_set_target() const { return do_set_target_; }

  /// The last output.
  [[nodiscard]] const ServoOutput& last() const { return last_; }

 private:
  Config config_;
  std::unique_ptr<Detector> detector_;
  std::unique_ptr<ControlLaw> law_;
  std::optional<Detection> armed_detection_;
  ServoOutput last_;
  bool do_set_target_ = false;
};

}  // namespace markerservo
