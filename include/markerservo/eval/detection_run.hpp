#pragma once

#include <functional>
#include <opencv2/core.hpp>
#include <vector>

#include "markerservo/detector.hpp"
#include "markerservo/source/frame_source.hpp"
#include "markerservo/synth/truth.hpp"

namespace markerservo {

/// The detector's answers over a sequence of frames.
struct DetectionRun {
  std::vector<Detection> detections;  ///< one per frame
  std::vector<double> detect_ms;      ///< wall-clock time of each detect() call [ms]
  std::vector<FrameTruth> truth;      ///< the source's own truth per frame (synth:), else empty
  int skipped = 0;                    ///< frames the source could not decode or convert

  /// Mean of detect_ms [ms]; 0 for no frames.
  [[nodiscard]] double mean_ms() const;
  /// Frames with all four markers found.
  [[nodiscard]] int frames_all_found() const;
};

/// Called after each frame with its index, the frame and the detection.
using FrameCallback = std::function<void(int, const cv::Mat&, const Detection&)>;

/// Runs `detector` on every frame of `source`, or on the first `max_frames` when that is
/// positive, calling on_frame after each frame.
[[nodiscard]] DetectionRun run_detector(FrameSource& source, Detector& detector, int max_frames = 0,
                                        const FrameCallback& on_frame = {});

}  // namespace markerservo
