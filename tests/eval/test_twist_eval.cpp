#include <gtest/gtest.h>

#include <random>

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
