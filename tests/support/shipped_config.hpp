#pragma once
// The configuration files the project ships (config/*.yaml), as the tests read and edit them.

#include <fstream>
#include <sstream>
#include <string>

#include "markerservo/config/config.hpp"
#include "markerservo/core/error.hpp"

namespace markerservo::test {

/// The text of config/<name> in the source tree.
inline std::string shipped_config_text(const std::string& name) {
  std::ifstream in(std::string(MARKERSERVO_SOURCE_DIR) + "/config/" + name);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// config/<name> with its first `from` replaced by `to`, read; the error's text, or "" when
/// it reads.
inline std::string shipped_config_error(const std::string& name, const std::string& from,
                                        const std::string& to) {
  std::string text = shipped_config_text(name);
  const auto at = text.find(from);
  if (at == std::string::npos) return "test bug: \"" + from + "\" not in " + name;
  text.replace(at, from.size(), to);
  try {
    static_cast<void>(parse_config(text, name));
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace markerservo::test
