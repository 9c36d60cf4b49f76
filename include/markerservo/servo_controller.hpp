#pragma once

#include <Eigen/Geometry>
#include <chrono>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <span>
#include <vector>

#include "markerservo/config/config.hpp"
#include "markerservo/detector.hpp"
#include "markerservo/safety/safety_filter.hpp"
#include "markerservo/servo/control_law.hpp"
#include "markerservo/shaping/twist_shaping.hpp"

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

  /// Arms on the last detection (the thesis's resetInitial); as arm(detection).
  bool arm();

  /// Begins arming (the thesis's resetInitial): the armed pose is the board's pose averaged,
  /// outliers rejected and the planar ambiguity resolved, over the next servo.arm_frames
  /// detections with all four markers given to update() (which commands nothing meanwhile:
  /// status not_armed, arming() true), so a caller that arms on a frame and then updates it
  /// counts it once. With servo.arm_frames = 1 it arms at once on `detection`. Needs all four
  /// markers found in `detection`;
  /// returns false and keeps the previous armed pose otherwise. Arming fails, leaving the
  /// controller disarmed, when fewer than half the window's frames agree or the board is not
  /// seen whole in 3 * servo.arm_frames updates.
  bool arm(const Detection& detection);

  /// Arms at once on a window of detections of the board held still (ControlLaw::arm_over);
  /// false, and the previous armed pose kept, when none has all four markers.
  bool arm_over(std::span<const Detection> window);

  /// True while arming collects its window.
  [[nodiscard]] bool arming() const { return arming_; }

  /// Forgets the armed pose: no command until the next arm().
  void disarm();

  [[nodiscard]] bool armed() const;

  /// The detection the controller was armed on (the red squares of the live view).
  [[nodiscard]] const std::optional<Detection>& armed_detection() const { return armed_detection_; }

  /// A controller twist in the robot's base axes (the config's axis map).
  [[nodiscard]] Vector6d to_robot(const Vector6d& twist_camera) const;

  /// The thesis's target mode (newPosition): detects the board in `frame` and returns the
  /// robot target `current` moved by the robot-axis twist (translation in the base frame,
  /// rotation about the tool point in base axes) through the same safety filter as every
  /// sink (SafetyFilter: speed and acceleration limits, watchdog, dead-man). The twist acts
  /// for min(period_s, the steady-clock time since the previous call) [s], so the target never
  /// moves faster than limits.linear_speed and limits.angular_speed in real time, whatever
  /// period_s claims. Returns `current` when the board is not seen, the dead-man is released
  /// (set_enabled; it starts released), or the previous call is limits.watchdog_ms or more
  /// ago (motion then restarts from zero under the acceleration limit); do_set_target() tells.
  /// Throws Error for a period that is not finite and > 0 ("period_s = inf: must be a finite
  /// number > 0") or a non-finite `current`.
  Eigen::Isometry3d new_position(const cv::Mat& frame, const Eigen::Isometry3d& current,
                                 double period_s);

  /// As above for a detection made elsewhere, on the caller's clock: `frame_time_s` is the
  /// frame's capture time and `now_s` the time of this call [s] (both on one clock, now_s
  /// never before the previous call's). A frame limits.watchdog_ms or more older than now_s
  /// holds the target (watchdog). Throws Error as above, and for a now_s that is not finite
  /// or goes back.
  Eigen::Isometry3d new_position(const Detection& detection, const Eigen::Isometry3d& current,
                                 double period_s, double frame_time_s, double now_s);

  /// The dead-man of target mode: new_position() moves the target only while enabled.
  /// Starts disabled. (The control loop has its own, ControlLoop::set_enabled.)
  void set_enabled(bool enabled) { target_filter_.set_enabled(enabled); }

  /// Why the last new_position() held the target (HaltReason::none when it moved it).
  [[nodiscard]] HaltReason target_halt_reason() const { return target_filter_.halt_reason(); }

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
  OneEuroFilter smooth_;
  DeadZone dead_zone_;
  bool arming_ = false;
  int arming_updates_ = 0;             // update() calls since arming began
  std::vector<Detection> arm_window_;  // the detections arming collected
  ServoOutput last_;
  bool do_set_target_ = false;
  SafetyFilter target_filter_;  // target mode's limits, watchdog and dead-man
  bool target_stepped_ = false;
  double target_last_s_ = 0;  // now_s of the previous new_position() [s]
  std::chrono::steady_clock::time_point epoch_ = std::chrono::steady_clock::now();
};

}  // namespace markerservo
