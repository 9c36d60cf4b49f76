#pragma once

#include <Eigen/Core>
#include <array>

#include "markerservo/core/board.hpp"
#include "markerservo/synth/scenario.hpp"

namespace markerservo {

/// A capsule (a segment swept by a disc) in the board plane [m].
struct Capsule {
  Eigen::Vector2f a, b;
  float radius = 0;

  /// Distance from p to the segment divided by the radius: < 1 inside [-].
  [[nodiscard]] float relative_distance(const Eigen::Vector2f& p) const;
};

/// The operator's hand in board coordinates: four fingers on the printed face (in front of
/// the plate) and the palm and forearm behind it, visible below the plate's bottom edge.
struct HandShape {
  std::array<Capsule, 4> fingers;
  Capsule forearm;

  HandShape() = default;
  HandShape(const HandState& state, const BoardModel& board);

  /// Shading of the fingers at board point p, in (0, 1], or 0 where no finger is.
  [[nodiscard]] float front(const Eigen::Vector2f& p) const;
  /// Shading of the palm and forearm at p, or 0 where they are not.
  [[nodiscard]] float back(const Eigen::Vector2f& p) const;
};

}  // namespace markerservo
