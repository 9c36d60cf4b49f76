#include <gtest/gtest.h>

#include "markerservo/shaping/twist_shaping.hpp"

namespace markerservo {
namespace {

TEST(DeadZone, IsContinuousAndPerAxis) {
  Vector6d d;
  d << 0.005, 0.03, -0.03, 0.02, -0.1, 0.0;
  const Vector6d out = apply_dead_zone(d, 0.01, 0.035);
  EXPECT_EQ(out[0], 0.0);            // inside the linear zone
  EXPECT_NEAR(out[1], 0.02, 1e-15);  // the zone subtracted, no step
  EXPECT_NEAR(out[2], -0.02, 1e-15);
  EXPECT_EQ(out[3], 0.0);  // 0.02 rad is inside the angular zone
  EXPECT_NEAR(out[4], -0.065, 1e-15);
  // Continuity at the edge of the zone.
  Vector6d edge = Vector6d::Constant(0.0100001);
  EXPECT_LT(apply_dead_zone(edge, 0.01, 0.01).maxCoeff(), 1e-6);
}

TEST(Shaping, GainsTimesSensitivities) {
  ServoConfig servo;
  servo.dead_zone_linear = 0;
  servo.dead_zone_angular = 0;
  servo.gain_linear = 2.0;
  servo.gain_angular = 0.5;
  servo.sensitivity = {1, 1, 3, 1, 1, 0.5};
  Vector6d d;
  d << 0.01, -0.02, 0.01, 0.1, 0.2, -0.4;
  const Vector6d t = shape_twist(d, servo, LimitsConfig{});
  Vector6d want;
  want << 0.02, -0.04, 0.06, 0.05, 0.1, -0.1;
  EXPECT_TRUE(t.isApprox(want, 1e-12)) << t.transpose();
}

TEST(Shaping, TheThesisNormalisationGivesTheMaximumSpeedInTheSameDirection) {
  ServoConfig servo;
  servo.normalise = true;
  LimitsConfig limits;
  Vector6d d;
  d << 0.03, 0.04, 0.01, 0, 0, 0.5;
  const Vector6d t = shape_twist(d, servo, limits);
  EXPECT_NEAR(t.head<3>().norm(), limits.linear_speed, 1e-12);
  EXPECT_NEAR(t.tail<3>().norm(), limits.angular_speed, 1e-12);
  EXPECT_GT(t[1], t[0]);
  EXPECT_EQ(t[3], 0.0);
  // Inside every dead zone: no motion, not a normalised zero vector.
  EXPECT_EQ(shape_twist(Vector6d::Constant(0.001), servo, limits), Vector6d::Zero());
}

TEST(AxisMap, SignedPermutation) {
  AxesConfig axes;
  axes.map = {"-x", "z", "+y", "-rx", "rz", "ry"};
  Vector6d t;
  t << 1, 2, 3, 4, 5, 6;
  Vector6d want;
  want << -1, 3, 2, -4, 6, 5;
  EXPECT_EQ(map_axes(axes, t), want);
  EXPECT_EQ(map_axes(AxesConfig{}, t), t);
}

}  // namespace
}  // namespace markerservo
