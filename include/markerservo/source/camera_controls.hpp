#pragma once

#include <optional>
#include <string>
#include <vector>

namespace markerservo {

/// What a camera's automatic controls are set to at start (`camera.auto_exposure` ...), so
/// that colour ranges calibrated in one session stay valid: a webcam's auto-exposure and auto
/// white balance otherwise change the colours under them. Each control left unset keeps the
/// driver's setting. Set through OpenCV's V4L2 backend (cv::VideoCapture properties).
struct CameraControls {
  std::optional<bool> auto_exposure;       ///< the camera's auto-exposure on or off
  std::optional<double> exposure;          ///< manual exposure, in the driver's units (V4L2:
                                           ///< exposure_time_absolute, 100 us) [-]
  std::optional<double> gain;              ///< sensor gain, in the driver's units [-]
  std::optional<bool> auto_white_balance;  ///< the camera's auto white balance on or off
  std::optional<double> white_balance_k;   ///< manual white balance [K]
  std::optional<bool> autofocus;           ///< the camera's autofocus on or off
  std::optional<double> focus;             ///< manual focus, in the driver's units [-]
  bool operator==(const CameraControls&) const = default;

  /// True when no control is set.
  [[nodiscard]] bool empty() const { return *this == CameraControls{}; }
};

/// A capture's numbered properties, as cv::VideoCapture's set and get take them; the camera
/// source passes its capture, the tests a fake.
class CaptureProperties {
 public:
  virtual ~CaptureProperties() = default;
  /// Asks for `value` of property `id` (cv::CAP_PROP_*); false when the backend refuses.
  virtual bool set(int id, double value) = 0;
  /// The property's value as the backend reads it back (0 or -1 when it has none).
  [[nodiscard]] virtual double get(int id) const = 0;
};

/// One control as asked and as the driver took it.
struct ControlOutcome {
  std::string key;        ///< the configuration key, e.g. "camera.exposure"
  std::string requested;  ///< what was asked, e.g. "off", "120", "4600 K"
  bool accepted = false;  ///< the backend's set() returned true
  double read_back = 0;   ///< the property's value read after setting it
  bool matches = false;   ///< the read-back value is what was asked
};

/// Sets the controls that `controls` holds on `capture`, automatic modes first (a driver
/// refuses a manual exposure, white balance or focus while its automatic mode is on), and
/// reads each back. With OpenCV's V4L2 backend, auto-exposure is CAP_PROP_AUTO_EXPOSURE 1
/// (V4L2_EXPOSURE_MANUAL) for off and 3 (V4L2_EXPOSURE_APERTURE_PRIORITY) for on; the other
/// switches are 0 and 1. Returns one outcome per control set, in that order.
[[nodiscard]] std::vector<ControlOutcome> apply_camera_controls(CaptureProperties& capture,
                                                                const CameraControls& controls);

/// The outcomes as one line for the program's start-up message, e.g. "camera.auto_exposure =
/// off: accepted (reads 1); camera.exposure = 120: refused (reads 250)"; empty for none.
[[nodiscard]] std::string describe_controls(const std::vector<ControlOutcome>& outcomes);

}  // namespace markerservo
