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

/// How the light and the camera differ from the preset at one instant, as in a room during a
/// shift (the `light` scenario): the main light's colour temperature drifts, the camera's
/// auto-exposure steps, a second lamp switches on. The default changes nothing.
struct LightChange {
  double temperature_k = 6500;  ///< colour temperature of the preset's light [K]; 6500 its own
  double exposure_stops = 0;    ///< the camera's exposure relative to the preset's [EV]
  double lamp = 0;              ///< the desk lamp's output, 0 off .. 1 full [-]
  bool operator==(const LightChange&) const = default;
};

/// The desk lamp of LightChange::lamp: a neutral-white LED on the left, above the board.
struct Lamp {
  double temperature_k = 5000;                ///< its colour temperature [K]
  double irradiance = 0.6;                    ///< on a facing surface at full output [-]
  Eigen::Vector3d position{-0.6, -0.4, 0.5};  ///< in the camera frame [m]
  Eigen::Vector2d pool_centre{0.15, 0.2};     ///< its pool of light, fraction of w, h
  double pool_radius = 0.45;                  ///< the pool's half-width, fraction of w
};

/// The colour of light at `kelvin` [1000, 25000] relative to 6500 K, as linear B, G, R gains
/// of equal luminance (Rec. 709 weights): 3000 K is about (0.47, 0.98, 1.34). From the
/// Planckian locus's chromaticity (Kim et al.'s cubic fit) through CIE XYZ to linear sRGB.
[[nodiscard]] Eigen::Vector3d temperature_gain(double kelvin);

/// The preset called `name` (morning, afternoon, evening, clean); throws Error otherwise.
[[nodiscard]] Lighting lighting_preset(const std::string& name);

/// Names of the presets, in a stable order.
[[nodiscard]] const std::vector<std::string>& lighting_names();

}  // namespace markerservo
