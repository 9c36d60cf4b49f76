#include "markerservo/source/camera_controls.hpp"

#include <fmt/format.h>

#include <cmath>
#include <opencv2/videoio.hpp>

namespace markerservo {
namespace {

// OpenCV's V4L2 backend passes CAP_PROP_AUTO_EXPOSURE to V4L2_CID_EXPOSURE_AUTO's menu.
constexpr double kV4l2ExposureManual = 1;
constexpr double kV4l2ExposureAperturePriority = 3;

ControlOutcome set_one(CaptureProperties& capture, int id, const std::string& key,
                       const std::string& requested, double value) {
  ControlOutcome o;
  o.key = key;
  o.requested = requested;
  o.accepted = capture.set(id, value);
  o.read_back = capture.get(id);
  o.matches = std::abs(o.read_back - value) <= 1e-6 * std::max(1.0, std::abs(value));
  return o;
}

}  // namespace

std::vector<ControlOutcome> apply_camera_controls(CaptureProperties& capture,
                                                  const CameraControls& c) {
  std::vector<ControlOutcome> out;
  const auto flag = [&](int id, const char* key, const std::optional<bool>& on, double v_on,
                        double v_off) {
    if (on) out.push_back(set_one(capture, id, key, *on ? "on" : "off", *on ? v_on : v_off));
  };
  const auto value = [&](int id, const char* key, const std::optional<double>& v,
                         const char* unit) {
    if (v) out.push_back(set_one(capture, id, key, fmt::format("{:g}{}", *v, unit), *v));
  };
  // The automatic modes first: a manual value is refused while its automatic mode is on.
  flag(cv::CAP_PROP_AUTO_EXPOSURE, "camera.auto_exposure", c.auto_exposure,
       kV4l2ExposureAperturePriority, kV4l2ExposureManual);
  flag(cv::CAP_PROP_AUTO_WB, "camera.auto_white_balance", c.auto_white_balance, 1, 0);
  flag(cv::CAP_PROP_AUTOFOCUS, "camera.autofocus", c.autofocus, 1, 0);
  value(cv::CAP_PROP_EXPOSURE, "camera.exposure", c.exposure, "");
  value(cv::CAP_PROP_GAIN, "camera.gain", c.gain, "");
  value(cv::CAP_PROP_WB_TEMPERATURE, "camera.white_balance_k", c.white_balance_k, " K");
  value(cv::CAP_PROP_FOCUS, "camera.focus", c.focus, "");
  return out;
}

std::string describe_controls(const std::vector<ControlOutcome>& outcomes) {
  std::string text;
  for (const ControlOutcome& o : outcomes) {
    if (!text.empty()) text += "; ";
    const char* verdict = !o.accepted ? "refused"
                          : o.matches ? "accepted"
                                      : "accepted, but the driver changed it";
    text += fmt::format("{} = {}: {} (reads {:g})", o.key, o.requested, verdict, o.read_back);
  }
  return text;
}

}  // namespace markerservo
