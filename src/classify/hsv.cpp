#include "markerservo/classify/hsv.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace markerservo {
namespace {

constexpr int kShift = 12;

struct Tables {
  std::array<int, 256> sdiv{};
  std::array<int, 256> hdiv{};
  Tables() {
    for (int i = 1; i < 256; ++i) {
      // The same tables as OpenCV's RGB2HSV_b: rounded reciprocals in 12-bit fixed point.
      sdiv[static_cast<std::size_t>(i)] =
          static_cast<int>(std::lround((255 << kShift) / (1.0 * i)));
      hdiv[static_cast<std::size_t>(i)] =
          static_cast<int>(std::lround((180 << kShift) / (6.0 * i)));
    }
  }
};

const Tables& tables() {
  static const Tables t;
  return t;
}

}  // namespace

Hsv8 bgr_to_hsv(std::uint8_t b8, std::uint8_t g8, std::uint8_t r8) {
  const Tables& t = tables();
  const int b = b8, g = g8, r = r8;
  const int v = std::max({b, g, r});
  const int vmin = std::min({b, g, r});
  const int diff = v - vmin;
  const int s = (diff * t.sdiv[static_cast<std::size_t>(v)] + (1 << (kShift - 1))) >> kShift;
  int h = 0;
  if (v == r) {
    h = g - b;
  } else if (v == g) {
    h = b - r + 2 * diff;
  } else {
    h = r - g + 4 * diff;
  }
  h = (h * t.hdiv[static_cast<std::size_t>(diff)] + (1 << (kShift - 1))) >> kShift;
  if (h < 0) h += 180;
  return {static_cast<std::uint8_t>(std::clamp(h, 0, 255)), static_cast<std::uint8_t>(s),
          static_cast<std::uint8_t>(v)};
}

}  // namespace markerservo
