#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "markerservo/core/board.hpp"
#include "markerservo/core/camera.hpp"
#include "markerservo/synth/background.hpp"
#include "markerservo/synth/lighting.hpp"
#include "markerservo/synth/scenario.hpp"

namespace markerservo {

/// Options of the synthetic camera.
struct RenderOptions {
  int supersample = 4;  ///< samples per pixel along each axis (4 -> 16 samples) [1..8]
  /// A pixel whose four corners see one region (plate, square, room) at every instant of the
  /// shutter takes one ray per instant instead of supersample^2: the same image but for the
  /// shading's variation inside a pixel. Off: every pixel is supersampled.
  bool adaptive = true;
  bool hand = true;              ///< draw the operator's hand
  BackgroundOptions background;  ///< what stands behind the board
};

/// Renders the board, the hand and the room as a camera records them: every pixel is the
/// mean of supersample^2 rays (stratified), so edges are antialiased and a centroid of the
/// rendered colour is the centroid of the projected square; in a moving frame the rays are
/// also spread over the shutter time, which is motion blur. Lighting, sensor noise and JPEG
/// compression follow the Lighting preset. Deterministic for a seed and frame index.
class SceneRenderer {
 public:
  SceneRenderer(const CameraModel& camera, const BoardModel& board, const Lighting& lighting,
                const RenderOptions& options, std::uint64_t seed);

  /// One BGR 8-bit frame. `shutter` holds the scene at instants spread evenly over the
  /// exposure (one state for no blur); precondition: not empty, at most 64 states. The light
  /// of the middle instant (SceneState::light) changes the preset's for the whole frame.
  [[nodiscard]] cv::Mat render(const std::vector<SceneState>& shutter,
                               std::uint64_t frame_index) const;

  [[nodiscard]] const CameraModel& camera() const { return camera_; }
  [[nodiscard]] const Lighting& lighting() const { return lighting_; }

 private:
  void render_board(const std::vector<SceneState>& shutter, const LightChange& change,
                    cv::Mat& linear) const;
  void finish(const cv::Mat& linear, std::uint64_t frame_index, const LightChange& change,
              cv::Mat& out) const;

  CameraModel camera_;
  BoardModel board_;
  Lighting lighting_;
  RenderOptions options_;
  std::uint64_t seed_;
  cv::Mat illumination_;       // CV_32F, the light field over the image [-]
  cv::Mat background_linear_;  // CV_32FC3, linear irradiance of the room
  cv::Mat room_albedo_;        // CV_32FC3, the room's linear albedo
  cv::Mat lamp_field_;         // CV_32F, the desk lamp's pool of light [-]
  Lamp lamp_;
  std::vector<Eigen::Vector2f> corner_rays_;  // (w+1) x (h+1) normalised rays at pixel corners
  std::vector<Eigen::Vector3f> albedo_;       // linear BGR albedo per region id
};

}  // namespace markerservo
