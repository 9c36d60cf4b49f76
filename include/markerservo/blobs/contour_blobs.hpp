#pragma once

#include <opencv2/core.hpp>
#include <vector>

namespace markerservo {

/// The thesis's boxes: the contours of a binary mask (OpenCV's Suzuki-Abe border following)
/// and the minimum-area rectangle of each, dropping boxes smaller than `min_area` [px^2].
[[nodiscard]] std::vector<cv::RotatedRect> contour_boxes(const cv::Mat& mask, double min_area);

}  // namespace markerservo
