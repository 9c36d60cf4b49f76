#include "detection_job.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>

#include "common.hpp"

namespace markerservo::cli {

CLI::Option* add_detector_options(CLI::App* sub, DetectorArgs& args, bool input_required) {
  sub->add_option("--config", args.config, "configuration file (default: built-in)");
  CLI::Option* input = sub->add_option(
      "--input", args.input,
      "frames: a video file, a folder of images, a pattern like frames/frame_%06d.png, or "
      "synth:SCENARIO[:LIGHTING[:SEED]] rendered on the fly");
  if (input_required) input->required();
  sub->add_option("--detector", args.detector, "fast | reference (the thesis's chain)")
      ->capture_default_str()
      ->check(CLI::IsMember({"fast", "reference"}));
  sub->add_flag("--no-tracking", args.no_tracking,
                "search every frame whole, no search windows around the last positions");
  sub->add_option("--frames", args.frames, "stop after N frames (default: all)")
      ->check(CLI::NonNegativeNumber);
  return input;
}

DetectionSetup open_detection(const DetectorArgs& args, const std::string& name) {
  DetectionSetup setup;
  setup.config = config_or_default(args.config);
  setup.source = open_source(args.input, setup.config);
  const cv::Size size = setup.source->size();
  CameraModel& camera = setup.config.camera;
  if (size != cv::Size(camera.width, camera.height)) {
    if (args.config.empty()) {
      camera = CameraModel::from_fov(size.width, size.height, camera.hfov_deg());
      fmt::print(stderr,
                 "{}: frames are {}x{}: the default camera scaled to them ({:.0f} deg "
                 "field of view)\n",
                 name, size.width, size.height, camera.hfov_deg());
    } else {
      fmt::print(stderr, "{}: warning: frames are {}x{}, the camera of {} is {}x{}\n", name,
                 size.width, size.height, args.config, camera.width, camera.height);
    }
  }
  DetectorOptions options;
  options.kind = args.detector;
  options.tracking = !args.no_tracking;
  setup.detector = make_detector(setup.config.board, camera, options);
  return setup;
}

DetectionRun run_with_progress(DetectionSetup& setup, const DetectorArgs& args,
                               const std::string& name, const FrameCallback& on_frame) {
  FrameSource& source = *setup.source;
  std::optional<int> total = source.frame_count();
  if (total && args.frames > 0) total = std::min(*total, args.frames);
  if (!total && args.frames > 0) total = args.frames;
  const bool tty = isatty(fileno(stderr)) != 0;
  const auto start = std::chrono::steady_clock::now();
  int last_step = -1;
  double last_print = -1;
  fmt::print(stderr, "{}: {}\n", name, source.description());
  const auto progress = [&](int i, const cv::Mat& frame, const Detection& d) {
    if (on_frame) on_frame(i, frame, d);
    const int done = i + 1;
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (tty) {
      // A redraw at most every 0.1 s: the fast detector runs thousands of frames a second.
      if (elapsed - last_print < 0.1 && !(total && done == *total)) return;
      last_print = elapsed;
      if (total) {
        fmt::print(stderr, "\r{}: {}/{} frames ({:3d} %), {:.1f} s elapsed ", name, done, *total,
                   100 * done / std::max(1, *total), elapsed);
      } else {
        fmt::print(stderr, "\r{}: {} frames, {:.1f} s elapsed ", name, done, elapsed);
      }
      return;
    }
    // Not a terminal: a line per tenth (or per 500 frames when the length is unknown).
    const int step = total ? 10 * done / std::max(1, *total) : done / 500;
    if (step != last_step) {
      if (total) {
        fmt::print(stderr, "{}: {}/{} frames ({} %)\n", name, done, *total,
                   100 * done / std::max(1, *total));
      } else {
        fmt::print(stderr, "{}: {} frames\n", name, done);
      }
      last_step = step;
    }
  };
  DetectionRun run = run_detector(source, *setup.detector, args.frames, progress);
  if (tty) fmt::print(stderr, "\n");
  if (run.skipped > 0) {
    fmt::print(stderr,
               "{}: warning: {} frames could not be decoded or converted to BGR 8-bit and "
               "were skipped\n",
               name, run.skipped);
  }
  return run;
}

}  // namespace markerservo::cli
