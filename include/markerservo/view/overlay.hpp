#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "markerservo/core/pose.hpp"
#include "markerservo/markers/detection.hpp"

namespace markerservo {

/// Draws a detection onto a BGR 8-bit frame: each found marker as a green square of side
/// size_px centred on its centre, with its name; each predicted one as a yellow square (of
/// the found markers' mean size, or 20 px when none is found); a line of how many were found
/// in the top-left corner. Precondition: `frame` is CV_8UC3.
void draw_detection(cv::Mat& frame, const Detection& detection);

/// Draws the armed pose as red squares (the thesis's figure A.2), one per marker of the
/// armed detection. Precondition: `frame` is CV_8UC3.
void draw_armed(cv::Mat& frame, const Detection& armed);

/// Draws the twist as six bars in the bottom-left corner, each scaled to its limit
/// (limits.linear_speed for vx..vz, limits.angular_speed for wx..wz), with a status line
/// above them. Precondition: `frame` is CV_8UC3.
void draw_twist_bars(cv::Mat& frame, const Vector6d& twist, double linear_limit,
                     double angular_limit, const std::string& status);

}  // namespace markerservo
