#pragma once
// What `detect` and `eval` share: the options that choose the frames and the detector, and
// the loop that runs one on the other with progress on stderr.

#include <CLI/CLI.hpp>
#include <memory>
#include <string>

#include "markerservo/config/config.hpp"
#include "markerservo/detector.hpp"
#include "markerservo/eval/detection_run.hpp"
#include "markerservo/synth/synth_source.hpp"

namespace markerservo::cli {

/// Options naming the frames and the detector.
struct DetectorArgs {
  std::string config;             ///< --config; empty for the built-in default
  std::string input;              ///< --input: video, image folder, image pattern or synth:...
  std::string detector = "fast";  ///< --detector: fast | reference
  bool no_tracking = false;       ///< --no-tracking: search every frame whole
  int frames = 0;                 ///< --frames: stop after this many; 0 for all
  CaptureOptions capture;         ///< --width, --height, --fps: asked of a camera
};

/// Registers --config, --input (required when `input_required`), --detector, --no-tracking
/// and --frames on `sub`; returns the --input option.
CLI::Option* add_detector_options(CLI::App* sub, DetectorArgs& args, bool input_required);

/// The frames, the detector and the config they were made with.
struct DetectionSetup {
  Config config;
  std::unique_ptr<FrameSource> source;
  std::unique_ptr<Detector> detector;
};

/// Opens the input and makes the detector. Without --config, a source whose frame size
/// differs from the default camera gets the default camera scaled to it (same field of
/// view); with --config, a mismatch is a warning on stderr.
DetectionSetup open_detection(const DetectorArgs& args, const std::string& name);

/// Runs the detector on every frame (or --frames of them), showing progress on stderr as
/// `name: ...`; on_frame is called after each frame. With `announce`, first names the source
/// on stderr (a caller that names it itself passes false).
DetectionRun run_with_progress(DetectionSetup& setup, const DetectorArgs& args,
                               const std::string& name, const FrameCallback& on_frame = {},
                               bool announce = true);

}  // namespace markerservo::cli
