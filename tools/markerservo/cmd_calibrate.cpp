// `markerservo calibrate`: the thesis's calibration window (appendix A) and the automatic
// range of a rectangle over a marker, written into the config file.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/highgui.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <sstream>

#include "commands.hpp"
#include "common.hpp"
#include "markerservo/classify/auto_range.hpp"
#include "markerservo/classify/hsv_threshold.hpp"
#include "markerservo/config/config_edit.hpp"
#include "markerservo/core/error.hpp"
#include "markerservo/synth/synth_source.hpp"
#include "markerservo/view/live_view.hpp"
#include "view_hooks.hpp"

namespace markerservo::cli {
namespace {

constexpr const char* kWindow = "markerservo calibrate";

struct CalibrateArgs {
  std::string config;
  std::string input = "0";
  std::string colour;
  bool headless = false;
  std::string roi;
  int frame = 0;
  bool write = false;
  bool force = false;
  std::string output;
  std::string keys;
  std::string screenshot;
  CaptureOptions capture;
};

std::string show(const HsvRange& r) {
  return fmt::format("h [{}, {}]{} s [{}, {}] v [{}, {}]", r.h_lo, r.h_hi,
                     r.wraps() ? " (wraps through 0)" : "", r.s_lo, r.s_hi, r.v_lo, r.v_hi);
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(fmt::format("--config = {}: cannot read this file", path));
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

const Colour& find_colour(const Config& config, const std::string& name) {
  std::vector<std::string> names;
  for (const Colour& c : config.board.colours) {
    if (c.name == name) return c;
    names.push_back(c.name);
  }
  throw Error(fmt::format("--colour = {}: must be one of the configured colours ({})", name,
                          fmt::join(names, ", ")));
}

cv::Rect checked_roi(const std::string& text, cv::Size frame) {
  const cv::Rect roi = parse_roi(text);
  if ((roi & cv::Rect({0, 0}, frame)) != roi) {
    throw Error(fmt::format("--roi = {}: must lie inside the {}x{} frame", text, frame.width,
                            frame.height));
  }
  return roi;
}

/// The automatic range of `roi` in `frame` and its check against the configured colours,
/// with what it covers and what the rectangle held, printed.
struct AutoRange {
  HsvRange range;
  RangeCheck check;
};

AutoRange auto_range(const cv::Mat& frame, const cv::Rect& roi, const Colour& colour,
                     const Config& config) {
  cv::Mat frame_hsv;
  cv::cvtColor(frame, frame_hsv, cv::COLOR_BGR2HSV);
  const cv::Mat hsv = frame_hsv(roi);
  AutoRange a;
  a.range = estimate_hsv_range(hsv);
  a.check = check_auto_range(frame_hsv, roi, a.range, colour, config.board.colours);
  fmt::print(
      "calibrate: {}: {} from the {}x{} rectangle at ({}, {}), {:.1f} % of its pixels "
      "inside (was {}, {:.1f} %)\n",
      colour.name, show(a.range), roi.width, roi.height, roi.x, roi.y,
      100 * fraction_inside(hsv, a.range), show(colour.hsv),
      100 * fraction_inside(hsv, colour.hsv));
  const double h = a.check.mean_hsv[0];
  fmt::print(
      "calibrate: {}: the rectangle holds mean h {}, s {:.0f}, v {:.0f}, {:.0f} % grey "
      "pixels; the range takes {:.1f} % of the rest of the frame\n",
      colour.name, std::isnan(h) ? std::string("- (all grey)") : fmt::format("{:.0f}", h),
      a.check.mean_hsv[1], a.check.mean_hsv[2], 100 * a.check.grey_share,
      100 * a.check.frame_share);
  return a;
}

/// Why the range of a rectangle is refused, one line: "the rectangle ...; the range ...".
std::string refusal(const RangeCheck& check) {
  return fmt::format("{}", fmt::join(check.problems, "; "));
}

/// Writes the accepted ranges into the config text, to --output or (with --write) --config.
void write_ranges(const CalibrateArgs& a, std::string text,
                  const std::vector<std::pair<std::string, HsvRange>>& ranges) {
  const std::string target = !a.output.empty() ? a.output : (a.write ? a.config : "");
  if (target.empty()) {
    fmt::print("calibrate: nothing written (no --write or --output)\n");
    return;
  }
  bool comments = true;
  for (const auto& [name, range] : ranges) {
    ConfigEdit edit = set_colour_range(text, name, range, a.config.empty() ? "config" : a.config);
    comments = comments && edit.comments_kept;
    text = std::move(edit.text);
  }
  std::ofstream out(target);
  out << text;
  if (!out) {
    throw Failure(fmt::format("{} = {}: cannot write this file",
                              a.output.empty() ? "--config" : "--output", target));
  }
  fmt::print("calibrate: wrote {} ({} colour{}; {})\n", target, ranges.size(),
             ranges.size() == 1 ? "" : "s",
             comments ? "only their lines changed, comments kept"
                      : "rewritten from the parsed config, comments lost");
}

/// The frames of the input up to and including --frame.
cv::Mat frame_at(FrameSource& source, int index, const std::string& input) {
  cv::Mat frame;
  for (int i = 0; i <= index; ++i) {
    std::optional<cv::Mat> f = source.next();
    if (!f) {
      throw Error(
          fmt::format("--frame = {}: {} has only {} frames", index, hide_passwords(input), i));
    }
    frame = std::move(*f);
  }
  return frame;
}

int run_headless(const CalibrateArgs& a, const Config& config, const std::string& text) {
  if (a.roi.empty() || a.colour.empty()) {
    throw Error("--headless: needs --roi x,y,w,h and --colour NAME (the rectangle over a marker)");
  }
  const Colour& colour = find_colour(config, a.colour);
  std::unique_ptr<FrameSource> source = open_input_for("calibrate", a.input, config, a.capture);
  const cv::Mat frame = frame_at(*source, a.frame, a.input);
  const cv::Rect roi = checked_roi(a.roi, frame.size());
  const AutoRange range = auto_range(frame, roi, colour, config);
  if (!range.check.usable()) {
    if (!a.force) {
      // A run-time failure, not bad usage: the options were right, the rectangle was not.
      fmt::print(stderr,
                 "markerservo: failed: calibrate: {}: {} not written: {}. Put the rectangle on "
                 "the {} marker's inner square, or give --force to write it anyway\n",
                 colour.name, show(range.range), refusal(range.check), colour.name);
      return 1;
    }
    fmt::print(stderr, "calibrate: warning: {}: written anyway (--force): {}\n", colour.name,
               refusal(range.check));
  }
  write_ranges(a, text, {{colour.name, range.range}});
  return 0;
}

/// The mouse's rectangle on the frame half of the window.
struct Drag {
  cv::Size frame;
  cv::Point start;
  bool dragging = false;
  std::optional<cv::Rect> done;
};

void on_mouse(int event, int x, int y, int, void* user) {
  auto& drag = *static_cast<Drag*>(user);
  const cv::Point p(std::clamp(x, 0, drag.frame.width - 1),
                    std::clamp(y, 0, drag.frame.height - 1));
  if (event == cv::EVENT_LBUTTONDOWN) {
    drag.start = p;
    drag.dragging = true;
  } else if (event == cv::EVENT_LBUTTONUP && drag.dragging) {
    drag.dragging = false;
    const cv::Rect r(drag.start, p);
    if (r.width >= 2 && r.height >= 2) drag.done = r;
  }
}

void set_trackbars(const HsvRange& r) {
  cv::setTrackbarPos("h lo", kWindow, r.h_lo);
  cv::setTrackbarPos("h hi", kWindow, r.h_hi);
  cv::setTrackbarPos("s lo", kWindow, r.s_lo);
  cv::setTrackbarPos("s hi", kWindow, r.s_hi);
  cv::setTrackbarPos("v lo", kWindow, r.v_lo);
  cv::setTrackbarPos("v hi", kWindow, r.v_hi);
}

HsvRange read_trackbars() {
  return {cv::getTrackbarPos("h lo", kWindow), cv::getTrackbarPos("h hi", kWindow),
          cv::getTrackbarPos("s lo", kWindow), cv::getTrackbarPos("s hi", kWindow),
          cv::getTrackbarPos("v lo", kWindow), cv::getTrackbarPos("v hi", kWindow)};
}

int run_window(const CalibrateArgs& a, const Config& config, const std::string& text) {
  const KeyScript keys = a.keys.empty() ? KeyScript{} : parse_key_script(a.keys);
  std::optional<ScreenshotSpec> screenshot;
  if (!a.screenshot.empty()) screenshot = parse_screenshot_spec(a.screenshot);
  std::vector<Colour> colours;
  if (a.colour.empty()) {
    colours = config.board.colours;
  } else {
    colours.push_back(find_colour(config, a.colour));
  }
  if (!display_available()) {
    throw Error("no display (neither DISPLAY nor WAYLAND_DISPLAY is set): use --headless");
  }
  std::unique_ptr<FrameSource> source = open_input_for("calibrate", a.input, config, a.capture);
  cv::Mat frame = frame_at(*source, a.frame, a.input);
  open_window_or_headless(kWindow);
  // Six trackbars: the thesis's two for the hue (first above second: the wrap for red) and
  // the bounds of saturation and value.
  for (const char* name : {"h lo", "h hi"}) cv::createTrackbar(name, kWindow, nullptr, 180);
  for (const char* name : {"s lo", "s hi", "v lo", "v hi"}) {
    cv::createTrackbar(name, kWindow, nullptr, 255);
  }
  Drag drag;
  drag.frame = frame.size();
  cv::setMouseCallback(kWindow, on_mouse, &drag);
  std::optional<cv::Rect> roi;
  if (!a.roi.empty()) roi = checked_roi(a.roi, frame.size());

  std::vector<std::pair<std::string, HsvRange>> accepted;
  bool abandon = false, quit = false;
  int i = a.frame;
  for (std::size_t c = 0; c < colours.size() && !quit; ++c) {
    const Colour& colour = colours[c];
    set_trackbars(colour.hsv);
    if (roi && c == 0) set_trackbars(auto_range(frame, *roi, colour, config).range);
    fmt::print("calibrate: {}: {} (keys: {})\n", colour.name, show(colour.hsv),
               calibration_keys_help());
    for (bool next = false; !next; ++i) {
      if (source->live() || source->frame_count().value_or(1) > 1) {
        if (std::optional<cv::Mat> f = source->next()) frame = std::move(*f);
      }
      if (drag.done) {
        roi = *drag.done;
        drag.done.reset();
        set_trackbars(auto_range(frame, *roi, colour, config).range);
      }
      const HsvRange range = read_trackbars();
      cv::Mat hsv;
      cv::cvtColor(frame, hsv, cv::COLOR_BGR2HSV);
      const cv::Mat image = compose_calibration_view(frame, thesis_mask(hsv, range), colour.name,
                                                     range, roi.value_or(cv::Rect()));
      cv::imshow(kWindow, image);
      if (screenshot && screenshot->frame == i) {
        if (!cv::imwrite(screenshot->file, image)) {
          throw Error(fmt::format("--screenshot = {}: cannot write this image", a.screenshot));
        }
        fmt::print("calibrate: screenshot of frame {}: {}\n", i, screenshot->file);
      }
      int key = cv::waitKey(30);
      if (const auto it = keys.find(i); it != keys.end()) key = it->second;
      key = key < 0 ? -1 : key & 0xff;
      std::optional<RangeCheck> refused;
      if ((key == 'n' || key == 13 || key == 10) && roi && !a.force) {
        cv::Mat frame_hsv;
        cv::cvtColor(frame, frame_hsv, cv::COLOR_BGR2HSV);
        RangeCheck check = check_auto_range(frame_hsv, *roi, range, colour, config.board.colours);
        if (!check.usable()) refused = std::move(check);
      }
      if (refused) {
        fmt::print(
            "calibrate: frame {}: {} not accepted: {}; move the trackbars or drag another "
            "rectangle (--force accepts it anyway)\n",
            i, colour.name, refusal(*refused));
      } else if (key == 'n' || key == 13 || key == 10) {
        accepted.emplace_back(colour.name, range);
        fmt::print("calibrate: frame {}: {} accepted: {}\n", i, colour.name, show(range));
        next = true;
      } else if (key == 's') {
        fmt::print("calibrate: frame {}: {} skipped\n", i, colour.name);
        next = true;
      } else if (key == 'q' || key == 27 || window_closed(kWindow)) {
        abandon = key == 27;
        fmt::print("calibrate: frame {}: {}\n", i,
                   abandon ? "abandoned (Esc), nothing written" : "finished (q)");
        quit = next = true;
      }
    }
  }
  cv::destroyAllWindows();
  if (!abandon && !accepted.empty()) write_ranges(a, text, accepted);
  if (!abandon && accepted.empty()) fmt::print("calibrate: no colour accepted, nothing written\n");
  return 0;
}

int run_calibrate(const CalibrateArgs& a) {
  if (a.write && a.config.empty()) throw Error("--write: needs --config, the file to write into");
  const std::string text =
      a.config.empty() ? std::string(default_config_text()) : read_text(a.config);
  const Config config = parse_config(text, a.config.empty() ? "built-in default config" : a.config);
  if (config.board.colours.empty()) {
    throw Error(fmt::format("board.kind = {}: a tag board has no colours to calibrate",
                            enum_name(config.board.kind)));
  }
  return a.headless ? run_headless(a, config, text) : run_window(a, config, text);
}

}  // namespace

Action add_calibrate(CLI::App& app) {
  auto args = std::make_shared<CalibrateArgs>();
  CLI::App* sub = app.add_subcommand(
      "calibrate",
      "Calibrate the marker colours: the thesis's window with hue trackbars and the binary "
      "preview, or the automatic range of a rectangle over a marker (drag it in the window, "
      "or --roi with --headless), written into the config file.");
  sub->add_option("--config", args->config, "configuration file to start from (default: built-in)");
  sub->add_option("--input", args->input,
                  "frames: a camera (0, /dev/video0), a video, images or synth:...")
      ->capture_default_str();
  sub->add_option("--colour", args->colour, "calibrate only this colour (default: each in turn)");
  sub->add_flag("--headless", args->headless, "no window: the range of --roi, written at once");
  sub->add_option("--roi", args->roi,
                  "rectangle over the marker, x,y,w,h [px]: its pixels give the range");
  require_integer(sub->add_option("--frame", args->frame, "use this frame of the input (from 0)")
                      ->capture_default_str(),
                  0);
  sub->add_flag("--write", args->write, "write the ranges into the --config file");
  sub->add_flag("--force", args->force,
                "write (or accept) a rectangle's range even when it is refused: a mostly grey "
                "rectangle, a range overlapping another colour or taking much of the frame");
  sub->add_option("--output", args->output, "write the config with the new ranges to this file");
  sub->add_option("--keys", args->keys,
                  "test hook: key presses injected at frame numbers, \"n@5,q@9\"");
  sub->add_option("--screenshot", args->screenshot, "write the window's image at a frame, FILE@N");
  require_integer(sub->add_option("--width", args->capture.width, "camera input: frame width [px]"),
                  1);
  require_integer(
      sub->add_option("--height", args->capture.height, "camera input: frame height [px]"), 1);
  require_number(sub->add_option("--fps", args->capture.fps, "camera input: frame rate [1/s]"), 0.0,
                 std::numeric_limits<double>::infinity(), true);
  return [args] { return run_calibrate(*args); };
}

}  // namespace markerservo::cli
