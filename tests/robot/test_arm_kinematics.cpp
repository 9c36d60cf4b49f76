#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "markerservo/core/error.hpp"
#include "markerservo/kinematics/arm_kinematics.hpp"
#include "markerservo/robot/sim_arm.hpp"
#include "support/units.hpp"

namespace markerservo {
namespace {

using test::kDeg;

Vector6d deg(double a, double b, double c, double d, double e, double f) {
  Vector6d q;
  q << a, b, c, d, e, f;
  return q * kDeg;
}

Eigen::Isometry3d some_tool() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(0.01, -0.02, 0.12);
  T.linear() = exp_so3(Eigen::Vector3d(0.1, 0.2, -0.3));
  return T;
}

TEST(ArmKinematics, Rv6sAtZeroIsTheLShapeOfItsDhTable) {
  // q = 0: upper arm upright (d1 + a2 + a3 = 0.73 m high), forearm and flange forward
  // (a1 + d4 + d6 = 0.485 m), the flange's z along base +x.
  const ArmKinematics arm = ArmKinematics::rv6s();
  const Eigen::Isometry3d T = arm.T_base_flange(Vector6d::Zero());
  EXPECT_LT((T.translation() - Eigen::Vector3d(0.485, 0, 0.73)).norm(), 1e-12);
  EXPECT_LT((T.linear().col(2) - Eigen::Vector3d(1, 0, 0)).norm(), 1e-12);
  EXPECT_LT((T.linear().col(0) - Eigen::Vector3d(0, 0, 1)).norm(), 1e-12);
}

TEST(ArmKinematics, Rv6sHomePointsTheToolDownInFrontOfTheBase) {
  const ArmKinematics arm = ArmKinematics::rv6s();
  const Eigen::Isometry3d T = arm.T_base_tool(SimArm::rv6s_home());
  // Shoulder (0.085, 0, 0.63); 0.1 m of a3 and 0.315 m of d4 at 45 deg; 0.085 m straight down.
  const double r = std::sqrt(0.5);
  const Eigen::Vector3d p(0.085 + 0.1 * r + 0.315 * r, 0, 0.63 + 0.1 * r - 0.315 * r - 0.085);
  EXPECT_LT((T.translation() - p).norm(), 1e-12);
  EXPECT_NEAR(p.x(), 0.379, 1e-3);
  EXPECT_NEAR(p.z(), 0.393, 1e-3);
  EXPECT_LT((T.linear().col(2) - Eigen::Vector3d(0, 0, -1)).norm(), 1e-12);
  EXPECT_TRUE(arm.within_limits(SimArm::rv6s_home()));
}

TEST(ArmKinematics, ToolTransformFollowsTheFlange) {
  const ArmKinematics bare = ArmKinematics::rv6s();
  const ArmKinematics tooled = ArmKinematics::rv6s(some_tool());
  const Vector6d q = deg(10, 20, 30, 40, 50, 60);
  EXPECT_TRUE((tooled.T_base_tool(q).matrix() - (bare.T_base_flange(q) * some_tool()).matrix())
                  .isZero(1e-12));
}

TEST(ArmKinematics, JacobianMatchesFiniteDifferencesOverSeededRandomPoses) {
  const ArmKinematics arm = ArmKinematics::rv6s(some_tool());
  std::mt19937_64 rng{42};
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double h = 1e-6;
  for (int n = 0; n < 200; ++n) {
    Vector6d q;
    for (std::size_t i = 0; i < 6; ++i) {
      const DhJoint& j = arm.joints()[i];
      q[static_cast<Eigen::Index>(i)] = j.q_min + (j.q_max - j.q_min) * u(rng);
    }
    const Matrix6d J = arm.jacobian(q);
    Matrix6d J_fd;
    for (Eigen::Index c = 0; c < 6; ++c) {
      Vector6d dq = Vector6d::Zero();
      dq[c] = h;
      const Eigen::Isometry3d Tp = arm.T_base_tool(q + dq);
      const Eigen::Isometry3d Tm = arm.T_base_tool(q - dq);
      J_fd.block<3, 1>(0, c) = (Tp.translation() - Tm.translation()) / (2 * h);
      // Angular velocity in the base frame: R_dot R^T.
      J_fd.block<3, 1>(3, c) = log_so3(Tp.linear() * Tm.linear().transpose()) / (2 * h);
    }
    EXPECT_LT((J - J_fd).cwiseAbs().maxCoeff(), 1e-7) << q.transpose();
  }
}

// The reach bound holds for every pose the arm takes, with or without a tool, and is tight:
// random joint angles come within 2 % of it; a point 1 cm beyond it is refused, as are
// non-finite points.
TEST(ArmKinematics, ReachBoundsEveryPoseAndIsTight) {
  EXPECT_NEAR(ArmKinematics::rv6s().reach(), 0.280 + std::hypot(0.100, 0.315) + 0.085, 1e-12);
  EXPECT_NEAR(ArmKinematics::rv6s().shoulder_height(), 0.350, 1e-12);
  EXPECT_NEAR(ArmKinematics::rv6s().shoulder_radius(), 0.085, 1e-12);
  for (const ArmKinematics& arm : {ArmKinematics::rv6s(), ArmKinematics::rv6s(some_tool())}) {
    std::mt19937_64 rng{42};
    std::uniform_real_distribution<double> u(0.0, 1.0);
    double farthest = 0;
    for (int n = 0; n < 20000; ++n) {
      Vector6d q;
      for (std::size_t i = 0; i < 6; ++i) {
        const DhJoint& j = arm.joints()[i];
        q[static_cast<Eigen::Index>(i)] = j.q_min + (j.q_max - j.q_min) * u(rng);
      }
      const Eigen::Vector3d p = arm.T_base_tool(q).translation();
      ASSERT_TRUE(arm.within_reach(p)) << q.transpose();
      const double rho = std::hypot(p.x(), p.y());
      farthest = std::max(farthest,
                          std::hypot(rho - arm.shoulder_radius(), p.z() - arm.shoulder_height()));
    }
    EXPECT_LE(farthest, arm.reach());
    EXPECT_GT(farthest, 0.98 * arm.reach());
    // Straight out from the shoulder in x, 1 cm beyond the bound; and up.
    const double r = arm.reach();
    EXPECT_FALSE(arm.within_reach({arm.shoulder_radius() + r + 0.01, 0, arm.shoulder_height()}));
    EXPECT_TRUE(arm.within_reach({arm.shoulder_radius() + r - 0.01, 0, arm.shoulder_height()}));
    EXPECT_FALSE(arm.within_reach({0, arm.shoulder_radius(), arm.shoulder_height() + r + 0.01}));
    EXPECT_TRUE(arm.within_reach({0, 0, arm.shoulder_height() + r + 0.01}, 0.02));  // margin
  }
  const ArmKinematics arm = ArmKinematics::rv6s();
  EXPECT_FALSE(arm.within_reach({std::numeric_limits<double>::quiet_NaN(), 0, 0.5}));
  EXPECT_FALSE(arm.within_reach({std::numeric_limits<double>::infinity(), 0, 0.5}));
}

TEST(ArmKinematics, WristSingularityMakesJacobianRankDeficient) {
  const ArmKinematics arm = ArmKinematics::rv6s();
  const Eigen::JacobiSVD<Matrix6d> at(arm.jacobian(deg(0, 0, 45, 0, 0, 0)));
  EXPECT_LT(at.singularValues()[5], 1e-12);
  const Eigen::JacobiSVD<Matrix6d> home(arm.jacobian(SimArm::rv6s_home()));
  EXPECT_GT(home.singularValues()[5], 0.1);  // the home pose is far from singularities
}

TEST(ArmKinematics, RejectsBadLimits) {
  auto joints = ArmKinematics::rv6s().joints();
  joints[2].q_min = 1;
  joints[2].q_max = -1;
  try {
    static_cast<void>(ArmKinematics(joints));
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "joint 3 limits = [1, -1]: q_min must be below q_max");
  }
  joints = ArmKinematics::rv6s().joints();
  joints[5].q_dot_max = 0;
  try {
    static_cast<void>(ArmKinematics(joints));
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "joint 6 q_dot_max = 0: must be a finite number > 0");
  }
}

}  // namespace
}  // namespace markerservo
