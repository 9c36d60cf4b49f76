#include "markerservo/synth/hand.hpp"

#include <algorithm>
#include <cmath>

namespace markerservo {

float Capsule::relative_distance(const Eigen::Vector2f& p) const {
  const Eigen::Vector2f ab = b - a;
  const float t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0f, 1.0f);
  return (p - (a + t * ab)).norm() / radius;
}

HandShape::HandShape(const HandState& state, const BoardModel& board) {
  const auto edge = static_cast<float>(0.5 * board.height);
  const auto x0 = static_cast<float>(state.offset_x);
  const auto reach = static_cast<float>(state.reach);
  // Index to little finger: spacing, and lengths as fractions of the middle finger's.
  constexpr std::array<float, 4> kOffset{-0.027f, -0.009f, 0.009f, 0.027f};
  constexpr std::array<float, 4> kLength{0.92f, 1.0f, 0.95f, 0.78f};
  constexpr float kRadius = 0.0085f;
  for (std::size_t i = 0; i < 4; ++i) {
    const float x = x0 + kOffset[i];
    const float tip = edge - std::max(reach * kLength[i] - kRadius, 0.0f);
    fingers[i] = {{x, edge + 0.012f}, {x, tip}, kRadius};
  }
  forearm = {{x0, edge + 0.03f}, {x0 + 0.02f, edge + 0.6f}, 0.045f};
}

namespace {
/// Cylinder-like shading across a capsule: bright along its axis, darker at its rim.
float rim_shade(float rel) {
  return rel >= 1.0f ? 0.0f : 0.7f + 0.3f * std::sqrt(1.0f - rel * rel);
}
}  // namespace

float HandShape::front(const Eigen::Vector2f& p) const {
  float best = 2.0f;
  for (const Capsule& f : fingers) best = std::min(best, f.relative_distance(p));
  return rim_shade(best);
}

float HandShape::back(const Eigen::Vector2f& p) const {
  return rim_shade(forearm.relative_distance(p));
}

}  // namespace markerservo
