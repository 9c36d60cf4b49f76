#pragma once

#include <functional>
#include <string>

#include "markerservo/core/error.hpp"

namespace markerservo::test {

/// The message of the markerservo::Error that `f` throws, or "no error".
inline std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace markerservo::test
