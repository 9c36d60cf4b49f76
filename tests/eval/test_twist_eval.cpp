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

}  // namespace
}  // namespace markerservo
