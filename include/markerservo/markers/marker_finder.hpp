#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "markerservo/blobs/blob.hpp"
#include "markerservo/classify/colour_lut.hpp"
#include "markerservo/core/board.hpp"

namespace markerservo {

/// A marker seen in a frame, before it is known which of A..D it is.
struct MarkerCandidate {
  std::uint8_t markers = 0;  ///< bit k set when it has the colours of marker k
  Eigen::Vector2d uv{0, 0};  ///< sub-pixel centre of the inner square [px]
  double size_px = 0;        ///< apparent side of the outer square [px]
  double ring = 0;           ///< fraction of the ring samples in the outer colour [0..1]
  Eigen::Matrix2d shape = Eigen::Matrix2d::Identity();  ///< maps the unit inner square to pixels
};

/// Finds markers (an inner square inside an outer square, inside a filter square when the
/// board has one) among colour blobs, and measures their centres to a fraction of a pixel.
class MarkerFinder {
 public:
  MarkerFinder(const BoardModel& board, const ColourLut& lut);

  /// Candidates among `blobs` (from a classification of `bgr`) whose colours are those of
  /// markers in `wanted` (bit k for marker k). A square cut by the image's edge is not a
  /// marker: its centre cannot be measured. `motion` is how far the markers sought moved
  /// since the last frame [px], from tracking: a square stretched along a fast motion is
  /// judged by its ring's sides across it, as motion blur smears it along (zero: unknown).
  [[nodiscard]] std::vector<MarkerCandidate> find(
      const cv::Mat& bgr, const std::vector<Blob>& blobs, std::uint8_t wanted = 0x0f,
      const Eigen::Vector2d& motion = Eigen::Vector2d::Zero()) const;

  /// The inner colour classes: the only blobs worth finding.
  [[nodiscard]] const ClassSet& inner_classes() const { return inner_classes_; }

  /// Smallest inner square side that is measured [px].
  static constexpr double kMinInnerPx = 2.0;

 private:
  struct Kind {
    std::uint8_t inner = 0, outer = 0, filter = 0;
    std::uint8_t markers = 0;                               // which markers have these colours
    Eigen::Vector3f outer_print = Eigen::Vector3f::Zero();  // printed outer colour, linear BGR
    Eigen::Vector3f plate_print = Eigen::Vector3f::Zero();  // printed plate colour, linear BGR
    float inner_print_luma = 0;                             // printed inner colour's luminance
    float print_contrast = 0;        // colour_contrast of the inner and outer prints
    bool plate_unlike_outer = true;  // the plate's print differs from the outer's (a ring ends)
    bool dark_outer = false;         // the outer print is much darker than the inner (a black ring)
  };
  [[nodiscard]] bool refine(const cv::Mat& bgr, const Blob& blob, const Kind& kind,
                            const Eigen::Vector2d& motion, MarkerCandidate& c) const;
  // refine's tests for the blob's square mapped by L; `ringed` is set once a first ring
  // look finds any of the outer colour. With `dark_ring`, the ring is looked for by its
  // light, not its class.
  [[nodiscard]] bool refine_at(const cv::Mat& bgr, const Blob& blob, const Eigen::Matrix2d& L,
                               const Kind& kind, const Eigen::Vector2d& motion, MarkerCandidate& c,
                               bool& ringed, bool dark_ring) const;

  const ColourLut& lut_;
  std::vector<Kind> kinds_;
  ClassSet inner_classes_;
  double outer_ratio_;   // outer side / inner side
  double filter_ratio_;  // filter side / inner side, 0 without filter
};

}  // namespace markerservo
