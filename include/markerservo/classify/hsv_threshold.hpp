#pragma once

#include <opencv2/core.hpp>

#include "markerservo/core/colour.hpp"

namespace markerservo {

/// The thesis's colour mask (chapter 5.2): cv::inRange on the HSV image (two ranges united
/// when the hue wraps through 0), a 3x3 Gaussian smoothing, two 3x3 dilations and a
/// threshold at 230 to a binary image. `hsv` is CV_8UC3 from cv::cvtColor(COLOR_BGR2HSV).
[[nodiscard]] cv::Mat thesis_mask(const cv::Mat& hsv, const HsvRange& range);

}  // namespace markerservo
