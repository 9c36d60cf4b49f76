#pragma once
// Units the tests share.

#include <numbers>

namespace markerservo::test {

/// One degree [rad].
inline constexpr double kDeg = std::numbers::pi / 180.0;

}  // namespace markerservo::test
