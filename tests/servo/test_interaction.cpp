#include <gtest/gtest.h>

#include <random>

#include "markerservo/config/config.hpp"
#include "markerservo/features/point_features.hpp"
#include "markerservo/servo/interaction.hpp"

namespace markerservo {
namespace {

Eigen::Vector2d project(const Eigen::Vector3d& P) { return {P.x() / P.z(), P.y() / P.z()}; }

// A point fixed in the world, seen by a camera moving with v_c = (v, w) in its own frame:
// in the camera frame it moves as P_dot = -v - w x P (eq. 4.8).
TEST(Interaction, MatchesFiniteDifferencesOfAMovedPoint) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> xy(-0.4, 0.4), z(0.3, 3.0), vel(-1.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Vector3d P(xy(rng), xy(rng), z(rng));
    const Eigen::Vector2d s = project(P);
    const Eigen::Matrix<double, 2, 6> L = point_interaction(s, P.z());
    for (int axis = 0; axis < 6; ++axis) {
      Vector6d v = Vector6d::Zero();
      v[axis] = vel(rng);
      const double h = 1e-6;
      const auto moved = [&](double dt) {
        const Eigen::Vector3d w = v.tail<3>() * dt;
        // The exact motion over dt: rotate by -w, translate by -v dt.
        return project(exp_so3(-w) * P - v.head<3>() * dt);
      };
      const Eigen::Vector2d numeric = (moved(h) - moved(-h)) / (2 * h);
      const Eigen::Vector2d analytic = L * v;
      EXPECT_NEAR((numeric - analytic).norm(), 0.0, 1e-6 * (1 + analytic.norm()))
          << "axis " << axis << " trial " << trial;
    }
  }
}

TEST(Interaction, StacksRowsPerPointAndTheError) {
  PointFeatures cur, des;
  for (int i = 0; i < 4; ++i) {
    cur.valid[i] = des.valid[i] = true;
    cur.s[i] = Eigen::Vector2d(0.1 * i, -0.05 * i);
    des.s[i] = Eigen::Vector2d(0.1 * i + 0.01, -0.05 * i);
    cur.Z[i] = 1.0 + 0.1 * i;
    des.Z[i] = 0.8;
  }
  const int ids[3] = {3, 0, 2};
  Eigen::MatrixXd L;
  Eigen::VectorXd e;
  stack_interaction(cur, des, ids, 3, InteractionAt::mean, L, e);
  ASSERT_EQ(L.rows(), 6);
  EXPECT_TRUE(L.middleRows<2>(0).isApprox(
      0.5 * (point_interaction(cur.s[3], cur.Z[3]) + point_interaction(des.s[3], des.Z[3]))));
  EXPECT_NEAR(e[2], -0.01, 1e-15);  // marker 0, x
  stack_interaction(cur, des, ids, 3, InteractionAt::desired, L, e);
  EXPECT_TRUE(L.middleRows<2>(4).isApprox(point_interaction(des.s[2], 0.8)));
  stack_interaction(cur, des, ids, 3, InteractionAt::current, L, e);
  EXPECT_TRUE(L.middleRows<2>(2).isApprox(point_interaction(cur.s[0], 1.0)));
}

TEST(Interaction, TwistAboutAPointKeepsTheRotation) {
  Vector6d t;
  t << 0, 0, 0, 0, 0.5, 0;
  const Vector6d c = twist_about(t, Eigen::Vector3d(0, 0, 2));
  // w = +y, centre +z: w x c = (0.5 * 2, 0, 0).
  EXPECT_NEAR(c[0], 1.0, 1e-15);
  EXPECT_NEAR(c[4], 0.5, 1e-15);
}

TEST(Features, DepthFromSizeAndCentreWeights) {
  const Config config = default_config();
  const double f = std::sqrt(config.camera.fx * config.camera.fy);
  EXPECT_NEAR(depth_from_size(f * 0.04 / 1.2, config.camera, config.board), 1.2, 1e-12);
  EXPECT_EQ(depth_from_size(0, config.camera, config.board), 0.0);
  EXPECT_EQ(depth_from_size(-3, config.camera, config.board), 0.0);

  std::array<double, 4> w{};
  ASSERT_TRUE(board_centre_weights(config.board, {true, true, true, true}, w));
  for (double wi : w) EXPECT_NEAR(wi, 0.25, 1e-12);  // symmetric layout: the mean
  ASSERT_TRUE(board_centre_weights(config.board, {true, true, false, true}, w));
  EXPECT_NEAR(w[1] + w[3], 1.0, 1e-12);  // B and D span the centre; A carries nothing
  EXPECT_NEAR(w[0], 0.0, 1e-12);
  EXPECT_FALSE(board_centre_weights(config.board, {true, true, false, false}, w));
}

}  // namespace
}  // namespace markerservo
