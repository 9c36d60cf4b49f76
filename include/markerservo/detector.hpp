#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "markerservo/classify/classifier_settings.hpp"
#include "markerservo/core/board.hpp"
#include "markerservo/core/camera.hpp"
#include "markerservo/markers/detection.hpp"

namespace markerservo {

/// Which detector, and how it searches.
struct DetectorOptions {
  std::string kind = "fast";  ///< fast (lookup table, run lengths, board model, tracking) |
                              ///< reference (the thesis's chain)
  bool tracking = true;       ///< fast only: search windows around the predicted positions first
  ClassifierSettings classifier{};  ///< fast only: how the colour classifier follows the light
};

/// Finds the board's markers A..D in frames. A frame the detector cannot use (empty, not
/// 8-bit BGR, too small) gives a Detection with nothing found, never an exception.
class Detector {
 public:
  virtual ~Detector() = default;

  /// Detects the board in one frame of a sequence (tracking uses the previous frames).
  [[nodiscard]] virtual Detection detect(const cv::Mat& frame) = 0;

  /// Forgets the previous frames, so the next frame is searched whole.
  virtual void reset() = 0;
};

/// A detector for `board` seen by `camera`; throws Error for an unknown kind. Both detectors
/// work in the pixels of the frames they get; the camera is part of the contract for the
/// depth and pose estimates that build on the detections.
[[nodiscard]] std::unique_ptr<Detector> make_detector(const BoardModel& board,
                                                      const CameraModel& camera,
                                                      const DetectorOptions& options = {});

}  // namespace markerservo
