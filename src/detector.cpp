// The two detectors behind make_detector: the thesis's chain and the fast one.
#include "markerservo/detector.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <map>
#include <opencv2/imgproc.hpp>
#include <optional>

#include "markerservo/blobs/blob.hpp"
#include "markerservo/blobs/contour_blobs.hpp"
#include "markerservo/classify/colour_adapter.hpp"
#include "markerservo/classify/colour_lut.hpp"
#include "markerservo/classify/hsv_threshold.hpp"
#include "markerservo/core/error.hpp"
#include "markerservo/identity/board_match.hpp"
#include "markerservo/markers/apriltag_detector.hpp"
#include "markerservo/markers/aruco_detector.hpp"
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
        adapter_(board, options.classifier) {
    // Eigen's vectors start uninitialised: a board first seen with three markers is
    // predicted with no perspective part yet, not with whatever the memory held.
    velocity_.fill(Eigen::Vector2d::Zero());
    residual_.fill(Eigen::Vector2d::Zero());
    layout_.fill(Eigen::Vector2d::Zero());
  }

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
    has_layout_ = false;
    last_ = Detection{};
    adapter_.reset(lut_);
    unseen_.fill(0);
  }

 private:
  // Blobs of fewer grid cells are noise: an inner square of 4 px, the smallest worth
  // measuring, covers four cells of the full-frame grid.
  static constexpr int kMinCells = 3;

  // Search windows' half-sides, in marker sizes beyond the motion: around a found marker,
  // around a predicted one, and around a lost one's place, wider by the second figure per
  // frame lost, up to the third's frames.
  static constexpr double kFoundReach = 0.6;
  static constexpr double kPredictedReach = 1.5;
  static constexpr double kLostReachPerFrame = 0.25;
  static constexpr int kLostReachFrames = 6;

  // How far from where the tracked markers put it [marker sizes] a lost marker may come
  // back, and how much further per frame lost.
  static constexpr double kReturnReach = 0.75;
  static constexpr double kReturnReachPerFrame = 0.05;

  // Least motion since the last frame [px] whose direction says which way a blur runs.
  static constexpr double kLeastMotion = 0.5;

  // Two candidates closer than this many marker sizes are the same square.
  static constexpr double kSameSquare = 0.25;

  // While a marker is missing, every this-many-th frame is searched whole.
  static constexpr long kFullSearchEvery = 15;

  std::vector<MarkerCandidate> full_search(const cv::Mat& frame) {
    // A grid of every second pixel finds inner squares down to about 4 px; larger frames
    // show the same scene in more pixels, so the grid coarsens with the width.
    const int step = std::clamp(2 * (frame.cols / 640), 2, 4);
    lut_.classify(frame, {0, 0, frame.cols, frame.rows}, step, classes_);
    return finder_.find(frame,
                        find_blobs(classes_, {0, 0}, step, finder_.inner_classes(), kMinCells));
  }

  /// Looks for every marker known in the last frame inside a window around its predicted
  /// position, and for a marker lost while two or more others are tracked, inside a window
  /// around where the board puts it, wider the longer it has been lost. False when a marker
  /// found last time is not found again: search the frame.
  bool track(const cv::Mat& frame, std::vector<MarkerCandidate>& candidates, BoardMatch& match) {
    const MarkerPrior expected = prior(true);
    const MarkerPrior lost_at = where_the_board_puts_the_lost(expected);
    int lost = 0;
    for (std::size_t k = 0; k < 4; ++k) {
      const std::optional<Eigen::Vector2d>& at = expected[k] ? expected[k] : lost_at[k];
      if (!at) continue;
      const std::size_t before = candidates.size();
      const double half = window_half(k);
      search_window(frame, *at, half, k, motion_of(k), candidates);
      if (candidates.size() == before && last_.markers[k].status == MarkerStatus::found) {
        // The board may have sped up since the last frame, blurring the marker more than its
        // last motion foretells: once more, expecting a blur as long as the marker along it.
        const Eigen::Vector2d along = motion_of(k);
        if (along.norm() > kLeastMotion) {
          search_window(frame, *at, half, k, size_estimate(k) * along.normalized(), candidates);
        }
      }
      if (candidates.size() == before && last_.markers[k].status == MarkerStatus::found) ++lost;
    }
    if (lost > 0) return false;
    // A lost marker comes back only in a set the board model accepts: the matcher keeps
    // two markers only where tracking expects both, so one without a prior is taken only
    // with two or more others, and only from the window where the board puts it.
    match = matcher_.match(candidates, prior(false));
    // Each round clears a bit of a candidate: a few rounds at most.
    while (drop_unconfirmed_returns(candidates, match)) {
      match = matcher_.match(candidates, prior(false));
    }
    if (match.count < last_.found()) return false;
    // While markers are missing, look at the whole frame now and then for their return.
    return match.count == 4 || frame_count_ % kFullSearchEvery != 0;
  }

  /// Searches the window of half-side `half` [px] around `at` for marker k, expected to have
  /// moved by `motion` [px] since the last frame (MarkerFinder::find), and appends what it
  /// finds to `candidates`.
  void search_window(const cv::Mat& frame, const Eigen::Vector2d& at, double half, std::size_t k,
                     const Eigen::Vector2d& motion, std::vector<MarkerCandidate>& candidates) {
    const cv::Rect window(static_cast<int>(std::floor(at.x() - half)),
                          static_cast<int>(std::floor(at.y() - half)),
                          static_cast<int>(2 * half) + 1, static_cast<int>(2 * half) + 1);
    const cv::Rect clipped = window & cv::Rect(0, 0, frame.cols, frame.rows);
    if (clipped.area() <= 0) return;
    // About seven grid cells across a marker, whatever its size in pixels.
    const int step = std::clamp(static_cast<int>(size_estimate(k) / 14.0), 1, 8);
    lut_.classify(frame, clipped, step, classes_);
    for (MarkerCandidate& c :
         finder_.find(frame, find_blobs(classes_, clipped.tl(), step, finder_.inner_classes()),
                      static_cast<std::uint8_t>(1u << k), motion)) {
      // Windows overlap (a lost marker's is wide): a square already found for another
      // marker of its colours is one candidate that may be either, not two.
      const auto same = std::find_if(candidates.begin(), candidates.end(), [&](const auto& o) {
        return (o.uv - c.uv).norm() < kSameSquare * std::max(o.size_px, c.size_px);
      });
      if (same != candidates.end()) {
        same->markers = static_cast<std::uint8_t>(same->markers | c.markers);
      } else {
        candidates.push_back(c);
      }
    }
  }

  /// Half the side of marker k's search window [px]. A found marker's window holds its
  /// motion since the last frame; a predicted position is the board model's guess, a few
  /// pixels off under a strong tilt: a window that tight would cut the returning marker's
  /// blob at its edge. A lost marker's place comes from two markers and the board's last
  /// layout, which the board's turns since then make less certain with every frame.
  [[nodiscard]] double window_half(std::size_t k) const {
    const MarkerStatus s = last_.markers[k].status;
    double reach = kFoundReach;
    if (s == MarkerStatus::predicted) reach = kPredictedReach;
    if (s == MarkerStatus::missing) {
      reach = kPredictedReach + kLostReachPerFrame * std::min(unseen_[k], kLostReachFrames);
    }
    const double speed = s == MarkerStatus::missing ? board_speed() : velocity_[k].norm();
    return reach * size_estimate(k) + 4.0 + 1.5 * speed;
  }

  /// How far marker k moved since the last frame [px]; for a marker missing there, the mean
  /// of the others'.
  [[nodiscard]] Eigen::Vector2d motion_of(std::size_t k) const {
    if (last_.markers[k].status != MarkerStatus::missing) return velocity_[k];
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    int n = 0;
    for (std::size_t j = 0; j < 4; ++j) {
      if (last_.markers[j].status == MarkerStatus::missing) continue;
      sum += velocity_[j];
      ++n;
    }
    return n > 0 ? Eigen::Vector2d(sum / n) : Eigen::Vector2d::Zero();
  }

  /// The fastest motion since the last frame among the markers seen in both [px].
  [[nodiscard]] double board_speed() const {
    double fastest = 0;
    for (const Eigen::Vector2d& v : velocity_) fastest = std::max(fastest, v.norm());
    return fastest;
  }

  /// Where the board puts each marker that was neither found nor predicted in the last
  /// frame, from where the markers found there are expected now (layout_place).
  [[nodiscard]] MarkerPrior where_the_board_puts_the_lost(const MarkerPrior& expected) const {
    MarkerPrior anchors, p;
    for (std::size_t k = 0; k < 4; ++k) {
      if (last_.markers[k].status == MarkerStatus::found) anchors[k] = expected[k];
    }
    for (std::size_t k = 0; k < 4; ++k) {
      if (last_.markers[k].status == MarkerStatus::missing) p[k] = layout_place(k, anchors);
    }
    return p;
  }

  /// Where marker k lies by the board's last layout (layout_) carried by the similarity
  /// (shift, turn and scale in the image) that takes the two anchors farthest apart from
  /// their places in the layout to their places in `anchors`. Nullopt without a layout or
  /// two anchors.
  [[nodiscard]] std::optional<Eigen::Vector2d> layout_place(std::size_t k,
                                                            const MarkerPrior& anchors) const {
    if (!has_layout_) return std::nullopt;
    std::size_t a = 4, b = 4;
    double farthest = 0;
    for (std::size_t i = 0; i < 4; ++i) {
      for (std::size_t j = i + 1; j < 4; ++j) {
        if (i == k || j == k || !anchors[i] || !anchors[j]) continue;
        const double d = (layout_[i] - layout_[j]).norm();
        if (d > farthest) {
          farthest = d;
          a = i;
          b = j;
        }
      }
    }
    if (a == 4 || !(farthest > 1.0)) return std::nullopt;
    // In complex numbers: place = anchor_a + z (layout_k - layout_a).
    const auto complex = [](const Eigen::Vector2d& v) {
      return std::complex<double>(v.x(), v.y());
    };
    const std::complex<double> z =
        (complex(*anchors[b]) - complex(*anchors[a])) / (complex(layout_[b]) - complex(layout_[a]));
    const std::complex<double> at =
        complex(*anchors[a]) + z * (complex(layout_[k]) - complex(layout_[a]));
    return Eigen::Vector2d(at.real(), at.imag());
  }

  /// Whether each marker picked in `match` that was missing in the last frame lies where the
  /// markers tracked through both frames put it by the board's last layout, within
  /// kReturnReach sizes (more for each frame it was lost, up to kLostReachFrames): an
  /// affine map through three markers fits any three points, so the matcher alone would
  /// take a look-alike beside the lost marker's place for it. Clears the marker's bit of a
  /// candidate that does not, and says whether any did not.
  bool drop_unconfirmed_returns(std::vector<MarkerCandidate>& candidates,
                                const BoardMatch& match) const {
    MarkerPrior tracked;
    for (std::size_t k = 0; k < 4; ++k) {
      if (match.pick[k] >= 0 && last_.markers[k].status == MarkerStatus::found) {
        tracked[k] = candidates[static_cast<std::size_t>(match.pick[k])].uv;
      }
    }
    bool dropped = false;
    for (std::size_t k = 0; k < 4; ++k) {
      if (match.pick[k] < 0 || last_.markers[k].status != MarkerStatus::missing) continue;
      MarkerCandidate& c = candidates[static_cast<std::size_t>(match.pick[k])];
      const std::optional<Eigen::Vector2d> place = layout_place(k, tracked);
      const double reach =
          kReturnReach + kReturnReachPerFrame * std::min(unseen_[k], kLostReachFrames);
      if (place && (c.uv - *place).norm() <= reach * std::max(c.size_px, size_estimate(k))) {
        continue;
      }
      c.markers = static_cast<std::uint8_t>(c.markers & ~(1u << k));
      dropped = true;
    }
    return dropped;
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
    // The board's motion since the last frame, for a marker seen now that was not then: its
    // window in the next frame must hold that motion too.
    Eigen::Vector2d common = Eigen::Vector2d::Zero();
    int moving = 0;
    for (std::size_t k = 0; k < 4; ++k) {
      const bool both = det.markers[k].status != MarkerStatus::missing &&
                        last_.markers[k].status != MarkerStatus::missing && has_state_;
      velocity_[k] =
          both ? Eigen::Vector2d(det.markers[k].uv - last_.markers[k].uv) : Eigen::Vector2d::Zero();
      if (both) {
        common += velocity_[k];
        ++moving;
      }
    }
    for (std::size_t k = 0; k < 4; ++k) {
      const bool returned = det.markers[k].status == MarkerStatus::found &&
                            last_.markers[k].status == MarkerStatus::missing && has_state_;
      if (returned && moving > 0) velocity_[k] = common / moving;
      unseen_[k] = det.markers[k].status == MarkerStatus::found ? 0 : unseen_[k] + 1;
    }
    // Three found place the fourth: the layout from which a marker lost later is placed.
    if (det.found() >= 3) {
      for (std::size_t k = 0; k < 4; ++k) layout_[k] = det.markers[k].uv;
      has_layout_ = true;
    }
    last_ = det;
    has_state_ = det.found() > 0;
    if (!has_state_) {
      residual_.fill(Eigen::Vector2d::Zero());
      has_layout_ = false;
    }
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
  std::array<int, 4> unseen_{};              // frames since each marker was last found
  std::array<Eigen::Vector2d, 4> layout_{};  // the places of all four, last time all were known
  bool has_layout_ = false;
};

}  // namespace

std::unique_ptr<Detector> make_detector(const BoardModel& board, const CameraModel& /*camera*/,
                                        const DetectorOptions& options) {
  if (options.kind != "fast" && options.kind != "reference") {
    throw Error(fmt::format("\"{}\": unknown detector; must be fast or reference", options.kind));
  }
  // A tag board has one detector: the kinds are the colour detectors'.
  if (board.kind == BoardKind::aruco) return make_aruco_detector(board, options);
  if (board.kind == BoardKind::apriltag) return make_apriltag_detector(board, options);
  if (options.kind == "fast") return std::make_unique<FastDetector>(board, options);
  return std::make_unique<ReferenceDetector>(board);
}

}  // namespace markerservo
