#include "detection_job.hpp"

#include <fmt/format.h>

#include <cstdio>
#include <optional>

#include "common.hpp"
#include "progress.hpp"

namespace markerservo::cli {

CLI::Option* add_detector_options(CLI::App* sub, DetectorArgs& args, bool input_required) {
  sub->add_option("--config", args.config, "configuration file (default: built-in)");
  CLI::Option* input = sub->add_option(
      "--input", args.input,
      "frames: a video file, a folder of images, a pattern like frames/frame_%06d.png, or "
      "synth:SCENARIO[:LIGHTING[:SEED]] rendered on the fly, or a camera: 0 or /dev/video0 "
      "(V4L2), a network stream rtsp://... or http://... (Motion JPEG), or a GStreamer "
      "pipeline gst:PIPELINE");
  if (input_required) input->required();
  sub->add_option("--detector", args.detector, "fast | reference (the thesis's chain)")
      ->capture_default_str()
      ->check(CLI::IsMember({"fast", "reference"}));
  sub->add_flag("--no-tracking", args.no_tracking,
                "search every frame whole, no search windows around the last positions");
  require_integer(sub->add_option("--frames", args.frames, "stop after N frames (default: all)"),
                  0);
  require_integer(
      sub->add_option("--width", args.capture.width, "camera input: frame width to ask for [px]"),
      1);
  require_integer(sub->add_option("--height", args.capture.height,
                                  "camera input: frame height to ask for [px]"),
                  1);
  require_number(
      sub->add_option("--fps", args.capture.fps, "camera input: frame rate to ask for [1/s]"), 0.0,
      std::numeric_limits<double>::infinity(), true);
  require_number(sub->add_option("--max-outage", args.capture.stream.max_outage_s,
                                 "stream input: end when the stream has been down this long "
                                 "[s] (default 0: reconnect until stopped)"),
                 0.0, std::numeric_limits<double>::infinity());
  return input;
}

DetectionSetup open_detection(const DetectorArgs& args, const std::string& name) {
  DetectionSetup setup;
  setup.config = config_or_default(args.config);
  setup.source = open_input_for(name, args.input, setup.config, args.capture);
  const cv::Size size = setup.source->size();
  CameraModel& camera = setup.config.camera;
  if (size != cv::Size(camera.width, camera.height)) {
    const std::optional<CameraModel> scaled = camera.scaled_to(size.width, size.height);
    if (args.config.empty()) {
      camera = CameraModel::from_fov(size.width, size.height, camera.hfov_deg());
      fmt::print(stderr,
                 "{}: frames are {}x{}: the default camera scaled to them ({:.0f} deg "
                 "field of view)\n",
                 name, size.width, size.height, camera.hfov_deg());
    } else if (scaled) {
      fmt::print(stderr,
                 "{}: frames are {}x{}: the camera of {} ({}x{}) scaled to them (fx {:.1f}, fy "
                 "{:.1f}, cx {:.1f}, cy {:.1f})\n",
                 name, size.width, size.height, args.config, camera.width, camera.height,
                 scaled->fx, scaled->fy, scaled->cx, scaled->cy);
      camera = *scaled;
    } else {
      // Cropped or padded frames: no scaling of the intrinsics fits them, and a wrong focal
      // length is a wrong depth and a wrong speed along z.
      throw Error(
          fmt::format("frames are {}x{}, the camera of {} is {}x{}: another aspect "
                      "ratio, which no scaling of its intrinsics fits; calibrate the "
                      "camera at the frames' size",
                      size.width, size.height, args.config, camera.width, camera.height));
    }
  }
  DetectorOptions options;
  options.kind = args.detector;
  options.tracking = !args.no_tracking;
  options.classifier = setup.config.detector;
  setup.detector = for_flag("--detector", args.detector,
                            [&] { return make_detector(setup.config.board, camera, options); });
  return setup;
}

DetectionRun run_with_progress(DetectionSetup& setup, const DetectorArgs& args,
                               const std::string& name, const FrameCallback& on_frame,
                               bool announce) {
  FrameSource& source = *setup.source;
  std::optional<int> total = source.frame_count();
  if (total && args.frames > 0) total = std::min(*total, args.frames);
  if (!total && args.frames > 0) total = args.frames;
  if (announce) fmt::print(stderr, "{}: {}\n", name, source.description());
  ProgressLine line(name, total);
  const auto progress = [&](int i, const cv::Mat& frame, const Detection& d) {
    if (on_frame) on_frame(i, frame, d);
    line.update(i + 1);
  };
  DetectionRun run = run_detector(source, *setup.detector, args.frames, progress);
  line.finish();
  if (run.skipped > 0) {
    fmt::print(stderr,
               "{}: warning: {} frames could not be decoded or converted to BGR 8-bit and "
               "were skipped\n",
               name, run.skipped);
  }
  return run;
}

}  // namespace markerservo::cli
