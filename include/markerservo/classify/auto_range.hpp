#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "markerservo/core/colour.hpp"

namespace markerservo {

/// How estimate_hsv_range widens the statistics of the sample into a range.
struct AutoRangeOptions {
  double hue_tail = 0.0025;  ///< fraction of the pixels left out at each end of the hue [-]
  int hue_margin = 4;        ///< added on each side of the hue range [hue units, 0..180 scale]
  double sv_tail = 0.005;    ///< fraction of the pixels below the s and v lower bounds [-]
  double sv_factor = 0.7;    ///< the s and v lower bounds are this times their percentile [-]
};

/// The HSV range of the pixels of a marker (docs/detection.md, "Calibrate the colours"):
///  - hue: the circular mean on OpenCV's 0..180 circle, then the hue_tail and 1 - hue_tail
///    quantiles of each pixel's signed distance to that mean, widened by hue_margin; the
///    range wraps through 0 (h_lo > h_hi) when it crosses it, as red does. A range of 180 or
///    more hue units becomes [0, 180].
///  - saturation and value: the lower bound is sv_factor times the sv_tail quantile, the
///    upper bound 255 (highlights and stronger prints still count).
/// Pixels with saturation below 16 have no reliable hue and are left out of the hue
/// statistics (but not of s and v). `hsv` is CV_8UC3 from cv::cvtColor(COLOR_BGR2HSV).
/// Throws Error for an empty or wrongly typed sample.
[[nodiscard]] HsvRange estimate_hsv_range(const cv::Mat& hsv, const AutoRangeOptions& options = {});

/// Fraction of the pixels of `hsv` (CV_8UC3) that `range` contains [0, 1]; 0 for no pixels.
[[nodiscard]] double fraction_inside(const cv::Mat& hsv, const HsvRange& range);

/// When check_auto_range refuses a range.
struct RangeCheckOptions {
  int grey_saturation = 32;       ///< a pixel below this saturation has no usable hue [0..255]
  double max_grey_share = 0.5;    ///< most a chromatic colour's rectangle may be grey [0, 1]
  double max_frame_share = 0.05;  ///< most of the frame outside the rectangle in the range [0, 1]
  double max_other_share = 0.5;   ///< most of the rectangle in another colour's range [0, 1]
};

/// What the rectangle held and what its range would do, with the reasons to refuse it.
struct RangeCheck {
  /// Circular mean hue of the pixels that are not grey [0..180) (NaN when all are grey), mean
  /// saturation and value of all [0..255].
  cv::Vec3d mean_hsv;
  double grey_share = 0;   ///< of the rectangle's pixels, those below grey_saturation [0, 1]
  double frame_share = 0;  ///< of the frame's pixels outside the rectangle, those in range [0, 1]
  std::vector<std::string> problems;  ///< one sentence per reason; empty: the range is usable

  [[nodiscard]] bool usable() const { return problems.empty(); }
};

/// Checks the range estimated from `roi` of `frame_hsv` (CV_8UC3) for `colour` against the
/// other configured colours: it is refused when the rectangle is mostly grey although the
/// colour has a hue (configured hue range narrower than the circle), when it holds another
/// colour's printed colour or the rectangle lies mostly in another colour's range, or when it
/// classifies more than max_frame_share of the rest of the frame as this colour.
/// Precondition: roi inside the frame.
[[nodiscard]] RangeCheck check_auto_range(const cv::Mat& frame_hsv, const cv::Rect& roi,
                                          const HsvRange& range, const Colour& colour,
                                          const std::vector<Colour>& colours,
                                          const RangeCheckOptions& options = {});

/// The OpenCV HSV of an sRGB colour (hue 0..180).
[[nodiscard]] cv::Vec3b rgb_to_hsv(const Rgb& rgb);

}  // namespace markerservo
