#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>

namespace markerservo {

/// A box in OpenCV's 8-bit HSV space: hue 0..180, saturation and value 0..255.
/// A hue range whose lower bound exceeds its upper bound wraps through 0 (red), as the
/// thesis's calibration tool does: [h_lo, 180] united with [0, h_hi].
struct HsvRange {
  int h_lo = 0;    ///< lowest hue [0..180]
  int h_hi = 180;  ///< highest hue [0..180]; below h_lo means the range wraps
  int s_lo = 0;    ///< lowest saturation [0..255]
  int s_hi = 255;  ///< highest saturation [0..255]
  int v_lo = 0;    ///< lowest value [0..255]
  int v_hi = 255;  ///< highest value [0..255]

  /// True when the hue range wraps through 0.
  [[nodiscard]] bool wraps() const { return h_lo > h_hi; }

  /// True when the HSV triple lies in the box (hue with wrap-around).
  [[nodiscard]] bool contains(int h, int s, int v) const {
    const bool hue_ok = wraps() ? (h >= h_lo || h <= h_hi) : (h >= h_lo && h <= h_hi);
    return hue_ok && s >= s_lo && s <= s_hi && v >= v_lo && v <= v_hi;
  }

  bool operator==(const HsvRange&) const = default;
};

/// An sRGB colour, 8 bits per channel, as printed on the board.
struct Rgb {
  std::uint8_t r = 0;
  std::uint8_t g = 0;
  std::uint8_t b = 0;
  bool operator==(const Rgb&) const = default;
};

/// sRGB 8-bit value to linear light [0, 1] (the IEC 61966-2-1 curve), all 256 of them.
[[nodiscard]] const std::array<float, 256>& srgb_to_linear_table();

/// sRGB 8-bit value to linear light [0, 1].
[[nodiscard]] inline float srgb_to_linear(std::uint8_t v) { return srgb_to_linear_table()[v]; }

/// A printed colour in linear light [0, 1], in OpenCV's B, G, R order.
[[nodiscard]] inline Eigen::Vector3f linear_bgr(const Rgb& c) {
  return {srgb_to_linear(c.b), srgb_to_linear(c.g), srgb_to_linear(c.r)};
}

/// Parses "#rrggbb"; returns false on any other text.
bool parse_hex_rgb(const std::string& text, Rgb& out);

/// Formats as "#rrggbb".
std::string to_hex(const Rgb& c);

/// A named marker colour: how it is printed and which HSV pixels count as it.
struct Colour {
  std::string name;  ///< key in the config's `colours` map
  Rgb print;         ///< the printed sRGB colour
  HsvRange hsv;      ///< the pixels classified as this colour
  bool operator==(const Colour&) const = default;
};

}  // namespace markerservo
