#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace markerservo {

/// How a scene is lit and how the camera records it. The presets follow the thesis's three
/// videos (morning 10 a.m., afternoon 1 p.m., evening 6 p.m.); "clean" has no noise, no
/// compression and even light, for tests that compare rendered pixels with ground truth.
struct Lighting {
  std::string name;
  Eigen::Vector3d cast{1, 1, 1};  ///< white-balance error per channel, B G R order [-]
  double exposure = 1.0;          ///< overall gain on linear irradiance [-]
  double ambient = 0.45;          ///< irradiance from everywhere [-]
  double diffuse = 0.55;          ///< irradiance of the point light on a facing surface [-]
  Eigen::Vector3d light_position{0.3, -0.6, -0.2};  ///< point light in the camera frame [m]
  double gradient = 0.0;                     ///< illumination change across the image width [-]
  Eigen::Vector2d gradient_direction{1, 0};  ///< direction of increasing light (image axes)
  double vignette = 0.0;                     ///< fractional light loss at the image corners [-]
  double specular = 0.0;                     ///< peak of the glossy highlight on the board [-]
  double specular_sigma = 0.03;              ///< radius of the highlight on the board [m]
  double read_noise = 0.0;                   ///< sensor noise standard deviation, linear units [-]
  double shot_noise = 0.0;                   ///< photon noise: variance per unit signal [-]
  double lens_blur = 0.0;                    ///< optical blur, Gaussian standard deviation [px]
  int jpeg_quality = 0;        ///< JPEG round trip of every frame, 0 for none [1..100]
  double exposure_time = 0.0;  ///< shutter time, source of motion blur [s]
};

/// The preset called `name` (morning, afternoon, evening, clean); throws Error otherwise.
[[nodiscard]] Lighting lighting_preset(const std::string& name);

/// Names of the presets, in a stable order.
[[nodiscard]] const std::vector<std::string>& lighting_names();

}  // namespace markerservo
