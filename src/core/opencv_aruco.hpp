#pragma once
// The core's bridge to OpenCV's aruco module (opencv_contrib), private to src/: no public
// header names an aruco type, so a program that links the core needs no contrib headers.

#include <opencv2/aruco.hpp>
#include <opencv2/aruco/charuco.hpp>

#include "markerservo/core/aruco_dictionary.hpp"

namespace markerservo {

/// OpenCV's dictionary of that name.
[[nodiscard]] cv::Ptr<cv::aruco::Dictionary> opencv_dictionary(ArucoDictionary dictionary);

}  // namespace markerservo
