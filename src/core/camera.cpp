#include "markerservo/core/camera.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace markerservo {

CameraModel CameraModel::from_fov(int width, int height, double hfov_deg) {
  CameraModel c;
  c.width = width;
  c.height = height;
  const double half = hfov_deg * std::numbers::pi / 360.0;
  c.fx = 0.5 * width / std::tan(half);
  c.fy = c.fx;
  c.cx = 0.5 * (width - 1);
  c.cy = 0.5 * (height - 1);
  return c;
}

Eigen::Vector2d CameraModel::project(const Eigen::Vector3d& p) const {
  const double x = p.x() / p.z();
  const double y = p.y() / p.z();
  if (is_pinhole()) {
    return {fx * x + cx, fy * y + cy};
  }
  const auto [k1, k2, p1, p2, k3] = distortion;
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const double xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
  const double yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
  return {fx * xd + cx, fy * yd + cy};
}

bool CameraModel::is_pinhole() const {
  return std::all_of(distortion.begin(), distortion.end(), [](double k) { return k == 0.0; });
}

std::optional<CameraModel> CameraModel::scaled_to(int new_width, int new_height) const {
  if (!(new_width > 0 && new_height > 0 && width > 0 && height > 0)) return std::nullopt;
  const double sx = static_cast<double>(new_width) / width;
  const double sy = static_cast<double>(new_height) / height;
  if (std::abs(height * sx - new_height) > 0.5) return std::nullopt;
  CameraModel c = *this;
  c.width = new_width;
  c.height = new_height;
  c.fx = fx * sx;
  c.fy = fy * sy;
  // Pixel centres at integers: the image's edge, at -0.5, stays at the edge.
  c.cx = (cx + 0.5) * sx - 0.5;
  c.cy = (cy + 0.5) * sy - 0.5;
  return c;
}

double CameraModel::hfov_deg() const {
  return 360.0 / std::numbers::pi * std::atan(0.5 * width / fx);
}

}  // namespace markerservo
