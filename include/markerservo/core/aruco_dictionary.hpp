#pragma once

#include <array>
#include <opencv2/core.hpp>

#include "markerservo/core/enum_names.hpp"

namespace markerservo {

/// OpenCV's predefined ArUco dictionaries (opencv_contrib's aruco module), by the names
/// other tools give them without the DICT_ prefix: "4x4_50" is DICT_4X4_50. The bits of a
/// dictionary's codes and the number of its codes come from OpenCV, never from a table here.
enum class ArucoDictionary {
  d4x4_50,
  d4x4_100,
  d4x4_250,
  d4x4_1000,
  d5x5_50,
  d5x5_100,
  d5x5_250,
  d5x5_1000,
  d6x6_50,
  d6x6_100,
  d6x6_250,
  d6x6_1000,
  d7x7_50,
  d7x7_100,
  d7x7_250,
  d7x7_1000,
  aruco_original,
  apriltag_16h5,
  apriltag_25h9,
  apriltag_36h10,
  apriltag_36h11,
};

constexpr std::array<EnumName<ArucoDictionary>, 21> enum_names(ArucoDictionary) {
  using D = ArucoDictionary;
  return {{{D::d4x4_50, "4x4_50"},
           {D::d4x4_100, "4x4_100"},
           {D::d4x4_250, "4x4_250"},
           {D::d4x4_1000, "4x4_1000"},
           {D::d5x5_50, "5x5_50"},
           {D::d5x5_100, "5x5_100"},
           {D::d5x5_250, "5x5_250"},
           {D::d5x5_1000, "5x5_1000"},
           {D::d6x6_50, "6x6_50"},
           {D::d6x6_100, "6x6_100"},
           {D::d6x6_250, "6x6_250"},
           {D::d6x6_1000, "6x6_1000"},
           {D::d7x7_50, "7x7_50"},
           {D::d7x7_100, "7x7_100"},
           {D::d7x7_250, "7x7_250"},
           {D::d7x7_1000, "7x7_1000"},
           {D::aruco_original, "aruco_original"},
           {D::apriltag_16h5, "apriltag_16h5"},
           {D::apriltag_25h9, "apriltag_25h9"},
           {D::apriltag_36h10, "apriltag_36h10"},
           {D::apriltag_36h11, "apriltag_36h11"}}};
}
static_assert(enum_names_valid<ArucoDictionary>());

/// How many codes the dictionary holds [-].
[[nodiscard]] int dictionary_size(ArucoDictionary dictionary);

/// The code `id` of the dictionary as OpenCV draws it: (bits + 2) x (bits + 2) cells with
/// the one-cell black border, CV_8UC1, 0 for ink and 255 for paper, row 0 at the top of the
/// printed marker. Precondition: 0 <= id < dictionary_size(dictionary).
[[nodiscard]] cv::Mat marker_cells(ArucoDictionary dictionary, int id);

}  // namespace markerservo
