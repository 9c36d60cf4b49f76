#include "markerservo/view/live_view.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <opencv2/highgui.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "markerservo/core/error.hpp"
#include "markerservo/eval/overlay.hpp"

namespace markerservo {
namespace {

std::string trim(const std::string& s) {
  const std::size_t a = s.find_first_not_of(" \t");
  if (a == std::string::npos) return {};
  const std::size_t b = s.find_last_not_of(" \t");
  return s.substr(a, b - a + 1);
}

bool parse_int(const std::string& text, int& out) {
  if (text.empty() || text.size() > 9) return false;
  for (const char c : text) {
    if (std::isdigit(static_cast<unsigned char>(c)) == 0) return false;
  }
  out = std::stoi(text);
  return true;
}

void outlined_text(cv::Mat& image, const std::string& text, cv::Point at, double scale,
                   const cv::Scalar& colour) {
  cv::putText(image, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, {0, 0, 0}, 3, cv::LINE_AA);
  cv::putText(image, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, colour, 1, cv::LINE_AA);
}

}  // namespace

cv::Mat compose_live_view(const cv::Mat& frame, const Detection& detection,
                          const std::optional<Detection>& armed, const Vector6d& twist,
                          const LimitsConfig& limits, const LiveStatus& status) {
  cv::Mat image = frame.clone();
  if (armed) draw_armed(image, *armed);
  draw_detection(image, detection);
  draw_twist_bars(image, twist, limits.linear_speed, limits.angular_speed,
                  "twist: " + status.law_status);
  const std::string line =
      fmt::format("{} | {} ({}) | {}/4 markers | {:.1f} fps | {:.1f} ms",
                  status.armed ? "ARMED" : "not armed", status.enabled ? "ENABLED" : "disabled",
                  status.enable_source, status.found, status.fps, status.latency_ms);
  outlined_text(image, line, {8, 42}, 0.5, {255, 255, 255});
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

KeyScript parse_key_script(const std::string& text) {
  KeyScript keys;
  std::stringstream ss(text);
  std::string item;
  const auto bad = [&](const std::string& why) {
    return Error(fmt::format("--keys = \"{}\": {}", text, why));
  };
  while (std::getline(ss, item, ',')) {
    const std::size_t at = item.rfind('@');
    if (at == std::string::npos) throw bad("each item must be KEY@FRAME, e.g. a@10");
    const std::string raw_key = item.substr(0, at);
    const std::string key = trim(raw_key);
    // FRAME, or FROM-TO for a key held down (the OS's auto-repeat sends it every frame).
    const std::string frames = trim(item.substr(at + 1));
    const std::size_t dash = frames.find('-');
    int frame = 0, last = 0;
    if (!parse_int(trim(frames.substr(0, dash)), frame) ||
        (dash != std::string::npos && !parse_int(trim(frames.substr(dash + 1)), last))) {
      throw bad(fmt::format("\"{}\": FRAME must be a non-negative integer or FROM-TO", trim(item)));
    }
    if (dash == std::string::npos) last = frame;
    if (last < frame) throw bad(fmt::format("\"{}\": TO must not be before FROM", trim(item)));
    int code = 0;
    if (key == "space" || (key.empty() && !raw_key.empty())) {
      code = ' ';
    } else if (key == "esc") {
      code = 27;
    } else if (key.size() == 1 && std::isprint(static_cast<unsigned char>(key[0])) != 0) {
      code = static_cast<unsigned char>(key[0]);
    } else {
      throw bad(fmt::format("\"{}\": KEY must be one character, space or esc", trim(item)));
    }
    for (int f = frame; f <= last; ++f) {
      if (!keys.emplace(f, code).second) throw bad(fmt::format("two keys at frame {}", f));
    }
  }
  return keys;
}

ScreenshotSpec parse_screenshot_spec(const std::string& text) {
  const std::size_t at = text.rfind('@');
  ScreenshotSpec spec;
  if (at == std::string::npos || at == 0 || !parse_int(text.substr(at + 1), spec.frame)) {
    throw Error(fmt::format("--screenshot = {}: must be FILE@FRAME, e.g. view.png@30", text));
  }
  spec.file = text.substr(0, at);
  return spec;
}

cv::Rect parse_roi(const std::string& text) {
  std::stringstream ss(text);
  std::string item;
  std::vector<int> v;
  while (std::getline(ss, item, ',')) {
    int n = 0;
    if (!parse_int(trim(item), n)) {
      v.clear();
      break;
    }
    v.push_back(n);
  }
  if (v.size() != 4 || v[2] <= 0 || v[3] <= 0) {
    throw Error(fmt::format("--roi = {}: must be x,y,w,h in pixels with w, h > 0", text));
  }
  return {v[0], v[1], v[2], v[3]};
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
