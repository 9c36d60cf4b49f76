#include "common.hpp"

namespace markerservo::cli {

Config config_or_default(const std::string& path) {
  return path.empty() ? default_config() : load_config(path);
}

}  // namespace markerservo::cli
