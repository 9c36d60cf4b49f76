#include <gtest/gtest.h>

#include "markerservo/core/camera.hpp"

namespace markerservo {
namespace {

TEST(Camera, FromFovPutsThePrincipalPointAtTheImageCentre) {
  const CameraModel c = CameraModel::from_fov(640, 480, 60.0);
  EXPECT_NEAR(c.fx, 320.0 / std::tan(M_PI / 6), 1e-9);
  EXPECT_DOUBLE_EQ(c.fx, c.fy);
  EXPECT_DOUBLE_EQ(c.cx, 319.5);
  EXPECT_DOUBLE_EQ(c.cy, 239.5);
  EXPECT_NEAR(c.hfov_deg(), 60.0, 1e-9);
}

TEST(Camera, ProjectsTheOpticalAxisToThePrincipalPointAndRightToPlusU) {
  const CameraModel c = CameraModel::from_fov(640, 480, 60.0);
  const Eigen::Vector2d centre = c.project({0, 0, 2});
  EXPECT_NEAR(centre.x(), c.cx, 1e-12);
  EXPECT_NEAR(centre.y(), c.cy, 1e-12);
  const Eigen::Vector2d right_down = c.project({0.1, 0.05, 1});
  EXPECT_NEAR(right_down.x(), c.cx + 0.1 * c.fx, 1e-9);
  EXPECT_NEAR(right_down.y(), c.cy + 0.05 * c.fy, 1e-9);
}

TEST(Camera, DistortionMatchesOpenCvsModel) {
  CameraModel c = CameraModel::from_fov(640, 480, 60.0);
  c.distortion = {0.1, -0.05, 0.001, -0.002, 0.01};
  EXPECT_FALSE(c.is_pinhole());
  const double x = 0.3, y = -0.2;
  const double r2 = x * x + y * y;
  const double radial = 1 + 0.1 * r2 - 0.05 * r2 * r2 + 0.01 * r2 * r2 * r2;
  const double xd = x * radial + 2 * 0.001 * x * y + -0.002 * (r2 + 2 * x * x);
  const Eigen::Vector2d uv = c.project({x, y, 1});
  EXPECT_NEAR(uv.x(), c.fx * xd + c.cx, 1e-9);
}

}  // namespace
}  // namespace markerservo
