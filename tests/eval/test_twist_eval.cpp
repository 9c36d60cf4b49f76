#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "markerservo/core/error.hpp"
#include "markerservo/eval/twist_eval.hpp"

namespace markerservo {
namespace {

TEST(TwistRegression, RecoversAKnownLinearMap) {
  std::mt19937 rng(42);
  std::normal_distribution<double> g(0, 1);
  std::vector<Vector6d> truth, commanded;
  Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Identity();
  A(2, 0) = 0.5;  // z leaks from x
  for (int k = 0; k < 2000; ++k) {
    Vector6d x;
    for (int j = 0; j < 6; ++j) x[j] = g(rng);
    truth.push_back(x);
    commanded.push_back(A * x);
  }
  const TwistRegression r = regress_twist(commanded, truth);
  EXPECT_EQ(r.samples, 2000);
  // Standardised: y_z = (x_z + 0.5 x_x) has sd sqrt(1.25).
  EXPECT_NEAR(r.beta(2, 0), 0.5 / std::sqrt(1.25), 0.01);
  EXPECT_NEAR(r.beta(2, 2), 1 / std::sqrt(1.25), 0.01);
  EXPECT_NEAR(r.beta(0, 0), 1.0, 1e-9);
  EXPECT_NEAR(r.r_squared[2], 1.0, 1e-9);
  EXPECT_NEAR(r.max_cross(2), 0.5 / std::sqrt(1.25), 0.01);
  EXPECT_LT(r.max_cross(0), 1e-9);
}

TEST(TwistRegression, NoiseLowersRSquaredAndStillAxesStayOut) {
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0, 1);
  std::vector<Vector6d> truth, commanded;
  for (int k = 0; k < 3000; ++k) {
    Vector6d x = Vector6d::Zero();
    x[0] = g(rng);
    truth.push_back(x);  // only x moves
    Vector6d y = Vector6d::Zero();
    y[0] = x[0] + g(rng);  // as much noise as signal
    commanded.push_back(y);
  }
  const TwistRegression r = regress_twist(commanded, truth);
  EXPECT_TRUE(r.moved[0]);
  EXPECT_FALSE(r.moved[1]);
  EXPECT_NEAR(r.r_squared[0], 0.5, 0.05);
  EXPECT_EQ(r.beta(1, 1), 0.0);
  EXPECT_THROW((void)regress_twist(commanded, {}), std::exception);
}

// A sway shifts and turns at once: x and rz, moving alike, cannot be told apart and get no
// figure; y, moving on its own, keeps its own; too little motion or too few frames, none.
TEST(TwistRegression, AxesThatMovedTogetherOrTooLittleAreNotMeasured) {
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0, 1);
  std::vector<Vector6d> truth, commanded;
  for (int k = 0; k < 400; ++k) {
    Vector6d x = Vector6d::Zero();
    x[0] = 0.05 * g(rng);
    x[5] = 2.0 * x[0] + 0.001 * g(rng);  // rz follows x
    x[1] = 0.05 * g(rng);
    x[2] = 0.001 * g(rng);  // z: about 6 mm in all, below the 20 mm
    truth.push_back(x);
    commanded.push_back(x);
  }
  const TwistRegression r = regress_twist(commanded, truth);
  EXPECT_TRUE(r.measurable[1]);
  EXPECT_NEAR(r.beta(1, 1), 1.0, 1e-6);
  EXPECT_FALSE(r.measurable[0] && r.measurable[5]);
  const int left_out = r.measurable[0] ? 5 : 0;
  EXPECT_EQ(r.moved_with[static_cast<std::size_t>(left_out)], 5 - left_out);
  EXPECT_GT(std::abs(r.correlation[left_out]), 0.99);
  EXPECT_FALSE(r.measurable[2]);
  EXPECT_NE(not_measurable_reason(r, 2).find("z moved "), std::string::npos);
  EXPECT_NE(not_measurable_reason(r, left_out).find(" moved together with "), std::string::npos);

  const std::vector<Vector6d> few_c(commanded.begin(), commanded.begin() + 20);
  const std::vector<Vector6d> few_t(truth.begin(), truth.begin() + 20);
  const TwistRegression f = regress_twist(few_c, few_t);
  EXPECT_FALSE(f.any_measurable());
  EXPECT_EQ(twist_summary(f), "cannot be computed: 20 frames with a command, at least 30 needed");
}

}  // namespace
}  // namespace markerservo

namespace markerservo {
namespace {

TEST(StillFrames, OnlyFramesRestingAtTheArmedPoseWithStillNeighbours) {
  // 20 frames at rest (tremor of 1 mm and 0.5 degrees), a move out to 5 cm and back through
  // the armed pose, 20 frames at rest again.
  std::vector<Vector6d> truth;
  for (int k = 0; k < 20; ++k) truth.push_back(Vector6d::Constant(k % 2 ? 0.001 : -0.001 * 8));
  for (Vector6d& d : truth) d.tail<3>().setConstant(0.5 * 3.14159 / 180);
  for (int k = 0; k < 21; ++k) {
    Vector6d d = Vector6d::Zero();
    d[0] = 0.05 * std::sin(3.14159 * k / 10.0);  // passes 0 at k = 10 mid-move
    truth.push_back(d);
  }
  for (int k = 0; k < 20; ++k) truth.push_back(Vector6d::Zero());
  const std::vector<bool> still = still_frames(truth);
  ASSERT_EQ(still.size(), truth.size());
  // -8 mm breaks the linear tolerance of 5 mm on every second frame of the first rest.
  for (int k = 0; k < 20; ++k) EXPECT_FALSE(still[k]) << k;
  EXPECT_FALSE(still[30]);  // the move passes through the armed pose: not at rest
  int rest = 0;
  for (std::size_t k = 41; k < truth.size(); ++k) rest += still[k] ? 1 : 0;
  // Frame 40 ends the move at the armed pose; 41..44 have moving frames within 5 of them.
  EXPECT_EQ(rest, 20 - 4);
  truth[0] = Vector6d::Constant(0.001);
  for (int k = 1; k < 20; ++k) truth[k] = truth[0];
  EXPECT_TRUE(still_frames(truth)[10]);
}

/// A ramp along axis `axis` from frame 20 at `step` per frame to 30 steps, held, and a
/// command that follows it `delay` frames late beyond a dead zone of `zone`, plus an
/// alternating +-noise while it commands.
struct FeelCase {
  std::vector<Vector6d> twist, truth;
  std::vector<double> time;
};
FeelCase feel_case(int axis, double step, double zone, int delay, double noise) {
  FeelCase c;
  const int n = 120;
  for (int k = 0; k < n; ++k) {
    Vector6d d = Vector6d::Zero();
    d[axis] = step * std::clamp(k - 20, 0, 30);
    c.truth.push_back(d);
    c.time.push_back(k / 30.0);
  }
  for (int k = 0; k < n; ++k) {
    Vector6d t = Vector6d::Zero();
    const double late = c.truth[static_cast<std::size_t>(std::max(0, k - delay))][axis];
    if (late > zone) t[axis] = (late - zone) + (k % 2 ? noise : -noise);
    c.twist.push_back(t);
  }
  return c;
}

/// The default dead zones, 10 mm and 0.035 rad.
Vector6d zones() {
  Vector6d z;
  z << 0.01, 0.01, 0.01, 0.035, 0.035, 0.035;
  return z;
}

TEST(Feel, LagThresholdAndJitterOfAKnownCommand) {
  // x: 1 mm a frame, 10 mm zone, two frames late: the first command comes at 13 mm.
  const FeelCase c = feel_case(0, 0.001, 0.010, 2, 0.0);
  const Feel f = measure_feel(c.twist, c.truth, c.time, Vector6d::Ones(), zones());
  EXPECT_NEAR(f.frame_ms, 1000.0 / 30, 1e-9);
  EXPECT_NEAR(f.lag_frames[0], 2.0, 0.3);
  EXPECT_NEAR(f.lag_ms()[0], 2000.0 / 30, 10.0);
  EXPECT_EQ(f.onsets[0], 1);
  EXPECT_NEAR(f.threshold[0], 0.013, 1e-12);
  // 1 mm a frame is 30 mm/s, slow: the command changes as gain x truth does but two frames
  // late, so its change differs from the truth's by 1 mm/s in the two frames after the ramp.
  EXPECT_EQ(f.jitter_frames[0], 86);
  EXPECT_NEAR(f.jitter[0], 0.001 * std::sqrt(2.0 / 86), 1e-9);
  // The axes that did not move have no figures.
  EXPECT_TRUE(std::isnan(f.lag_frames[1]));
  EXPECT_TRUE(std::isnan(f.threshold[4]));
  EXPECT_EQ(f.jitter_frames[5], 0);
}

TEST(Feel, AlternatingNoiseIsJitterOfTwiceItsSize) {
  const FeelCase c = feel_case(4, 0.003, 0.035, 0, 0.0005);
  const Feel f = measure_feel(c.twist, c.truth, c.time, Vector6d::Ones(), zones());
  EXPECT_NEAR(f.jitter[4], 0.001, 1e-9);
  EXPECT_NEAR(f.lag_frames[4], 0.0, 0.3);
}

TEST(Feel, AFlickerAtRestIsNoThreshold) {
  // The board at rest; one frame commands: creep, not an onset.
  FeelCase c = feel_case(0, 0.0, 0.01, 0, 0.0);
  c.twist[60][3] = 0.05;
  c.truth[60][3] = 0.001;
  const Feel f = measure_feel(c.twist, c.truth, c.time, Vector6d::Ones(), zones());
  EXPECT_EQ(f.onsets[3], 0);
  EXPECT_THROW((void)measure_feel(c.twist, c.truth, {}, Vector6d::Ones(), zones()), Error);
}

}  // namespace
}  // namespace markerservo
