#pragma once

#include <stdexcept>
#include <string>

namespace markerservo {

/// The one exception type of the project: a broken contract or a bad configuration.
/// The message names the key (or argument), the bad value and what is allowed, e.g.
/// "servo.gain = -1: must be > 0". Expected per-frame outcomes are values, never this.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace markerservo
