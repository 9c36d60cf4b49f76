// `markerservo calibrate-camera`: the camera's intrinsics and distortion from views of a
// chessboard or a circle grid, written into the config file.
#include <fmt/format.h>

#include <algorithm>
#include <fstream>
#include <limits>
#include <opencv2/highgui.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "commands.hpp"
#include "common.hpp"
#include "markerservo/config/config_edit.hpp"
#include "markerservo/core/camera_calibration.hpp"
#include "markerservo/core/error.hpp"
#include "markerservo/synth/synth_source.hpp"
#include "markerservo/view/live_view.hpp"
#include "view_hooks.hpp"

namespace markerservo::cli {
namespace {

struct CalibrateCameraArgs {
  std::string config;
  std::string input;
  TargetArgs target;
  CameraCalibrationOptions options;
  int every = 1;
  int frames = 0;
  std::string coverage = "camera_coverage.png";
  bool write = false;
  std::string output;
  CaptureOptions capture;
  bool window = false;
  std::string keys;
  std::string screenshot;
};

constexpr const char* kWindow = "markerservo calibrate-camera";

std::string read_config_text(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(fmt::format("--config = {}: cannot read this file", path));
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// One line for a view: what became of it and why.
std::string view_line(const CalibrationView& v, const CalibrateCameraArgs& a,
                      const std::vector<int>& frames, cv::Size size) {
  switch (v.status) {
    case ViewStatus::taken:
      return fmt::format("taken ({} points, edges {:.1f} px wide{})", v.found.points.size(),
                         v.edge_width_px,
                         v.nearest < 0 ? std::string()
                                       : fmt::format(", {:.0f} px from frame {}", v.shift_px,
                                                     frames[static_cast<std::size_t>(v.nearest)]));
    case ViewStatus::not_found:
      return a.target.pattern == "charuco"
                 ? fmt::format("skipped: fewer than {} of the target's corners are found",
                               min_charuco_points(target_of(a.target)))
                 : "skipped: the whole target is not found";
    case ViewStatus::blurred:
      return fmt::format("rejected: blurred (edges {:.1f} px wide, above --max-edge-px {:g})",
                         v.edge_width_px, a.options.max_edge_width_px);
    case ViewStatus::duplicate:
      return fmt::format(
          "rejected: a duplicate of frame {} (moved {:.1f} px, under --min-shift-px {:g})",
          frames[static_cast<std::size_t>(v.nearest)], v.shift_px, a.options.min_shift_px);
    case ViewStatus::wrong_size:
      return fmt::format("skipped: not the {}x{} of the first view with the target", size.width,
                         size.height);
  }
  return "?";
}

/// Gives every --every'th frame to the calibrator, reporting each.
void collect(const CalibrateCameraArgs& a, FrameSource& source, CameraCalibrator& calibrator,
             std::vector<int>& frames) {
  for (int frame = 0; a.frames == 0 || frame < a.frames; ++frame) {
    std::optional<cv::Mat> image = source.next();
    if (!image) break;
    if (frame % a.every != 0) continue;
    frames.push_back(frame);
    const CalibrationView& v = calibrator.add_view(*image);
    fmt::print("calibrate-camera: frame {}: {}\n", frame,
               view_line(v, a, frames, calibrator.image_size()));
  }
}

/// What the window's status line says of a view not (yet) taken.
std::string verdict(const CalibrationView& v, const CalibrateCameraArgs& a,
                    const std::vector<int>& frames) {
  switch (v.status) {
    case ViewStatus::taken:
      return "new: space takes it";
    case ViewStatus::not_found:
      return a.target.pattern == "charuco" ? "too few corners" : "no whole target";
    case ViewStatus::blurred:
      return fmt::format("blurred (edges {:.1f} px wide)", v.edge_width_px);
    case ViewStatus::duplicate:
      return fmt::format("as frame {} (moved {:.0f} px): move the target",
                         frames[static_cast<std::size_t>(v.nearest)], v.shift_px);
    case ViewStatus::wrong_size:
      return "another frame size";
  }
  return "?";
}

/// The live window: each frame with its verdict and the views taken so far; a view is taken
/// with space, or as soon as it is new and sharp while automatic taking is on (a toggles it);
/// q or Enter ends the taking, Esc abandons. False when abandoned.
bool collect_in_window(const CalibrateCameraArgs& a, FrameSource& source,
                       CameraCalibrator& calibrator, std::vector<int>& frames) {
  const KeyScript keys = a.keys.empty() ? KeyScript{} : parse_key_script(a.keys);
  std::optional<ScreenshotSpec> screenshot;
  if (!a.screenshot.empty()) screenshot = parse_screenshot_spec(a.screenshot);
  try {
    open_window_or_throw(kWindow);
  } catch (const Error& e) {
    throw Error(fmt::format("--window: {}", e.what()));
  }
  fmt::print("calibrate-camera: window (keys: {})\n", camera_calibration_keys_help());
  bool automatic = true;
  for (int frame = 0; a.frames == 0 || frame < a.frames; ++frame) {
    std::optional<cv::Mat> image = source.next();
    if (!image) break;
    CalibrationView v = calibrator.judge(*image);
    int key = cv::waitKey(1);
    if (const auto it = keys.find(frame); it != keys.end()) key = it->second;
    key = key < 0 ? -1 : key & 0xff;
    if (key == 'a') {
      automatic = !automatic;
      fmt::print("calibrate-camera: frame {}: automatic taking {}\n", frame,
                 automatic ? "on" : "off");
    }
    std::string said = verdict(v, a, frames);
    if (v.status == ViewStatus::taken && (automatic || key == ' ')) {
      frames.push_back(frame);
      const CalibrationView& taken = calibrator.record(std::move(v));
      fmt::print("calibrate-camera: frame {}: {}\n", frame,
                 view_line(taken, a, frames, calibrator.image_size()));
      v = taken;
      said = "taken";
    } else if (key == ' ') {
      fmt::print("calibrate-camera: frame {}: not taken: {}\n", frame, said);
    }
    const cv::Mat shown =
        compose_camera_calibration_view(*image, calibrator.target(), v, calibrator.views(),
                                        {calibrator.taken(), a.options.min_views, automatic, said});
    cv::imshow(kWindow, shown);
    if (screenshot && screenshot->frame == frame) {
      if (!cv::imwrite(screenshot->file, shown)) {
        throw Error(fmt::format("--screenshot = {}: cannot write this image", a.screenshot));
      }
      fmt::print("calibrate-camera: screenshot of frame {}: {}\n", frame, screenshot->file);
    }
    if (key == 27) {
      cv::destroyAllWindows();
      fmt::print("calibrate-camera: frame {}: abandoned (Esc), nothing written\n", frame);
      return false;
    }
    if (key == 'q' || key == 13 || key == 10 || window_closed(kWindow)) {
      fmt::print("calibrate-camera: frame {}: taking ended, {} views taken\n", frame,
                 calibrator.taken());
      break;
    }
  }
  cv::destroyAllWindows();
  return true;
}

void write_text(const std::string& option, const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  if (!out) throw Failure(fmt::format("{} = {}: cannot write this file", option, path));
}

int run_calibrate_camera(const CalibrateCameraArgs& a) {
  if (a.write && a.config.empty()) throw Error("--write: needs --config, the file to write into");
  const CalibrationTarget target = target_of(a.target);
  CameraCalibrator calibrator = for_keys({{"--max-edge-px", "max_edge_width_px"},
                                          {"--min-shift-px", "min_shift_px"},
                                          {"--max-rms-px", "max_rms_px"}},
                                         [&] { return CameraCalibrator(target, a.options); });
  const std::string text =
      a.config.empty() ? std::string(default_config_text()) : read_config_text(a.config);
  const std::string origin = a.config.empty() ? "built-in default config" : a.config;
  const Config config = for_flag("--config", a.config, [&] { return parse_config(text, origin); });
  const std::string target_file = !a.output.empty() ? a.output : (a.write ? a.config : "");
  if (!a.output.empty()) check_writable_file("--output", a.output);
  if (!a.coverage.empty()) check_writable_file("--coverage", a.coverage);

  std::unique_ptr<FrameSource> source =
      open_input_for("calibrate-camera", a.input, config, a.capture);
  fmt::print("calibrate-camera: {}; a {}\n", source->description(), describe_target(target));
  std::vector<int> frames;  // the frame number of each view given
  if (a.window) {
    if (!collect_in_window(a, *source, calibrator, frames)) return 0;
  } else {
    collect(a, *source, calibrator, frames);
  }
  if (source->skipped() > 0) {
    fmt::print("calibrate-camera: {} frames could not be decoded and were skipped\n",
               source->skipped());
  }
  const auto count = [&](ViewStatus s) {
    return std::count_if(calibrator.views().begin(), calibrator.views().end(),
                         [s](const CalibrationView& v) { return v.status == s; });
  };
  const std::string tally =
      fmt::format("{} view{}: {} taken, {} without the whole target, {} blurred, {} duplicate{}{}",
                  calibrator.views().size(), calibrator.views().size() == 1 ? "" : "s",
                  calibrator.taken(), count(ViewStatus::not_found), count(ViewStatus::blurred),
                  count(ViewStatus::duplicate), count(ViewStatus::duplicate) == 1 ? "" : "s",
                  count(ViewStatus::wrong_size) > 0
                      ? fmt::format(", {} of another size", count(ViewStatus::wrong_size))
                      : std::string());
  fmt::print("calibrate-camera: {}\n", tally);
  if (!a.coverage.empty() && calibrator.taken() > 0) {
    const cv::Mat picture = coverage_image(calibrator.image_size(), target, calibrator.views());
    if (!cv::imwrite(a.coverage, picture)) {
      throw Failure(fmt::format("--coverage = {}: cannot write this image", a.coverage));
    }
    fmt::print("calibrate-camera: coverage of the taken views: {}\n", a.coverage);
  }
  const std::optional<CameraCalibration> result = calibrator.calibrate();
  if (!result) {
    throw Failure(fmt::format(
        "calibrate-camera: {} views taken, at least {} needed ({}); nothing written. Show the "
        "target whole, sharp and from other places and angles",
        calibrator.taken(), a.options.min_views, tally));
  }
  for (std::size_t i = 0; i < result->view_indices.size(); ++i) {
    fmt::print("calibrate-camera: frame {}: reprojection RMS {:.3f} px\n",
               frames[static_cast<std::size_t>(result->view_indices[i])], result->view_rms_px[i]);
  }
  const CameraModel& c = result->camera;
  const auto& d = c.distortion;
  fmt::print(
      "calibrate-camera: {}x{}: fx {:.2f}, fy {:.2f}, cx {:.2f}, cy {:.2f} px; distortion k1 "
      "{:.5f}, k2 {:.5f}, p1 {:.5f}, p2 {:.5f}, k3 {:.5f}; {:.1f} deg horizontal field of view\n",
      c.width, c.height, c.fx, c.fy, c.cx, c.cy, d[0], d[1], d[2], d[3], d[4], c.hfov_deg());
  fmt::print("calibrate-camera: reprojection RMS {:.3f} px over {} views\n", result->rms_px,
             result->view_indices.size());
  if (!calibrator.accepted(*result)) {
    throw Failure(fmt::format(
        "calibrate-camera: reprojection RMS {:.3f} px, above --max-rms-px {:g}; nothing "
        "written. Check --rows, --columns and the pattern, or take sharper views",
        result->rms_px, a.options.max_rms_px));
  }
  if (target_file.empty()) {
    fmt::print("calibrate-camera: nothing written (no --write or --output)\n");
    return 0;
  }
  const ConfigEdit edit =
      for_flag("--config", a.config, [&] { return set_camera_intrinsics(text, c, origin); });
  write_text(a.output.empty() ? "--config" : "--output", target_file, edit.text);
  fmt::print("calibrate-camera: wrote {} (camera: {})\n", target_file,
             edit.comments_kept ? "only its lines changed, comments kept"
                                : "rewritten from the parsed config, comments lost");
  return 0;
}

}  // namespace

Action add_calibrate_camera(CLI::App& app) {
  auto args = std::make_shared<CalibrateCameraArgs>();
  CLI::App* sub = app.add_subcommand(
      "calibrate-camera",
      "Calibrate the camera's intrinsics (fx, fy, cx, cy) and distortion from views of a "
      "printed chessboard, circle grid or ChArUco board (`markerservo board --pattern ...` prints "
      "one): views "
      "without the whole target, blurred views and duplicates are left out; the result is "
      "written into the config file's camera section.");
  sub->add_option("--config", args->config, "configuration file to start from (default: built-in)")
      ->type_name("PATH");
  sub->add_option("--input", args->input,
                  "the views: a folder of images, a pattern like views/view_%03d.png, a video, "
                  "or a camera (0, /dev/video0; with --window to see and take the views)")
      ->required();
  add_target_options(sub, args->target);
  require_number(sub->add_option("--max-rms-px", args->options.max_rms_px,
                                 "refuse the calibration above this reprojection RMS [px]")
                     ->capture_default_str(),
                 0.0, std::numeric_limits<double>::infinity(), true);
  require_number(sub->add_option("--max-edge-px", args->options.max_edge_width_px,
                                 "reject a view whose edges are wider than this (blurred) [px]")
                     ->capture_default_str(),
                 0.0, std::numeric_limits<double>::infinity(), true);
  require_number(sub->add_option("--min-shift-px", args->options.min_shift_px,
                                 "reject a view whose points moved less than this from a taken "
                                 "view's (a duplicate) [px]")
                     ->capture_default_str(),
                 0.0);
  sub->add_flag("--k3", args->options.estimate_k3,
                "estimate k3 too (default: k1, k2, p1, p2, with k3 = 0)");
  require_integer(sub->add_option("--every", args->every, "use every Nth frame (for a video)")
                      ->capture_default_str(),
                  1);
  require_integer(sub->add_option("--frames", args->frames, "read at most N frames (default: all)"),
                  0);
  sub->add_option("--coverage", args->coverage,
                  "PNG of where the taken views' points were, one colour per view; \"\" for none")
      ->capture_default_str();
  sub->add_flag("--write", args->write, "write the camera into the --config file");
  sub->add_option("--output", args->output, "write the config with the new camera to this file");
  sub->add_flag("--window", args->window,
                "show each frame with its verdict and the views taken so far; take views with "
                "space or automatically (a toggles), q/Enter to calibrate, Esc to abandon");
  sub->add_option("--keys", args->keys,
                  "--window test hook: key presses injected at frame numbers, \"a@0,space@5,q@9\"");
  sub->add_option("--screenshot", args->screenshot,
                  "--window: write the window's image at a frame, FILE@N");
  require_integer(sub->add_option("--width", args->capture.width, "camera input: frame width [px]"),
                  1);
  require_integer(
      sub->add_option("--height", args->capture.height, "camera input: frame height [px]"), 1);
  return [args] { return run_calibrate_camera(*args); };
}

}  // namespace markerservo::cli
