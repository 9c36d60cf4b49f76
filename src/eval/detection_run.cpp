#include "markerservo/eval/detection_run.hpp"

#include <algorithm>
#include <chrono>
#include <numeric>

namespace markerservo {

double DetectionRun::mean_ms() const {
  if (detect_ms.empty()) return 0;
  return std::accumulate(detect_ms.begin(), detect_ms.end(), 0.0) /
         static_cast<double>(detect_ms.size());
}

int DetectionRun::frames_all_found() const {
  int n = 0;
  for (const Detection& d : detections) n += d.found() == 4 ? 1 : 0;
  return n;
}

DetectionRun run_detector(FrameSource& source, Detector& detector, int max_frames,
                          const FrameCallback& on_frame) {
  DetectionRun run;
  if (const std::optional<int> n = source.frame_count()) {
    const int expected = max_frames > 0 ? std::min(*n, max_frames) : *n;
    run.detections.reserve(static_cast<std::size_t>(expected));
    run.detect_ms.reserve(static_cast<std::size_t>(expected));
  }
  for (int i = 0; max_frames <= 0 || i < max_frames; ++i) {
    std::optional<cv::Mat> frame = source.next();
    if (!frame) break;
    const auto start = std::chrono::steady_clock::now();
    Detection d = detector.detect(*frame);
    const auto stop = std::chrono::steady_clock::now();
    run.detect_ms.push_back(std::chrono::duration<double, std::milli>(stop - start).count());
    if (std::optional<FrameTruth> t = source.truth()) run.truth.push_back(std::move(*t));
    if (on_frame) on_frame(i, *frame, d);
    run.detections.push_back(d);
  }
  run.skipped = source.skipped();
  return run;
}

}  // namespace markerservo
