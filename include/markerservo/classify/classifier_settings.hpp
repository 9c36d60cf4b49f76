#pragma once

#include <array>

#include "markerservo/core/enum_names.hpp"

namespace markerservo {

/// How the fast detector's colour classifier follows the light (`detector.colour_adaptation`).
enum class ColourAdaptation {
  off,    ///< the calibrated HSV ranges as they are, whatever the light does
  board,  ///< a colour correction measured on the tracked board: its four inner squares,
          ///< their outer squares and the plate, against how they looked when tracking began
};

/// detector.colour_adaptation's names.
constexpr std::array<EnumName<ColourAdaptation>, 2> enum_names(ColourAdaptation) {
  return {{{ColourAdaptation::off, "off"}, {ColourAdaptation::board, "board"}}};
}
static_assert(enum_names_valid<ColourAdaptation>());

/// The colour classifier's settings: the `detector` section (make_detector, ColourAdapter).
struct ClassifierSettings {
  ColourAdaptation adaptation = ColourAdaptation::off;  ///< how the classifier follows the light
  /// Share of the way from the current correction to the one measured in a frame that is taken
  /// in that frame (1: at once) [-]
  double adaptation_rate = 0.5;
  /// Largest correction of one channel's light either way: each gain stays within
  /// [1 / max_gain, max_gain] [-]
  double max_gain = 8.0;
  bool operator==(const ClassifierSettings&) const = default;
};

}  // namespace markerservo
