#pragma once

#include <opencv2/core.hpp>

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

}  // namespace markerservo
