#include "markerservo/view/live_view.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <opencv2/highgui.hpp>
#include <opencv2/imgproc.hpp>

#include "markerservo/core/error.hpp"
#include "markerservo/view/overlay.hpp"

namespace markerservo {
namespace {

void outlined_text(cv::Mat& image, const std::string& text, cv::Point at, double scale,
                   const cv::Scalar& colour) {
  cv::putText(image, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, {0, 0, 0}, 3, cv::LINE_AA);
  cv::putText(image, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, colour, 1, cv::LINE_AA);
}

}  // namespace

std::pair<std::string, std::string> live_status_lines(const LiveStatus& status) {
  std::string first =
      fmt::format("{} | {} ({}) | {}/4 markers | {:.1f} fps | {:.1f} ms",
                  status.armed ? "ARMED" : "not armed", status.enabled ? "ENABLED" : "disabled",
                  status.enable_source, status.found, status.fps, status.latency_ms);
  std::string second;
  if (std::isfinite(status.command_latency_ms)) {
    second = fmt::format("capture->command {:.1f} ms, median of the last second",
                         status.command_latency_ms);
  }
  return {first, second};
}

cv::Mat compose_live_view(const cv::Mat& frame, const Detection& detection,
                          const std::optional<Detection>& armed, const Vector6d& twist,
                          const LimitsSettings& limits, const LiveStatus& status) {
  cv::Mat image = frame.clone();
  if (armed) draw_armed(image, *armed);
  draw_detection(image, detection);
  draw_twist_bars(image, twist, limits.linear_speed, limits.angular_speed,
                  "twist: " + status.law_status);
  const auto [line, latency] = live_status_lines(status);
  outlined_text(image, line, {8, 42}, 0.5, {255, 255, 255});
  if (!latency.empty()) outlined_text(image, latency, {8, 62}, 0.5, {255, 255, 255});
  // The dead-man indicator: a filled box that reads at a glance.
  const std::string label = status.enabled ? "ENABLED" : "disabled";
  int baseline = 0;
  const cv::Size size = cv::getTextSize(label, cv::FONT_HERSHEY_SIMPLEX, 0.7, 2, &baseline);
  const cv::Rect box(image.cols - size.width - 22, 6, size.width + 16, size.height + 14);
  cv::rectangle(image, box, status.enabled ? cv::Scalar(0, 170, 0) : cv::Scalar(90, 90, 90),
                cv::FILLED);
  cv::putText(image, label, {box.x + 8, box.y + box.height - 7}, cv::FONT_HERSHEY_SIMPLEX, 0.7,
              {255, 255, 255}, 2, cv::LINE_AA);
  return image;
}

const char* calibration_keys_help() {
  return "n/Enter: accept, next  s: skip  q: finish, write the accepted  Esc: abandon, write "
         "nothing  drag: auto range";
}

cv::Mat compose_calibration_view(const cv::Mat& frame, const cv::Mat& mask,
                                 const std::string& colour, const HsvRange& range,
                                 const cv::Rect& roi) {
  cv::Mat left = frame.clone();
  if (roi.area() > 0) cv::rectangle(left, roi, {0, 255, 255}, 1);
  cv::Mat right;
  cv::cvtColor(mask, right, cv::COLOR_GRAY2BGR);
  cv::Mat image;
  cv::hconcat(left, right, image);
  const std::string line =
      fmt::format("{}: h [{}, {}]{} s [{}, {}] v [{}, {}]", colour, range.h_lo, range.h_hi,
                  range.wraps() ? " (wraps)" : "", range.s_lo, range.s_hi, range.v_lo, range.v_hi);
  outlined_text(image, line, {8, 22}, 0.6, {255, 255, 255});
  outlined_text(image, calibration_keys_help(), {8, image.rows - 10}, 0.5, {255, 255, 255});
  return image;
}

const char* camera_calibration_keys_help() {
  return "space: take this view  a: automatic on/off  q/Enter: calibrate  Esc: abandon";
}

cv::Mat compose_camera_calibration_view(const cv::Mat& frame, const CalibrationTarget& target,
                                        const CalibrationView& view,
                                        const std::vector<CalibrationView>& views,
                                        const TargetViewStatus& status) {
  cv::Mat image = frame.clone();
  int n = 0;
  for (const CalibrationView& v : views) {
    if (v.status != ViewStatus::taken) continue;
    const cv::Scalar colour = coverage_colour(n++);
    for (const cv::Point2f& p : v.found.points) {
      cv::circle(image, cv::Point(cvRound(p.x * 16), cvRound(p.y * 16)), 2 * 16, colour, cv::FILLED,
                 cv::LINE_AA, 4);
    }
  }
  const bool takeable = view.status == ViewStatus::taken;
  const cv::Scalar colour = takeable ? cv::Scalar(0, 220, 0) : cv::Scalar(0, 140, 255);
  const TargetImage& found = view.found;
  for (std::size_t k = 0; k < found.points.size(); ++k) {
    const cv::Point at(cvRound(found.points[k].x * 16), cvRound(found.points[k].y * 16));
    // Joined to the next point of its row when the view shows that one too.
    const bool row_goes_on = (found.ids[k] + 1) % target.columns != 0;
    if (k + 1 < found.points.size() && row_goes_on && found.ids[k + 1] == found.ids[k] + 1) {
      const cv::Point next(cvRound(found.points[k + 1].x * 16),
                           cvRound(found.points[k + 1].y * 16));
      cv::line(image, at, next, colour, 1, cv::LINE_AA, 4);
    }
    cv::circle(image, at, 4 * 16, colour, 2, cv::LINE_AA, 4);
  }
  outlined_text(image,
                fmt::format("{} views taken (at least {}) | automatic {}", status.taken,
                            status.needed, status.automatic ? "on" : "off"),
                {8, 22}, 0.5, {255, 255, 255});
  outlined_text(image, "this frame: " + status.verdict, {8, 44}, 0.5,
                takeable ? cv::Scalar(120, 255, 120) : cv::Scalar(255, 255, 255));
  outlined_text(image, camera_calibration_keys_help(), {8, image.rows - 10}, 0.45, {255, 255, 255});
  return image;
}

bool display_available() {
  const char* x = std::getenv("DISPLAY");
  const char* w = std::getenv("WAYLAND_DISPLAY");
  return (x != nullptr && *x != '\0') || (w != nullptr && *w != '\0');
}

namespace {

/// Runs a window in a child process; empty when it worked, else why not.
std::string probe_window(const std::string& name, double timeout_s) {
  int err[2];
  if (::pipe(err) != 0) return "cannot make a pipe to test the display";
  const pid_t child = ::fork();
  if (child < 0) {
    ::close(err[0]);
    ::close(err[1]);
    return "cannot fork to test the display";
  }
  if (child == 0) {
    ::dup2(err[1], STDERR_FILENO);
    ::dup2(err[1], STDOUT_FILENO);
    ::close(err[0]);
    int code = 0;
    try {
      cv::namedWindow(name + " (display test)", cv::WINDOW_AUTOSIZE);
      cv::waitKey(1);
      cv::destroyAllWindows();
    } catch (const cv::Exception& e) {
      const std::string text = e.err + "\n";
      (void)!::write(STDERR_FILENO, text.data(), text.size());
      code = 1;
    }
    ::_exit(code);
  }
  ::close(err[1]);
  std::string output;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  int status = 0;
  bool done = false;
  while (!done) {
    pollfd p{err[0], POLLIN, 0};
    if (::poll(&p, 1, 50) > 0) {
      char buffer[512];
      const ssize_t n = ::read(err[0], buffer, sizeof buffer);
      if (n > 0 && output.size() < 4096) output.append(buffer, static_cast<std::size_t>(n));
    }
    done = ::waitpid(child, &status, WNOHANG) == child;
    if (!done && std::chrono::steady_clock::now() > deadline) {
      ::kill(child, SIGKILL);
      ::waitpid(child, &status, 0);
      ::close(err[0]);
      return fmt::format("opening a test window took more than {:g} s", timeout_s);
    }
  }
  ::close(err[0]);
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return {};
  std::string first = output.substr(0, output.find('\n'));
  if (first.empty()) first = "a test window failed";
  return first;
}

}  // namespace

bool window_closed(const std::string& name) {
  const double visible = cv::getWindowProperty(name, cv::WND_PROP_VISIBLE);
  return visible >= 0 && visible < 0.5;
}

void open_window_or_throw(const std::string& name, double timeout_s) {
  if (!display_available()) {
    throw Error("no display (neither DISPLAY nor WAYLAND_DISPLAY is set)");
  }
  if (const std::string why = probe_window(name, timeout_s); !why.empty()) {
    throw Error(fmt::format("no display ({})", why));
  }
  try {
    cv::namedWindow(name, cv::WINDOW_AUTOSIZE);
  } catch (const cv::Exception& e) {
    throw Error(fmt::format("no display ({})", e.err));
  }
}

}  // namespace markerservo
