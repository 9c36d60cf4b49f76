#pragma once

#include <opencv2/core.hpp>

#include "markerservo/markers/detection.hpp"

namespace markerservo {

/// Draws a detection onto a BGR 8-bit frame: each found marker as a green square of side
/// size_px centred on its centre, with its name; each predicted one as a yellow square (of
/// the found markers' mean size, or 20 px when none is found); a line of how many were found
/// in the top-left corner. Precondition: `frame` is CV_8UC3.
void draw_detection(cv::Mat& frame, const Detection& detection);

}  // namespace markerservo
