#include <gtest/gtest.h>

#include <random>

#include "markerservo/core/pose.hpp"

namespace markerservo {
namespace {

Eigen::Isometry3d pose(const Eigen::Vector3d& t, const Eigen::Vector3d& w) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = exp_so3(w);
  T.translation() = t;
  return T;
}

TEST(Pose, LogInvertsExpOverSeededRandomRotations) {
  std::mt19937_64 rng{42};
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 1000; ++i) {
    const Eigen::Vector3d w =
        Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized() * 3.0 * std::abs(u(rng));
    EXPECT_LT((log_so3(exp_so3(w)) - w).norm(), 1e-9) << w.transpose();
  }
}

TEST(Pose, DisplacementFollowsTheTwistConvention) {
  const Eigen::Isometry3d armed = pose({0.02, -0.01, 0.8}, {0.1, -0.2, 0.05});
  // Moving the board right (camera +x) gives +dx only.
  Eigen::Isometry3d right = armed;
  right.translation().x() += 0.05;
  Vector6d d = board_displacement(armed, right);
  EXPECT_NEAR(d[0], 0.05, 1e-12);
  EXPECT_NEAR(d.tail<5>().norm(), 0.0, 1e-12);
  // Away from the camera gives +dz.
  Eigen::Isometry3d away = armed;
  away.translation().z() += 0.1;
  d = board_displacement(armed, away);
  EXPECT_NEAR(d[2], 0.1, 1e-12);
  // Turning the board about its own centre changes the rotation only.
  Eigen::Isometry3d turned = armed;
  turned.linear() = exp_so3({0, 0, 0.3}) * armed.linear();
  d = board_displacement(armed, turned);
  EXPECT_NEAR(d.head<3>().norm(), 0.0, 1e-12);
  EXPECT_NEAR(d[5], 0.3, 1e-12);
}

TEST(Pose, ApplyDisplacementInvertsBoardDisplacement) {
  std::mt19937_64 rng{7};
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Isometry3d armed = pose({u(rng), u(rng), 1 + u(rng)}, {u(rng), u(rng), u(rng)});
    Vector6d d;
    for (int k = 0; k < 6; ++k) d[k] = u(rng);
    EXPECT_LT((board_displacement(armed, apply_displacement(armed, d)) - d).norm(), 1e-9);
  }
}

}  // namespace
}  // namespace markerservo
