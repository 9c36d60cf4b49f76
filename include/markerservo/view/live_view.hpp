#pragma once

#include <limits>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "markerservo/core/camera_calibration.hpp"
#include "markerservo/core/colour.hpp"
#include "markerservo/core/pose.hpp"
#include "markerservo/markers/detection.hpp"
#include "markerservo/safety/limits_settings.hpp"

namespace markerservo {

/// What the status line of the live view says.
struct LiveStatus {
  bool armed = false;    ///< the controller has an armed pose
  bool enabled = false;  ///< the dead-man is held (space held, the enabling device, --enable)
  std::string enable_source = "hold space";  ///< what enables, or what would: "space", "KEY_B"
  int found = 0;                             ///< markers found in this frame [0..4]
  double fps = 0;                            ///< frames shown per second, measured [1/s]
  double latency_ms = 0;                     ///< detection plus control law of this frame [ms]
  /// Capture to the command out of the safety layer, the running median of the last second
  /// of frames (ControlLoop::recent_latency_ms) [ms]; NaN: not measured (no control loop).
  double command_latency_ms = std::numeric_limits<double>::quiet_NaN();
  std::string law_status;  ///< the control law's outcome: "ok", "not armed", ...
};

/// The live view's status text: the first line ("ARMED | ENABLED (space) | 4/4 markers |
/// 30.0 fps | 2.1 ms"), and a second one with the latency to the command when it is measured
/// ("capture->command 41.2 ms, median of the last second"), else empty.
[[nodiscard]] std::pair<std::string, std::string> live_status_lines(const LiveStatus& status);

/// The image of `markerservo run`'s window (docs/running.md, "Live view"): a copy of `frame`
/// (CV_8UC3) with the armed pose as red squares (draw_armed), the detection as green squares
/// (draw_detection), the twist as bars scaled to `limits` (draw_twist_bars, robot axes [m/s,
/// rad/s]), the status lines at the top (live_status_lines) and an ENABLED (green) / disabled
/// (grey) box in the top right corner.
[[nodiscard]] cv::Mat compose_live_view(const cv::Mat& frame, const Detection& detection,
                                        const std::optional<Detection>& armed,
                                        const Vector6d& twist, const LimitsSettings& limits,
                                        const LiveStatus& status);

/// The calibration window's keys, drawn at its foot: q keeps what was accepted, Esc does not.
[[nodiscard]] const char* calibration_keys_help();

/// The image of `markerservo calibrate`'s window: `frame` (CV_8UC3) on the left, the binary
/// mask (CV_8UC1, the thesis's chain) on the right, a line naming the colour and its range,
/// and the rectangle `roi` (if not empty) drawn on the frame.
[[nodiscard]] cv::Mat compose_calibration_view(const cv::Mat& frame, const cv::Mat& mask,
                                               const std::string& colour, const HsvRange& range,
                                               const cv::Rect& roi = {});

/// The keys of `markerservo calibrate-camera --window`, drawn at its foot.
[[nodiscard]] const char* camera_calibration_keys_help();

/// What the status line of `calibrate-camera --window` says.
struct TargetViewStatus {
  int taken = 0;          ///< views taken so far
  int needed = 3;         ///< views the calibration needs at least
  bool automatic = true;  ///< a view is taken as soon as it is new and sharp
  std::string verdict;    ///< what this frame is: "new: space takes it", "blurred ..."
};

/// The image of `markerservo calibrate-camera --window`: a copy of `frame` (CV_8UC3) with
/// the points of every taken view of `views` as small dots, one colour per view as in
/// coverage_image (where the target has been), this frame's points of `view` as circles
/// joined along the target's rows, green when the view can be taken and orange when it is
/// blurred or a duplicate, a status line at the top and the keys at the foot.
[[nodiscard]] cv::Mat compose_camera_calibration_view(const cv::Mat& frame,
                                                      const CalibrationTarget& target,
                                                      const CalibrationView& view,
                                                      const std::vector<CalibrationView>& views,
                                                      const TargetViewStatus& status);

/// True when the process can hope to open a window: DISPLAY or WAYLAND_DISPLAY is set.
[[nodiscard]] bool display_available();

/// Opens a window named `name` (cv::namedWindow), or throws Error "no display (...)" with
/// the reason. Because Qt's highgui ends the process (abort) when it
/// cannot connect to the display, and GTK's throws, a child process tries a window first,
/// with `timeout_s` [s] to do it; its first line of complaint goes into the message. Call it
/// before starting threads (it forks).
void open_window_or_throw(const std::string& name, double timeout_s = 10.0);

/// True when the user closed the window `name` (a backend that cannot tell: not closed).
[[nodiscard]] bool window_closed(const std::string& name);

}  // namespace markerservo
