#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "markerservo/core/pose.hpp"
#include "markerservo/synth/lighting.hpp"

namespace markerservo {

/// Where the operator's hand is on the board. The hand grips the bottom edge with its
/// fingers on the printed face; `offset_x` slides it along the edge and `reach` is how far
/// the fingers extend up the face, so a hand can cover a marker partly or wholly.
struct HandState {
  double offset_x = 0.0;  ///< centre of the fingers along the board's x [m]
  double reach = 0.025;   ///< finger length on the face, from the bottom edge [m]
};

/// The scene at one instant: the board's pose in the camera frame, the hand and how the
/// light differs from the preset's.
struct SceneState {
  Eigen::Isometry3d T_camera_board = Eigen::Isometry3d::Identity();
  HandState hand;
  LightChange light;
  std::string phase;  ///< name of the scenario segment, e.g. "x", "shake-x", "far"
};

/// A named, timed motion of the hand-held board in front of a fixed camera.
struct ScenarioInfo {
  std::string name;
  std::string description;
  double duration_s = 0;  ///< length at the scenario's natural pace [s]
};

/// Every scenario synth can render, in a stable order.
[[nodiscard]] const std::vector<ScenarioInfo>& scenario_catalogue();

/// A board trajectory: segments of motion relative to a home pose 0.8 m in front of the
/// camera, facing it, plus a seeded physiological tremor and slow sway, as a hand has.
class Scenario {
 public:
  /// The scenario called `name`; throws Error listing the known names otherwise.
  Scenario(const std::string& name, std::uint64_t seed);

  [[nodiscard]] const std::string& name() const { return name_; }
  [[nodiscard]] double duration() const { return duration_; }

  /// The scene at time t [s], 0 <= t; times past the end hold the last pose.
  [[nodiscard]] SceneState at(double t) const;

  /// The home pose: board centre at (0, 0, 0.8) m, board axes along the camera's.
  [[nodiscard]] static Eigen::Isometry3d home_pose();

  struct Segment {
    std::string phase;
    double duration = 0;                           // [s]
    std::function<Vector6d(double)> displacement;  // from home, of local time [s]
    std::function<HandState(double)> hand;         // of local time [s]
  };

 private:
  std::string name_;
  std::vector<Segment> segments_;
  double duration_ = 0;
  std::function<LightChange(double)> light_;  // of time [s]; empty: the preset's light
  // Tremor: per axis, three sinusoids (amplitude, angular frequency, phase).
  std::array<std::array<Eigen::Vector3d, 3>, 6> tremor_{};
};

}  // namespace markerservo
