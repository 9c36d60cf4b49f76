#pragma once

#include <array>
#include <string>

namespace markerservo {

/// Axis map from the controller's camera axes to the robot's base axes, the `axes` section
/// (map_axes): entry i names the signed camera axis that drives robot axis i (x, y, z, rx,
/// ry, rz), e.g. "-x".
struct AxesSettings {
  std::array<std::string, 6> map{"x", "y", "z", "rx", "ry", "rz"};
  bool operator==(const AxesSettings&) const = default;
};

}  // namespace markerservo
