#pragma once

#include <Eigen/Core>
#include <array>
#include <opencv2/core.hpp>
#include <vector>

#include "markerservo/classify/classifier_settings.hpp"
#include "markerservo/classify/colour_lut.hpp"
#include "markerservo/core/board.hpp"

namespace markerservo {

/// Follows the light with the classifier: every frame in which the board is tracked whole,
/// it measures the board's own colours (each marker's inner square and outer square, and
/// patches of the plate between the markers, placed by the board's homography), compares
/// them with how they looked in the first frames it measured, and sets the ColourLut's
/// per-channel gains (a von Kries correction in linear light) so that they look so again.
/// The calibrated HSV ranges then hold for the corrected pixels.
///
/// Bounds: the correction moves by `adaptation_rate` of the measured step per frame, each
/// gain stays within [1 / max_gain, max_gain], and a correction is taken only when, applied to
/// this frame's measurements, it puts every inner and outer square in its calibrated range and
/// none of the plate in any marker colour's range: it can follow the board, never take in the
/// plate or the room around it. Only the board's patches are measured, never the background.
class ColourAdapter {
 public:
  ColourAdapter(const BoardModel& board, const ClassifierSettings& settings);

  /// Measures the board in `bgr` (8-bit BGR), whose markers A..D are at `uv` [px] (found
  /// where `found`, else predicted) with outer squares of apparent side `outer_px` [px] (of
  /// the found ones), and updates `lut`'s gains. Needs three markers found, each large enough
  /// to measure; a marker not found is not measured (a finger may lie on it). Returns true when
  /// the frame was measured.
  bool update(const cv::Mat& bgr, const std::array<Eigen::Vector2d, 4>& uv,
              const std::array<double, 4>& outer_px, const std::array<bool, 4>& found,
              ColourLut& lut);

  /// Forgets the reference colours and sets `lut`'s gains back to 1.
  void reset(ColourLut& lut);

  /// True once the reference colours are taken (after the first frames measured).
  [[nodiscard]] bool has_reference() const { return reference_frames_ >= kReferenceFrames; }

  /// Frames averaged for the reference colours.
  static constexpr int kReferenceFrames = 10;

 private:
  struct Patch {
    std::vector<Eigen::Vector2d> xy;  // sample points on the board [m]
    int colour = -1;                  // index into the board's colours; -1 for the plate
    int marker = -1;                  // the marker it belongs to; -1 for the plate
  };
  struct Measured {
    Eigen::Vector3f linear = Eigen::Vector3f::Zero();  // mean linear BGR
    std::array<bool, 3> clipped{};                     // a sample at the top of its range
    bool valid = false;
  };
  [[nodiscard]] bool accept(const std::vector<Measured>& m, const Eigen::Vector3f& gains) const;
  [[nodiscard]] bool in_range(const Eigen::Vector3f& linear, int colour) const;
  void apply(ColourLut& lut, const Eigen::Vector3f& log_gains);

  BoardModel board_;
  ClassifierSettings settings_;
  std::vector<Patch> patches_;
  std::vector<Eigen::Vector3f> reference_;   // per patch, linear BGR
  std::vector<int> reference_count_;         // per patch, frames that measured it
  std::vector<bool> in_range_at_reference_;  // per square: in its calibrated range then
  int reference_frames_ = 0;
  Eigen::Vector3f log_gains_ = Eigen::Vector3f::Zero();
};

}  // namespace markerservo
