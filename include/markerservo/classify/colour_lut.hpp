#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "markerservo/core/colour.hpp"

namespace markerservo {

/// The fused colour classifier: one table lookup per pixel gives the class of a BGR pixel,
/// with no HSV image and no mask per colour. Class 0 is "no configured colour"; class i + 1
/// is colours[i]. Where HSV ranges overlap, the colour listed first wins.
///
/// The table has 2^15 cells, one per 5-bit BGR cube: 32 KiB, which stays in the cache
/// even when other work runs between frames (a 2^18 table measured 1.6 times slower so). A cell
/// whose 64 colours all fall in the same class holds that class; a cell crossed by a range boundary
/// holds the class of most of its colours and a mark. classify() then decides the pixel exactly
/// (bgr_to_hsv and the ranges), so its answer always equals the per-pixel HSV test; the sparse grid
/// of a blob search takes the majority class instead, which moves a blob's outline by at most a few
/// levels of colour and costs nothing.
class ColourLut {
 public:
  /// Builds the table for up to 127 colours (a fraction of a second; the table is built
  /// once per process for each set of ranges and shared).
  explicit ColourLut(const std::vector<Colour>& colours);

  /// Class of one pixel: 0 for none, i + 1 for colours[i].
  [[nodiscard]] std::uint8_t classify(std::uint8_t b, std::uint8_t g, std::uint8_t r) const {
    const std::uint8_t c = (*table_)[index_[0][b] | index_[1][g] | index_[2][r]];
    return (c & kMixed) == 0 ? c : exact(b, g, r);
  }

  /// Corrects every pixel before it is classified: each channel's linear light times its
  /// gain (B, G, R order; 1, 1, 1 for none, the state after construction), so that the HSV
  /// ranges calibrated in one light hold in another (ColourAdapter sets them). The table stays
  /// as built: the correction is three 256-entry maps folded into the cell index, which
  /// costs the lookup nothing. Precondition: each gain finite and > 0.
  void set_gains(const std::array<float, 3>& gains_bgr);

  /// The gains of set_gains (B, G, R) [-].
  [[nodiscard]] const std::array<float, 3>& gains() const { return gains_; }

  /// Class of every `step`-th pixel of every `step`-th row of `roi` in an 8-bit BGR image,
  /// into `classes` (CV_8U, roi size divided by step, rounded up). Pixels in mixed cells
  /// get the cell's majority class.
  void classify(const cv::Mat& bgr, const cv::Rect& roi, int step, cv::Mat& classes) const;

  /// The exact class by the HSV ranges of the pixel corrected by gains(), without the table.
  [[nodiscard]] std::uint8_t exact(std::uint8_t b, std::uint8_t g, std::uint8_t r) const;

  /// Class of the colour called `name`, or 0 when it is not one of the colours.
  [[nodiscard]] std::uint8_t class_of(const std::string& name) const;

  /// Fraction of table cells that are mixed [0..1].
  [[nodiscard]] double mixed_fraction() const;

 private:
  static constexpr std::uint8_t kMixed = 0x80;  // flag bit on a cell's majority class
  static constexpr int kBits = 5;               // per channel
  static constexpr int kShift = 8 - kBits;
  static std::size_t cell(std::uint8_t b, std::uint8_t g, std::uint8_t r) {
    return (static_cast<std::size_t>(b >> kShift) << (2 * kBits)) |
           (static_cast<std::size_t>(g >> kShift) << kBits) | static_cast<std::size_t>(r >> kShift);
  }
  friend std::vector<std::uint8_t> build_lut_table(const std::vector<Colour>& colours);

  std::vector<Colour> colours_;
  std::shared_ptr<const std::vector<std::uint8_t>> table_;
  std::array<float, 3> gains_{1, 1, 1};
  std::array<std::array<std::uint8_t, 256>, 3> corrected_{};  // per channel: value -> corrected
  std::array<std::array<std::uint16_t, 256>, 3> index_{};     // per channel: value -> cell bits
};

}  // namespace markerservo
