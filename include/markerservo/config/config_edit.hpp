#pragma once

#include <string>

#include "markerservo/config/config.hpp"
#include "markerservo/core/camera.hpp"
#include "markerservo/core/colour.hpp"

namespace markerservo {

/// The text of the built-in default configuration, config/default.yaml with its comments.
[[nodiscard]] const char* default_config_text();

/// A configuration text after an edit.
struct ConfigEdit {
  std::string text;            ///< the new YAML text
  bool comments_kept = false;  ///< true when only the edited lines changed (comments survive)
};

/// The YAML text `yaml_text` with colour `name`'s HSV range replaced by `range`, every other
/// key unchanged. When the colour is written as a one-line flow map under `colours:` (as in
/// config/default.yaml), only that line is rewritten and the comments survive; otherwise the
/// text is to_yaml of the parsed configuration with the new range (comments lost). Either
/// way the result is checked: parse_config of it equals the old configuration with only that
/// range changed. Throws Error for a text that does not parse, or "NAME: must be one of the
/// configured colours (red, ...)" for an unknown colour.
[[nodiscard]] ConfigEdit set_colour_range(const std::string& yaml_text, const std::string& name,
                                          const HsvRange& range,
                                          const std::string& origin = "config");

/// `camera` rounded as set_camera_intrinsics writes it: fx, fy, cx, cy to 0.001 px, the
/// distortion to 1e-7.
[[nodiscard]] CameraModel rounded_intrinsics(const CameraModel& camera);

/// The YAML text `yaml_text` with the `camera` section's size, intrinsics and distortion set to
/// rounded_intrinsics(camera): the lines of `width`, `height`, `fx`, `fy`, `cx`, `cy` and
/// `distortion` rewritten in place (their comments kept), those missing added, and `hfov_deg`
/// and `calibration_file` (which cannot stand beside them) taken out; every other line, the
/// camera controls included, is left as it is. A file without a `camera` section gets one at
/// its end. When the section is not a block of one-line keys, the text is to_yaml of the
/// parsed configuration with the new camera (comments lost). Either way the result is
/// checked: parse_config of it equals the old configuration with only the camera changed.
/// Throws Error for a text that does not parse or a camera the configuration cannot hold.
[[nodiscard]] ConfigEdit set_camera_intrinsics(const std::string& yaml_text,
                                               const CameraModel& camera,
                                               const std::string& origin = "config");

}  // namespace markerservo
