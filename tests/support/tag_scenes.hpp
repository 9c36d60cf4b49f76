#pragma once
// Scenes the tag boards' detector tests share: the board alone in clean light at known poses.

#include <array>

#include "markerservo/config/config.hpp"
#include "markerservo/synth/renderer.hpp"
#include "markerservo/synth/scenario.hpp"

namespace markerservo::test {

/// The board alone, clean light, no hand, no room.
inline SceneRenderer tag_renderer(const Config& c, const BoardModel& board) {
  RenderOptions o;
  o.hand = false;
  o.background = {false, false};
  return {c.camera, board, lighting_preset("clean"), o, 1};
}

/// The home pose moved by 3 cm, -2 cm and 10 cm and turned by `w` [rad].
inline SceneState tag_pose(const Eigen::Vector3d& w) {
  SceneState s;
  s.T_camera_board =
      apply_displacement(Scenario::home_pose(), (Vector6d() << 0.03, -0.02, 0.1, w).finished());
  return s;
}

/// Four turns of the board [rad]: none, two tilts with a turn, a tilt with a half turn.
inline const std::array<Eigen::Vector3d, 4> kTagTurns{
    Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.4, -0.3, 0.5), Eigen::Vector3d(-0.4, 0.2, -0.6),
    Eigen::Vector3d(0.6, 0.5, 3.0)};

}  // namespace markerservo::test
