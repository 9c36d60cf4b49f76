// The two detectors behind make_detector: the thesis's chain and the fast one.
#include "markerservo/detector.hpp"

#include <fmt/format.h>

#include <cmath>
#include <map>
#include <opencv2/imgproc.hpp>

#include "markerservo/blobs/blob.hpp"
#include "markerservo/blobs/contour_blobs.hpp"
#include "markerservo/classify/colour_adapter.hpp"
#include "markerservo/classify/colour_lut.hpp"
#include "markerservo/classify/hsv_threshold.hpp"
#include "markerservo/core/error.hpp"
#include "markerservo/identity/board_match.hpp"
#include "markerservo/markers/marker_finder.hpp"

namespace markerservo {
namespace {

/// Frames a detector can look at: 8-bit BGR, at least 8 x 8. Anything else finds nothing.
bool usable(const cv::Mat& frame) {
  return !frame.empty() && frame.type() == CV_8UC3 && frame.cols >= 8 && frame.rows >= 8 &&
         frame.dims == 2;
}

/// The thesis's chain (chapter 5.2), kept as the reference: an HSV image, a mask per colour
/// (inRange, smoothing, two dilations, threshold), contours, minimum-area rectangles, a size
/// filter, and per marker the inner box and outer box of its colours whose centres are
/// closest, with a plausible size ratio. Identity comes from the colours alone.
class ReferenceDetector final : public Detector {
 public:
  explicit ReferenceDetector(const BoardModel& board) : board_(board) {}

  Detection detect(const cv::Mat& frame) override {
    Detection det;
    if (!usable(frame)) return det;
    cv::Mat hsv;
    cv::cvtColor(frame, hsv, cv::COLOR_BGR2HSV);
    // A map: references to its entries stay valid while more colours are added.
    std::map<std::string, std::vector<cv::RotatedRect>> boxes;
    const auto boxes_of = [&](const std::string& name) -> const std::vector<cv::RotatedRect>& {
      auto it = boxes.find(name);
      if (it == boxes.end()) {
        it = boxes.emplace(name, contour_boxes(thesis_mask(hsv, board_.colour(name).hsv), kMinArea))
                 .first;
      }
      return it->second;
    };
    for (std::size_t k = 0; k < 4; ++k) {
      const MarkerSpec& m = board_.markers[k];
      const auto& inner = boxes_of(m.inner);
      const auto& outer = boxes_of(m.outer);
      double best = 1e9;
      for (const cv::RotatedRect& i : inner) {
        for (const cv::RotatedRect& o : outer) {
          const double ratio = std::sqrt(o.size.area() / i.size.area());
          const double d = std::hypot(i.center.x - o.center.x, i.center.y - o.center.y);
          const double side = std::sqrt(o.size.area());
          if (ratio < 1.3 || ratio > 3.5 || d > 0.25 * side || d >= best) continue;
          best = d;
          det.markers[k] = {MarkerStatus::found, {i.center.x, i.center.y}, side};
        }
      }
    }
    return det;
  }

  void reset() override {}

 private:
  static constexpr double kMinArea = 4.0;  // [px^2], the thesis's filter of tiny boxes
  BoardModel board_;
};

/// The fast detector: one lookup-table pass classifies a sparse grid of pixels, run lengths
/// make blobs, the markers are recognised by their rings and measured to sub-pixel, the
/// board model says which is which, and search windows around the predicted positions
/// replace the full-frame search while the board is being tracked.
class FastDetector final : public Detector {
 public:
  FastDetector(const BoardModel& board, const DetectorOptions& options)
      : board_(board),
        options_(options),
        lut_(board.colours),
        finder_(board, lut_),
        matcher_(board),
        adapter_(board, options.classifier) {}

  Detection detect(const cv::Mat& frame) override {
    Detection det;
    if (!usable(frame)) {
      reset();
      return det;
    }
    ++frame_count_;
    std::vector<MarkerCandidate> candidates;
    BoardMatch match;
    bool tracked = false;
    if (options_.tracking && has_state_) {
      tracked = track(frame, candidates, match);
    }
    if (!tracked) {
      candidates = full_search(frame);
      match = matcher_.match(candidates, prior(false));
    }
    det.tracked = tracked;
    for (std::size_t k = 0; k < 4; ++k) {
      if (match.pick[k] < 0) continue;
      const MarkerCandidate& c = candidates[static_cast<std::size_t>(match.pick[k])];
      det.markers[k] = {MarkerStatus::found, c.uv, c.size_px};
    }
    correct_perspective(det);
    predict_missing(det);
    remember(det);
    adapt(frame, det);
    return det;
  }

  void reset() override {
    has_state_ = false;
    last_ = Detection{};
    adapter_.reset(lut_);
  }

 private:
  // Blobs of fewer grid cells are noise: an inner square of 4 px, the smallest worth
  // measuring, covers four cells of the full-frame grid.
  static constexpr int kMinCells = 3;

  std::vector<MarkerCandidate> full_search(const cv::Mat& frame) {
    // A grid of every second pixel finds inner squares down to about 4 px; larger frames
    // show the same scene in more pixels, so the grid coarsens with the width.
    const int step = std::clamp(2 * (frame.cols / 640), 2, 4);
    lut_.classify(frame, {0, 0, frame.cols, frame.rows}, step, classes_);
    return finder_.find(frame,
                        find_blobs(classes_, {0, 0}, step, finder_.inner_classes(), kMinCells));
  }

  /// Looks for every marker known in the last frame inside a window around its predicted
  /// position. False when a marker found last time is not found again: search the frame.
  bool track(const cv::Mat& frame, std::vector<MarkerCandidate>& candidates, BoardMatch& match) {
    const MarkerPrior expected = prior(true);
    int lost = 0;
    for (std::size_t k = 0; k < 4; ++k) {
      if (!expected[k]) continue;
      const double size = size_estimate(k);
      // A predicted position is the board model's guess, a few pixels off under a strong
      // tilt: a window that tight would cut the returning marker's blob at its edge.
      const double reach = last_.markers[k].status == MarkerStatus::predicted ? 1.5 : 0.6;
      const double half = reach * size + 4.0 + 1.5 * velocity_[k].norm();
      const cv::Rect window(static_cast<int>(std::floor(expected[k]->x() - half)),
                            static_cast<int>(std::floor(expected[k]->y() - half)),
                            static_cast<int>(2 * half) + 1, static_cast<int>(2 * half) + 1);
      const cv::Rect clipped = window & cv::Rect(0, 0, frame.cols, frame.rows);
      const std::size_t before = candidates.size();
      if (clipped.area() > 0) {
        // About seven grid cells across a marker, whatever its size in pixels.
        const int step = std::clamp(static_cast<int>(size / 14.0), 1, 8);
        lut_.classify(frame, clipped, step, classes_);
        for (MarkerCandidate& c :
             finder_.find(frame, find_blobs(classes_, clipped.tl(), step, finder_.inner_classes()),
                          static_cast<std::uint8_t>(1u << k))) {
          candidates.push_back(c);
        }
      }
      if (candidates.size() == before && last_.markers[k].status == MarkerStatus::found) ++lost;
    }
    if (lost > 0) return false;
    match = matcher_.match(candidates, prior(false));
    if (match.count < last_.found()) return false;
    // While markers are missing, look at the whole frame now and then for their return.
    return match.count == 4 || frame_count_ % 15 != 0;
  }

  /// Where each marker should be in this frame: last position plus last motion, for the
  /// markers found in the last frame and, with `with_predicted`, those predicted. The
  /// matcher gets found ones only: it keeps a pair of markers where the prior expects both,
  /// and a predicted position is the board model's guess, with a finger beside it as likely
  /// as the marker. Without tracking every frame stands alone.
  MarkerPrior prior(bool with_predicted) const {
    MarkerPrior p;
    if (!has_state_ || !options_.tracking) return p;
    for (std::size_t k = 0; k < 4; ++k) {
      const MarkerStatus s = last_.markers[k].status;
      if (s == MarkerStatus::found || (with_predicted && s == MarkerStatus::predicted)) {
        p[k] = last_.markers[k].uv + velocity_[k];
      }
    }
    return p;
  }

  double size_estimate(std::size_t k) const {
    if (last_.markers[k].size_px > 0) return last_.markers[k].size_px;
    double sum = 0;
    int n = 0;
    for (const MarkerObservation& m : last_.markers) {
      if (m.size_px > 0) {
        sum += m.size_px;
        ++n;
      }
    }
    return n > 0 ? sum / n : 20.0;
  }

  /// A centroid is the centre of the square's image, not the image of its centre; with all
  /// four markers the homography says by how much they differ, and the difference goes.
  void correct_perspective(Detection& det) const {
    if (det.found() != 4) return;
    std::array<Eigen::Vector2d, 4> xy, uv;
    for (std::size_t k = 0; k < 4; ++k) {
      xy[k] = board_.markers[k].position;
      uv[k] = det.markers[k].uv;
    }
    const auto H = homography_from_4(xy, uv);
    if (!H) return;
    for (std::size_t k = 0; k < 4; ++k) {
      det.markers[k].uv -= perspective_bias(*H, xy[k], board_.inner_size);
    }
  }

  /// With three markers found, the fourth follows from them and the board: their affine
  /// map plus the perspective part it missed the last time all four were seen.
  void predict_missing(Detection& det) {
    if (det.found() == 4) {
      for (std::size_t k = 0; k < 4; ++k) residual_[k] = det.markers[k].uv - affine_guess(det, k);
      return;
    }
    if (det.found() != 3) return;
    for (std::size_t k = 0; k < 4; ++k) {
      if (det.markers[k].status == MarkerStatus::found) continue;
      det.markers[k].uv = affine_guess(det, k) + residual_[k];
      det.markers[k].status = MarkerStatus::predicted;
    }
  }

  Eigen::Vector2d affine_guess(const Detection& det, std::size_t k) const {
    std::array<Eigen::Vector2d, 3> xy, uv;
    std::size_t n = 0;
    for (std::size_t j = 0; j < 4 && n < 3; ++j) {
      if (j == k || det.markers[j].status != MarkerStatus::found) continue;
      xy[n] = board_.markers[j].position;
      uv[n] = det.markers[j].uv;
      ++n;
    }
    const auto A = affine_from_3(xy, uv);
    return A ? map_point(*A, board_.markers[k].position) : Eigen::Vector2d::Zero();
  }

  /// With all four markers found, the classifier follows the light the board shows; else its
  /// correction stays as it was (relaxing it towards none while markers are missing lost
  /// them for good under the evening's warm light: the blue square needs the correction).
  void adapt(const cv::Mat& frame, const Detection& det) {
    if (options_.classifier.adaptation == ColourAdaptation::off) return;
    std::array<Eigen::Vector2d, 4> uv;
    std::array<double, 4> size{};
    std::array<bool, 4> found{};
    for (std::size_t k = 0; k < 4; ++k) {
      uv[k] = det.markers[k].uv;
      size[k] = det.markers[k].size_px;
      found[k] = det.markers[k].status == MarkerStatus::found;
    }
    if (det.found() == 4) static_cast<void>(adapter_.update(frame, uv, size, found, lut_));
  }

  void remember(const Detection& det) {
    for (std::size_t k = 0; k < 4; ++k) {
      const bool both = det.markers[k].status != MarkerStatus::missing &&
                        last_.markers[k].status != MarkerStatus::missing && has_state_;
      velocity_[k] =
          both ? Eigen::Vector2d(det.markers[k].uv - last_.markers[k].uv) : Eigen::Vector2d::Zero();
    }
    last_ = det;
    has_state_ = det.found() > 0;
    if (!has_state_) residual_.fill(Eigen::Vector2d::Zero());
  }

  BoardModel board_;
  DetectorOptions options_;
  ColourLut lut_;
  MarkerFinder finder_;
  BoardMatcher matcher_;
  ColourAdapter adapter_;
  cv::Mat classes_;
  bool has_state_ = false;
  long frame_count_ = 0;
  Detection last_;
  std::array<Eigen::Vector2d, 4> velocity_{};
  std::array<Eigen::Vector2d, 4> residual_{};
};

}  // namespace

std::unique_ptr<Detector> make_detector(const BoardModel& board, const CameraModel& /*camera*/,
                                        const DetectorOptions& options) {
  if (options.kind == "fast") return std::make_unique<FastDetector>(board, options);
  if (options.kind == "reference") return std::make_unique<ReferenceDetector>(board);
  throw Error(fmt::format("\"{}\": unknown detector; must be fast or reference", options.kind));
}

}  // namespace markerservo
