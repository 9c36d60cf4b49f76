#pragma once

#include <filesystem>
#include <string>

#include "markerservo/classify/classifier_settings.hpp"
#include "markerservo/core/board.hpp"
#include "markerservo/core/camera.hpp"
#include "markerservo/core/sink_settings.hpp"
#include "markerservo/kinematics/robot_settings.hpp"
#include "markerservo/safety/limits_settings.hpp"
#include "markerservo/servo/servo_settings.hpp"
#include "markerservo/shaping/axes_settings.hpp"
#include "markerservo/source/camera_controls.hpp"

namespace markerservo {

/// The whole configuration file, one section per module, each module's settings beside its
/// code (docs/library.md, "Settings"). See docs/configuration.md for every key.
struct Config {
  CameraModel camera;
  CameraControls capture;  ///< the `camera` section's controls of a live camera
  BoardModel board;
  ClassifierSettings detector;
  ServoSettings servo;
  LimitsSettings limits;
  AxesSettings axes;
  RobotSettings robot;
  SinksSettings sinks;
  bool operator==(const Config&) const = default;
};

/// Parses a configuration from YAML text. `origin` names the source in error messages; a
/// relative `camera.calibration_file` is taken from `base_dir` (the working directory when
/// empty). Throws Error naming the key, the bad value and what is allowed.
[[nodiscard]] Config parse_config(const std::string& yaml_text,
                                  const std::string& origin = "config",
                                  const std::filesystem::path& base_dir = {});

/// Reads and parses a configuration file; a relative `camera.calibration_file` is taken from
/// the file's folder. Throws Error (also for an unreadable file).
[[nodiscard]] Config load_config(const std::filesystem::path& path);

/// The built-in default configuration (the same as config/default.yaml).
[[nodiscard]] Config default_config();

/// Serialises a configuration to YAML; parse_config(to_yaml(c)) == c.
[[nodiscard]] std::string to_yaml(const Config& config);

}  // namespace markerservo
