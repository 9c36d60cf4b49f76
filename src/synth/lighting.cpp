#include "markerservo/synth/lighting.hpp"

#include <fmt/format.h>

#include <algorithm>

#include "markerservo/core/error.hpp"

namespace markerservo {

const std::vector<std::string>& lighting_names() {
  static const std::vector<std::string> names{"morning", "afternoon", "evening", "clean"};
  return names;
}

namespace {

/// Linear sRGB (R, G, B) of the Planckian radiator at `kelvin`, at luminance Y = 1.
Eigen::Vector3d planck_rgb(double kelvin) {
  const double T = std::clamp(kelvin, 1667.0, 25000.0);
  const double t = 1e3 / T;
  // Kim, Kang, Kim and Kim (2002): the locus's CIE x and y, cubic in 1/T.
  const double x = T <= 4000
                       ? -0.2661239 * t * t * t - 0.2343589 * t * t + 0.8776956 * t + 0.179910
                       : -3.0258469 * t * t * t + 2.1070379 * t * t + 0.2226347 * t + 0.240390;
  double y = 0;
  if (T <= 2222) {
    y = -1.1063814 * x * x * x - 1.34811020 * x * x + 2.18555832 * x - 0.20219683;
  } else if (T <= 4000) {
    y = -0.9549476 * x * x * x - 1.37418593 * x * x + 2.09137015 * x - 0.16748867;
  } else {
    y = 3.0817580 * x * x * x - 5.87338670 * x * x + 3.75112997 * x - 0.37001483;
  }
  const double X = x / y, Y = 1.0, Z = (1.0 - x - y) / y;
  return {3.2404542 * X - 1.5371385 * Y - 0.4985314 * Z,
          -0.9692660 * X + 1.8760108 * Y + 0.0415560 * Z,
          0.0556434 * X - 0.2040259 * Y + 1.0572252 * Z};
}

}  // namespace

Eigen::Vector3d temperature_gain(double kelvin) {
  const Eigen::Vector3d rgb = planck_rgb(kelvin).cwiseQuotient(planck_rgb(6500.0));
  const Eigen::Vector3d clamped = rgb.cwiseMax(0.0);
  const double luma = 0.2126 * clamped[0] + 0.7152 * clamped[1] + 0.0722 * clamped[2];
  return Eigen::Vector3d(clamped[2], clamped[1], clamped[0]) / luma;
}

Lighting lighting_preset(const std::string& name) {
  Lighting l;
  l.name = name;
  if (name == "morning") {
    // Cool daylight from a window on the left: a strong gradient across the room, sun glare
    // on the board at some tilts, a fast shutter. The glare is that of a matte print (the
    // docs/running.md asks for one): it pales the colours; a glossy print would erase them.
    l.cast = {1.10, 1.0, 0.90};
    l.exposure = 1.0;
    l.ambient = 0.35;
    l.diffuse = 0.75;
    l.light_position = {-1.2, -0.5, 0.2};
    l.gradient = 0.55;
    l.gradient_direction = {-1.0, -0.2};
    l.vignette = 0.15;
    l.specular = 0.2;
    l.specular_sigma = 0.04;
    l.read_noise = 0.006;
    l.shot_noise = 0.0006;
    l.lens_blur = 0.55;
    l.jpeg_quality = 85;
    l.exposure_time = 1.0 / 250;
  } else if (name == "afternoon") {
    // Bright, nearly neutral overhead light behind the camera: highlights near clipping,
    // a mild top-down gradient.
    l.cast = {0.98, 1.0, 1.03};
    l.exposure = 1.25;
    l.ambient = 0.5;
    l.diffuse = 0.6;
    l.light_position = {0.15, -0.45, -0.2};
    l.gradient = 0.2;
    l.gradient_direction = {0.0, -1.0};
    l.vignette = 0.1;
    l.specular = 0.15;
    l.specular_sigma = 0.05;
    l.read_noise = 0.004;
    l.shot_noise = 0.0004;
    l.lens_blur = 0.5;
    l.jpeg_quality = 80;
    l.exposure_time = 1.0 / 120;
  } else if (name == "evening") {
    // Dim, warm lamp light: a long shutter (more blur), high gain (more noise), strong
    // vignetting and a lamp's radial fall-off from the right.
    l.cast = {0.72, 0.95, 1.22};
    l.exposure = 0.75;
    l.ambient = 0.3;
    l.diffuse = 0.7;
    l.light_position = {0.8, -0.4, 0.1};
    l.gradient = 0.45;
    l.gradient_direction = {1.0, 0.3};
    l.vignette = 0.3;
    l.specular = 0.12;
    l.specular_sigma = 0.05;
    l.read_noise = 0.015;
    l.shot_noise = 0.0025;
    l.lens_blur = 0.75;
    l.jpeg_quality = 70;
    l.exposure_time = 1.0 / 40;
  } else if (name == "clean") {
    l.ambient = 1.0;
    l.diffuse = 0.0;
  } else {
    throw Error(fmt::format("\"{}\": unknown lighting preset; known are {}", name,
                            fmt::join(lighting_names(), ", ")));
  }
  return l;
}

}  // namespace markerservo
