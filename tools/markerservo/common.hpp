#pragma once

#include <string>

#include "markerservo/config/config.hpp"

namespace markerservo::cli {

/// The config named by --config, or the built-in default when the path is empty.
Config config_or_default(const std::string& path);

/// Options shared by the subcommands that read a config.
struct ConfigOption {
  std::string path;  ///< --config; empty means the built-in default
};

}  // namespace markerservo::cli
