#pragma once

#include <cstdint>

namespace markerservo {

/// An 8-bit HSV triple in OpenCV's ranges: h 0..179, s and v 0..255.
struct Hsv8 {
  std::uint8_t h = 0;
  std::uint8_t s = 0;
  std::uint8_t v = 0;
};

/// Converts one BGR pixel to HSV exactly as cv::cvtColor(..., COLOR_BGR2HSV) does for 8-bit
/// images (the same fixed-point arithmetic and rounding), so that a classifier built on it
/// agrees pixel for pixel with the thesis's chain.
[[nodiscard]] Hsv8 bgr_to_hsv(std::uint8_t b, std::uint8_t g, std::uint8_t r);

}  // namespace markerservo
