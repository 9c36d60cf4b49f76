#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <string>

#include "markerservo/core/error.hpp"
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
  ServoSettings servo;
  servo.dead_zone_linear = 0;
  servo.dead_zone_angular = 0;
  servo.gain_linear = 2.0;
  servo.gain_angular = 0.5;
  servo.sensitivity = {1, 1, 3, 1, 1, 0.5};
  Vector6d d;
  d << 0.01, -0.02, 0.01, 0.1, 0.2, -0.4;
  const Vector6d t = shape_twist(d, servo, LimitsSettings{});
  Vector6d want;
  want << 0.02, -0.04, 0.06, 0.05, 0.1, -0.1;
  EXPECT_TRUE(t.isApprox(want, 1e-12)) << t.transpose();
}

TEST(Shaping, TheThesisNormalisationGivesTheMaximumSpeedInTheSameDirection) {
  ServoSettings servo;
  servo.normalise = true;
  LimitsSettings limits;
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
  AxesSettings axes;
  axes.map = {"-x", "z", "+y", "-rx", "rz", "ry"};
  Vector6d t;
  t << 1, 2, 3, 4, 5, 6;
  Vector6d want;
  want << -1, 3, 2, -4, 6, 5;
  EXPECT_EQ(map_axes(axes, t), want);
  EXPECT_EQ(map_axes(AxesSettings{}, t), t);
}

// Every one of the 24 axis-aligned rotations gives the map that rotates the twist by it.
TEST(AxisMap, FromARotationRotatesTheTwist) {
  Vector6d t;
  t << 1, -2, 3, -4, 5, -6;
  int rotations = 0;
  for (int p = 0; p < 6; ++p) {
    std::array<int, 3> perm{0, 1, 2};
    for (int k = 0; k < p; ++k) std::next_permutation(perm.begin(), perm.end());
    for (int signs = 0; signs < 8; ++signs) {
      Eigen::Matrix3d R = Eigen::Matrix3d::Zero();
      for (int i = 0; i < 3; ++i) R(i, perm[i]) = (signs >> i) & 1 ? -1.0 : 1.0;
      if (R.determinant() < 0) continue;
      ++rotations;
      Vector6d want;
      want << R * t.head<3>(), R * t.tail<3>();
      EXPECT_EQ(map_axes(axes_from_rotation(R), t), want) << R;
    }
  }
  EXPECT_EQ(rotations, 24);
}

// The closed loop's eye-in-hand camera looks along base x, its x to the robot's right (-y),
// its y down (-z).
TEST(AxisMap, FromTheForwardLookingCamera) {
  Eigen::Matrix3d R;
  R.col(0) = -Eigen::Vector3d::UnitY();
  R.col(1) = -Eigen::Vector3d::UnitZ();
  R.col(2) = Eigen::Vector3d::UnitX();
  const AxesSettings axes = axes_from_rotation(R);
  const std::array<std::string, 6> want{"z", "-x", "-y", "rz", "-rx", "-ry"};
  EXPECT_EQ(axes.map, want);
}

TEST(AxisMap, FromARotationThatIsNotAxisAlignedIsAnError) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  try {
    (void)axes_from_rotation(R);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("must be the base axes up to order and sign"),
              std::string::npos)
        << e.what();
  }
  Eigen::Matrix3d mirror = Eigen::Matrix3d::Identity();
  mirror(0, 0) = -1;
  EXPECT_THROW((void)axes_from_rotation(mirror), Error);
}

}  // namespace
}  // namespace markerservo

namespace markerservo {
namespace {

/// Frames in which axis ry switched between resting and commanding, over a displacement
/// hovering about `centre` by +-0.015 rad (seeded), with sigma 0.02 rad.
int switches(const ServoSettings& servo, double centre) {
  DeadZone zone(servo);
  Vector6d sigma = Vector6d::Zero();
  sigma[4] = 0.02;
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> noise(-0.015, 0.015);
  int n = 0;
  bool was = false;
  for (int k = 0; k < 500; ++k) {
    Vector6d d = Vector6d::Zero();
    d[4] = centre + noise(rng);
    (void)zone.apply(d, sigma);
    n += zone.active(4) != was ? 1 : 0;
    was = zone.active(4);
  }
  return n;
}

TEST(DeadZone, StartsBeyondZoneAndSigmasInQuadratureStopsSigmasBelowAndEndsAtZero) {
  ServoSettings s;  // dead zone 0.035 rad, start 3 sigma, stop 1 sigma
  DeadZone zone(s);
  Vector6d sigma = Vector6d::Zero();
  sigma[4] = 0.02;
  const double start = std::hypot(0.035, 0.06);  // 0.0695 rad
  const double stop = start - 0.04;              // 2 sigma below: 0.0295 rad
  const auto ry = [&](double value) {
    Vector6d d = Vector6d::Zero();
    d[4] = value;
    return zone.apply(d, sigma)[4];
  };
  EXPECT_EQ(ry(0.065), 0.0);                    // beyond the fixed zone and 3 sigma, within both
  EXPECT_NEAR(ry(0.070), 0.070 - stop, 1e-12);  // starts: the stop zone is subtracted
  EXPECT_NEAR(ry(0.045), 0.045 - stop, 1e-12);  // still commanding below the start
  EXPECT_NEAR(ry(-0.050), -0.050 + stop, 1e-12);
  EXPECT_EQ(ry(0.029), 0.0);  // stops 2 sigma below the start
  EXPECT_EQ(ry(0.065), 0.0);  // and needs the start again
  EXPECT_GT(ry(start + 1e-9), 0.0);
  // With no sigma the fixed zones alone, as apply_dead_zone.
  Vector6d d;
  d << 0.02, -0.005, 0.011, 0.04, -0.03, 0.0;
  const Vector6d fixed = apply_dead_zone(d, s.dead_zone_linear, s.dead_zone_angular);
  DeadZone plain(s);
  EXPECT_LT((plain.apply(d, Vector6d::Zero()) - fixed).norm(), 1e-15);
}

TEST(DeadZone, HysteresisDoesNotChatterOnNoiseAboutTheStart) {
  ServoSettings s;
  const double start = std::hypot(s.dead_zone_angular, 3 * 0.02);
  // Noise about the start: it starts once and stays on, as start - 0.015 > stop.
  EXPECT_EQ(switches(s, start), 1);
  // Noise just under the start from rest: it never starts.
  EXPECT_EQ(switches(s, start - 0.016), 0);
  // Without hysteresis the same noise chatters.
  s.stop_sigmas = s.start_sigmas;
  EXPECT_GT(switches(s, start), 100);
}

TEST(OneEuroFilter, OffPassesThroughAndOnSmoothsRestButFollowsAFastMove) {
  ServoSettings servo;
  Vector6d sigma = Vector6d::Constant(0.01);
  OneEuroFilter off(servo);
  const Vector6d x = Vector6d::Constant(0.2);
  EXPECT_EQ(off.apply(x, sigma), x);
  EXPECT_EQ(sigma, Vector6d::Constant(0.01));

  servo.smooth_min_cutoff_hz = 1.0;
  servo.smooth_beta = 1.0;
  OneEuroFilter on(servo);
  // Seeded noise of 0.01 at rest: the filtered output keeps about half of it (the noise's
  // own speed raises the cut-off), and the sigma it reports says so.
  std::mt19937 rng(42);
  std::normal_distribution<double> noise(0.0, 0.01);
  double sum = 0;
  int n = 0;
  for (int k = 0; k < 600; ++k) {
    Vector6d in;
    for (int i = 0; i < 6; ++i) in[i] = noise(rng);
    sigma = Vector6d::Constant(0.01);
    const Vector6d out = on.apply(in, sigma);
    if (k >= 30) {
      sum += out[4] * out[4];
      ++n;
    }
  }
  EXPECT_LT(std::sqrt(sum / n), 0.006);
  EXPECT_LT(sigma[4], 0.006);
  EXPECT_GT(sigma[4], 0.001);
  // A fast move (1 m/s, a hundred dead zones a second on x) raises the cut-off: the output
  // is within 10 % of the input after ten frames.
  on.reset();
  Vector6d out = Vector6d::Zero();
  for (int k = 0; k <= 10; ++k) {
    sigma = Vector6d::Zero();
    out = on.apply(Vector6d::Constant(k / 30.0), sigma);
  }
  EXPECT_NEAR(out[0], 10 / 30.0, 0.1 * 10 / 30.0);
}

}  // namespace
}  // namespace markerservo
