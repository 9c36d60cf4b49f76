#pragma once
// Scenes the tag boards' detector tests share: the board alone in clean light at known poses.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>

#include "markerservo/config/config.hpp"
#include "markerservo/detector.hpp"
#include "markerservo/synth/footage.hpp"
#include "markerservo/synth/renderer.hpp"
#include "markerservo/synth/scenario.hpp"
#include "markerservo/synth/truth.hpp"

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

/// How a tracking detector of `c`'s board does on the axes scenario (the board moved along x
/// and y at 0.8 m, no hand, clean light), every third of its first 150 frames: the largest
/// centre error [px], and the frames answered from search windows. Fails the test in a frame
/// where a tag is not found.
struct MovingBoardRun {
  double worst_px = 0;
  int tracked = 0;
  int frames = 0;
};
inline MovingBoardRun run_moving_tag_board(const Config& c) {
  const Scenario scenario("axes", 1);
  RenderOptions o;
  o.hand = false;
  o.supersample = 2;
  const SceneRenderer r(c.camera, c.board, lighting_preset("clean"), o, 1);
  auto detector = make_detector(c.board, c.camera, {"fast", true});
  const Eigen::Isometry3d armed = scenario.at(0).T_camera_board;
  MovingBoardRun run;
  for (int i = 0; i < 150; i += 3) {
    const double t = i / 30.0;
    double blur = 0;
    const auto shutter = shutter_states(scenario, c.camera, c.board, t, 0, blur);
    const Detection d = detector->detect(r.render(shutter, static_cast<std::uint64_t>(i)));
    const FrameTruth truth = compute_truth(c.camera, c.board, scenario.at(t), armed, i, t, blur);
    ++run.frames;
    EXPECT_EQ(d.found(), 4) << "frame " << i;
    run.tracked += d.tracked ? 1 : 0;
    for (std::size_t k = 0; k < 4; ++k) {
      if (d.markers[k].status != MarkerStatus::found) continue;
      run.worst_px = std::max(run.worst_px, (d.markers[k].uv - truth.markers[k].uv).norm());
    }
  }
  return run;
}

}  // namespace markerservo::test
