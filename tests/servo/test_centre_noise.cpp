#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "board_view.hpp"
#include "markerservo/core/error.hpp"
#include "markerservo/servo/centre_noise.hpp"
#include "markerservo/servo/control_law.hpp"

namespace markerservo {
namespace {

using testing::home_pose;
using testing::perfect_detection;

/// A frame's residual sum of squares for four centres with Gaussian noise `sigma` [px]: the
/// fit absorbs six of the eight components, leaving sigma^2 chi^2_2.
double residual_ss(std::mt19937& rng, double sigma) {
  std::normal_distribution<double> n(0.0, sigma);
  const double a = n(rng), b = n(rng);
  return a * a + b * b;
}

TEST(CentreNoise, RecoversSigmaFromChiSquareResiduals) {
  for (const double sigma : {0.01, 0.05, 0.3}) {
    CentreNoise noise;
    std::mt19937 rng(42);
    for (int k = 0; k < 300; ++k) noise.add(residual_ss(rng, sigma));
    ASSERT_TRUE(noise.sigma());
    EXPECT_NEAR(*noise.sigma(), sigma, 0.15 * sigma) << sigma;
    EXPECT_EQ(noise.frames(), 150);  // the window
  }
}

TEST(CentreNoise, AFewOutliersCannotDriveItToZeroOrInfinity) {
  const double sigma = 0.05;
  CentreNoise noise;
  std::mt19937 rng(7);
  for (int k = 0; k < 150; ++k) noise.add(residual_ss(rng, sigma));
  CentreNoise high = noise, low = noise;
  for (int k = 0; k < 5; ++k) {  // a mismatched marker's frames, frames fitting exactly
    high.add(1e6);
    low.add(0.0);
  }
  EXPECT_NEAR(*high.sigma(), sigma, 0.15 * sigma);
  EXPECT_NEAR(*low.sigma(), sigma, 0.15 * sigma);
  // Values that are not residuals are ignored.
  const int frames = noise.frames();
  const double before = *noise.sigma();
  noise.add(std::numeric_limits<double>::quiet_NaN());
  noise.add(std::numeric_limits<double>::infinity());
  noise.add(-1.0);
  EXPECT_EQ(noise.frames(), frames);
  EXPECT_EQ(*noise.sigma(), before);
}

TEST(CentreNoise, GivesNoneBeforeItsFirstFramesAndForgetsOnReset) {
  CentreNoise noise(150, 10);
  for (int k = 0; k < 9; ++k) noise.add(0.01);
  EXPECT_FALSE(noise.sigma());
  noise.add(0.01);
  EXPECT_NEAR(*noise.sigma(), std::sqrt(0.005 / std::log(2.0)), 1e-12);
  noise.reset();
  EXPECT_FALSE(noise.sigma());
  EXPECT_EQ(noise.frames(), 0);
}

TEST(CentreNoise, RejectsAWindowSmallerThanItsFirstFrames) {
  try {
    CentreNoise bad(5, 10);
    FAIL() << "no throw";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(),
                 "CentreNoise: window = 5, min_frames = 10: must be 1 <= min_frames <= window");
  }
}

/// The pose law's measured centre noise after `frames` detections of the board swaying about
/// the home pose, each centre with Gaussian noise `sigma` [px] (seeded).
double measured_noise(double sigma, double floor_px, int frames) {
  Config c = default_config();
  c.servo.noise_px = floor_px;
  const std::unique_ptr<ControlLaw> law = make_control_law(c.servo, c.camera, c.board);
  EXPECT_TRUE(law->arm(perfect_detection(c, home_pose())));
  std::mt19937 rng(42);
  std::normal_distribution<double> n(0.0, 1.0), sway(0.0, 0.003);
  LawResult r;
  for (int k = 0; k < frames; ++k) {
    Vector6d d;
    for (int a = 0; a < 6; ++a) d[a] = sway(rng);
    Detection det = perfect_detection(c, apply_displacement(home_pose(), d));
    for (MarkerObservation& m : det.markers) m.uv += sigma * Eigen::Vector2d(n(rng), n(rng));
    r = law->displacement(det);
    EXPECT_EQ(r.status, LawStatus::ok);
  }
  return r.noise_px;
}

TEST(PoseLawNoise, MeasuresTheCentresNoiseFromTheFitsResiduals) {
  for (const double sigma : {0.03, 0.06, 0.15}) {
    EXPECT_NEAR(measured_noise(sigma, 0.0, 300), sigma, 0.15 * sigma) << sigma;
  }
  // servo.noise_px is a floor: less noise than it reads as it.
  EXPECT_EQ(measured_noise(0.01, 0.05, 300), 0.05);
  // Noiseless centres read as the floor, never as zero.
  EXPECT_EQ(measured_noise(0.0, 0.02, 50), 0.02);
}

}  // namespace
}  // namespace markerservo
