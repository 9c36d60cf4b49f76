#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>

namespace markerservo {

/// What the detector knows of one marker in one frame.
enum class MarkerStatus : std::uint8_t {
  missing,    ///< not seen and not predicted
  found,      ///< measured in this frame
  predicted,  ///< not seen; its position comes from the other markers and the board model
};

/// One marker of the board in one frame.
struct MarkerObservation {
  MarkerStatus status = MarkerStatus::missing;
  Eigen::Vector2d uv{0, 0};  ///< centre [px], meaningful unless missing
  double size_px =
      0;  ///< apparent side of the outer square [px] (sqrt of its area); 0 when predicted
};

/// The board in one frame: markers A..D.
struct Detection {
  std::array<MarkerObservation, 4> markers;
  bool tracked =
      false;  ///< found in search windows around the last positions, no full-frame search

  /// Number of markers with status found.
  [[nodiscard]] int found() const {
    int n = 0;
    for (const MarkerObservation& m : markers) n += m.status == MarkerStatus::found ? 1 : 0;
    return n;
  }
};

}  // namespace markerservo
