#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <limits>
#include <numbers>
#include <utility>

#include "markerservo/core/error.hpp"
#include "markerservo/robot/sim_arm.hpp"
#include "markerservo/robot/sim_arm_sink.hpp"
#include "support/units.hpp"

namespace markerservo {
namespace {

using test::kDeg;

Vector6d twist(double vx, double vy, double vz, double wx, double wy, double wz) {
  Vector6d t;
  t << vx, vy, vz, wx, wy, wz;
  return t;
}

SimArm home_arm() { return SimArm(ArmKinematics::rv6s(), SimArm::rv6s_home()); }

Vector6d q_dot_max(const SimArm& arm) {
  Vector6d m;
  for (std::size_t i = 0; i < 6; ++i) {
    m[static_cast<Eigen::Index>(i)] = arm.kinematics().joints()[i].q_dot_max;
  }
  return m;
}

/// Sends `twist` as valid commands every 10 ms from t = 0 to t = seconds (inclusive).
void drive(SimArmSink& sink, const Vector6d& t, double seconds, double t0 = 0) {
  const int n = static_cast<int>(std::lround(seconds / 0.01));
  for (int k = 0; k <= n; ++k) {
    TwistCommand c;
    c.sequence = static_cast<std::uint64_t>(k);
    c.time_s = t0 + k * 0.01;
    c.valid = true;
    c.twist = t;
    sink.send(c);
  }
}

TEST(SimArm, FollowsAConstantLinearTwistWithOrientationUnchanged) {
  for (const Vector6d& v : {twist(0.05, 0, 0, 0, 0, 0), twist(0, -0.05, 0, 0, 0, 0),
                            twist(0, 0, 0.05, 0, 0, 0), twist(-0.03, 0.02, -0.04, 0, 0, 0)}) {
    SimArmSink sink(home_arm(), LimitsSettings{});
    const Eigen::Isometry3d start = sink.tool_pose();
    drive(sink, v, 1.0);
    const Eigen::Isometry3d end = sink.tool_pose();
    EXPECT_LT((end.translation() - start.translation() - v.head<3>()).norm(), 1e-5)
        << v.transpose();
    EXPECT_LT(log_so3(end.linear() * start.linear().transpose()).norm(), 1e-5);
    ASSERT_EQ(sink.pose_log().size(), 101u);
    EXPECT_NEAR(sink.pose_log()[50].time_s, 0.5, 1e-12);
    EXPECT_NEAR(sink.pose_log()[50].p_base_tool.x() - start.translation().x(), 0.5 * v[0], 1e-5);
  }
}

TEST(SimArm, ARotationTwistTurnsTheToolAboutItsCentre) {
  for (const Vector6d& w :
       {twist(0, 0, 0, 0, 0, 0.3), twist(0, 0, 0, 0.3, 0, 0), twist(0, 0, 0, 0, -0.2, 0.1)}) {
    SimArmSink sink(home_arm(), LimitsSettings{});
    const Eigen::Isometry3d start = sink.tool_pose();
    drive(sink, w, 1.0);
    const Eigen::Isometry3d end = sink.tool_pose();
    EXPECT_LT((end.translation() - start.translation()).norm(), 1e-5) << w.transpose();
    // Base-frame angular velocity: R(t) = exp(w t) R(0).
    EXPECT_LT((log_so3(end.linear() * start.linear().transpose()) - w.tail<3>()).norm(), 1e-5);
  }
}

TEST(SimArm, DampsAtTheWristSingularityWithBoundedJointSpeeds) {
  // q5 = 0.5 deg: joints 4 and 6 nearly aligned. The twist along the lost direction (the
  // left singular vector of the smallest singular value) needs |q_dot| = 0.2 / sigma_min
  // from the plain inverse, far beyond the joint speeds.
  SimArm arm(ArmKinematics::rv6s(), twist(0, 0, 45 * kDeg, 0, 0.5 * kDeg, 0));
  const Matrix6d J = arm.kinematics().jacobian(arm.q());
  const Eigen::JacobiSVD<Matrix6d> svd(J, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Vector6d t = 0.2 * svd.matrixU().col(5);
  const Vector6d q_dot_plain = J.inverse() * t;
  ASSERT_GT(q_dot_plain.cwiseAbs().maxCoeff(), 10.0);  // the plain inverse would blow up

  const DampedSolution s = damped_least_squares(J, t, ResolvedRateOptions{});
  EXPECT_GT(s.damping, 0.0);
  EXPECT_LE(s.q_dot.norm(), t.norm() / (2 * s.damping) + 1e-9);
  EXPECT_LT((J * s.q_dot).norm(), t.norm());  // slower than commanded, not faster

  const ArmStep step = arm.step(t, 0.01);
  EXPECT_GT(step.damping, 0.0);
  EXPECT_TRUE(arm.q_dot().allFinite());
  EXPECT_TRUE((arm.q_dot().cwiseAbs().array() <= q_dot_max(arm).array() + 1e-12).all());
  EXPECT_LT((arm.kinematics().jacobian(arm.q()) * arm.q_dot()).norm(), t.norm());
}

TEST(SimArm, ExactAwayFromSingularities) {
  const SimArm arm = home_arm();
  const Matrix6d J = arm.kinematics().jacobian(arm.q());
  const Vector6d t = twist(0.1, -0.05, 0.02, 0.2, 0.1, -0.3);
  const DampedSolution s = damped_least_squares(J, t, ResolvedRateOptions{});
  EXPECT_EQ(s.damping, 0.0);
  EXPECT_LT((J * s.q_dot - t).norm(), 1e-12);
}

TEST(SimArm, SlowsDownWhenPushedToTheFullyStretchedArm) {
  // Outwards along +x at 0.25 m/s for 2 s: the wrist centre reaches the end of its reach
  // (0.28 + sqrt(0.1^2 + 0.315^2) m from the shoulder) after about 1.2 s.
  SimArm arm = home_arm();
  const Vector6d t = twist(0.25, 0, 0, 0, 0, 0);
  const Eigen::Vector3d shoulder(0.085, 0, 0.35);
  const double reach = 0.28 + std::hypot(0.1, 0.315);
  const Vector6d limits = q_dot_max(arm);
  double last_speed = 0;
  bool damped = false;
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector3d before = arm.tool_pose().translation();
    const ArmStep s = arm.step(t, 0.01);
    damped = damped || s.damping > 0;
    ASSERT_TRUE(arm.q().allFinite());
    ASSERT_TRUE((arm.q_dot().cwiseAbs().array() <= limits.array() + 1e-12).all()) << k;
    ASSERT_TRUE(arm.kinematics().within_limits(arm.q()));
    last_speed = (arm.tool_pose().translation() - before).norm() / 0.01;
    ASSERT_LT(last_speed, 0.25 * (1 + 1e-6));
  }
  const Eigen::Vector3d wrist =
      arm.kinematics().T_base_flange(arm.q()).translation() - 0.085 * Eigen::Vector3d(0, 0, -1);
  EXPECT_TRUE(damped);
  EXPECT_GE(arm.q()[2], -std::atan2(0.315, 0.1) - 1e-12);  // the elbow did not pass the stretch
  EXPECT_GT((wrist - shoulder).norm(), 0.97 * reach);
  EXPECT_LT(last_speed, 0.05);  // stalled at the boundary, not blown up
}

TEST(SimArm, StopsAtAJointLimitWithoutPassingIt) {
  // J1 at 168 deg of its 170. The twist turns the arm about the base z axis (q1 at 0.5 rad/s)
  // while lifting the tool 2 cm/s (J2, J3, J5): at the J1 limit the whole arm stops, the
  // other joints too, so the tool never leaves the commanded path.
  Vector6d q0 = SimArm::rv6s_home();
  q0[0] = 168 * kDeg;
  SimArm arm(ArmKinematics::rv6s(), q0);
  const double omega = 0.5;
  auto command = [&](double w) {
    Vector6d t;
    t.head<3>() = w * Eigen::Vector3d::UnitZ().cross(arm.tool_pose().translation()) +
                  Eigen::Vector3d(0, 0, w > 0 ? 0.02 : -0.02);
    t.tail<3>() = w * Eigen::Vector3d::UnitZ();
    return t;
  };
  int reached = -1;
  Vector6d q_at_limit = Vector6d::Zero();
  for (int k = 0; k < 100; ++k) {
    const ArmStep s = arm.step(command(omega), 0.01);
    ASSERT_LE(arm.q()[0], 170 * kDeg);
    ASSERT_TRUE(arm.kinematics().within_limits(arm.q()));
    if (s.at_joint_limit) {
      EXPECT_EQ(s.limiting_joint, 0);
      if (reached < 0) {
        reached = k;
        q_at_limit = arm.q();
      } else {
        EXPECT_EQ(arm.q(), q_at_limit) << k;  // nothing moves any more
        EXPECT_EQ(arm.q_dot(), Vector6d::Zero());
      }
    }
  }
  // 2 deg at 0.5 rad/s: 70 ms.
  EXPECT_GE(reached, 5);
  EXPECT_LE(reached, 8);
  EXPECT_NEAR(arm.q()[0], 170 * kDeg, 1e-9);
  EXPECT_GT((q_at_limit.tail<5>() - q0.tail<5>()).norm(), 1e-3);  // the lift moved J2..J6
  // Away from the limit is followed.
  for (int k = 0; k < 10; ++k) arm.step(command(-omega), 0.01);
  EXPECT_NEAR(arm.q()[0], 170 * kDeg - omega * 0.1, 1e-3);
}

TEST(SimArm, JointSpeedLimitsScaleTheWholeVectorKeepingTheDirection) {
  SimArm arm = home_arm();
  const Vector6d t = twist(10, 0, 5, 0, 0, 20);  // far beyond every joint speed
  const Matrix6d J = arm.kinematics().jacobian(arm.q());
  const ArmStep s = arm.step(t, 1e-5);
  EXPECT_LT(s.scale, 1.0);
  EXPECT_GE(s.limiting_joint, 0);
  const Vector6d achieved = J * arm.q_dot();
  const Vector6d limits = q_dot_max(arm);
  EXPECT_TRUE((arm.q_dot().cwiseAbs().array() <= limits.array() + 1e-12).all());
  EXPECT_NEAR((arm.q_dot().cwiseAbs().array() / limits.array()).maxCoeff(), 1.0, 1e-9);
  EXPECT_LT((achieved.normalized() - t.normalized()).norm(), 1e-4);
}

/// The closed loop's set-up (sim/closed_loop.hpp): the camera's mount turned 90 deg about the
/// tool axis, the TCP on the optical axis 0.86 m in front of the flange (the board centre).
ArmKinematics board_tcp_rv6s() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0, 0, 0.86);
  return ArmKinematics::rv6s(T);
}

/// Moves `arm` to the TCP pose `goal` as the closed loop reaches its starts: steps of 0.1 s
/// commanding the whole remaining error. Returns the smallest and largest q5 met [rad].
std::pair<double, double> move_to(SimArm& arm, const Eigen::Isometry3d& goal) {
  double q5_min = arm.q()[4], q5_max = arm.q()[4];
  for (int k = 0; k < 100; ++k) {
    const Eigen::Isometry3d T = arm.tool_pose();
    Vector6d e;
    e << goal.translation() - T.translation(), log_so3(goal.linear() * T.linear().transpose());
    if (e.norm() < 1e-9) break;
    const ArmStep s = arm.step(e / 0.1, 0.1);
    q5_min = std::min(q5_min, arm.q()[4]);
    q5_max = std::max(q5_max, arm.q()[4]);
    if (s.at_joint_limit) break;
  }
  return {q5_min, q5_max};
}

// Trial 49 of the closed loop (seed 42): from the armed pose (0, 25, 45, 0, -70, 0) deg, a
// board 7.5 cm and 22 deg away puts the flange 0.33 m higher; the pose has two solutions
// within the limits, J5 = -18.7 deg (the armed pose's wrist configuration, which the exact
// straight line reaches with J4 turned to -153 deg as it passes 7 deg from J5 = 0) and
// J5 = +18.7 deg with J4 = 27 deg. The old solver, heavily damped near the singularity,
// stopped following the wrist there and let J5 through 0: the start had the wrist bent the
// other way, and the way back asked for J4 = 180 deg, beyond its 160 deg limit.
TEST(SimArm, ACartesianMoveKeepsTheWristConfiguration) {
  const Vector6d q_armed = SimArm::joints_from_degrees({0, 25, 45, 0, -70, 0});
  const Vector6d q_same = SimArm::joints_from_degrees({-3.6, 4.0, 1.1, -152.8, -18.7, 152.0});
  Vector6d q_flipped = q_same;  // the other wrist: J4 + 180, -J5, J6 - 180 deg
  q_flipped[3] += std::numbers::pi;
  q_flipped[4] = -q_flipped[4];
  q_flipped[5] -= std::numbers::pi;
  const ArmKinematics k = board_tcp_rv6s();
  ASSERT_TRUE(k.within_limits(q_same));
  ASSERT_TRUE(k.within_limits(q_flipped));
  const Eigen::Isometry3d goal = k.T_base_tool(q_same);
  EXPECT_LT((k.T_base_tool(q_flipped).matrix() - goal.matrix()).norm(), 1e-12);

  ResolvedRateOptions old;
  old.damping_max = 0.05;
  old.keep_configuration = false;
  SimArm before(k, q_armed, old);
  const auto [before_min, before_max] = move_to(before, goal);
  EXPECT_GT(before.q()[4], 0.0);  // the wrist flipped on the way
  EXPECT_LT(before_min, -60 * kDeg);

  SimArm arm(k, q_armed);
  const auto [q5_min, q5_max] = move_to(arm, goal);
  EXPECT_LT(q5_max, 0.0);  // J5 never crossed 0
  EXPECT_LT((arm.q() - q_same).cwiseAbs().maxCoeff(), 1e-6) << (arm.q() / kDeg).transpose();
}

// Near the wrist singularity the arm turns J4 and J6 round to follow the twist, within their
// speed limits (the whole motion slowed by one factor, so the tool keeps its direction),
// instead of being dragged through J5 = 0 with the part of the twist it cannot follow.
TEST(SimArm, NearTheWristSingularityJ4TurnsWithinItsSpeedLimit) {
  SimArm arm(ArmKinematics::rv6s(), twist(0, 0, 45 * kDeg, 0, -2 * kDeg, 0));
  const Matrix6d J = arm.kinematics().jacobian(arm.q());
  const Eigen::JacobiSVD<Matrix6d> svd(J, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Vector6d t = 0.2 * svd.matrixU().col(5);  // the direction the wrist nearly lost
  const Vector6d limits = q_dot_max(arm);
  const Eigen::Isometry3d start = arm.tool_pose();
  for (int k = 0; k < 10; ++k) {
    const Vector6d q0 = arm.q();
    const ArmStep s = arm.step(t, 0.01);
    ASSERT_TRUE((arm.q_dot().cwiseAbs().array() <= limits.array() + 1e-12).all()) << k;
    ASSERT_LE(std::abs(arm.q()[3] - q0[3]), limits[3] * 0.01 + 1e-12) << k;  // J4 bounded
    ASSERT_LT(arm.q()[4], 0.0) << k;                                         // wrist kept
    EXPECT_LT(s.scale, 1.0);  // slowed by a joint's speed limit
  }
  // Moved along the commanded twist, slower.
  Vector6d moved;
  moved << arm.tool_pose().translation() - start.translation(),
      log_so3(arm.tool_pose().linear() * start.linear().transpose());
  EXPECT_GT(moved.normalized().dot(t.normalized()), 0.99);
  EXPECT_GT(moved.norm(), 0.05 * t.norm() * 0.1);
}

// A twist that turns J5 itself through 0 stops the arm on the singularity, as at a position
// limit; turning back is followed. Without keep_configuration J5 goes through.
TEST(SimArm, StopsAtTheWristSingularityInsteadOfFlippingTheWrist) {
  const Vector6d q0 = twist(0, 0, 45 * kDeg, 0, -1 * kDeg, 0);
  SimArm arm(ArmKinematics::rv6s(), q0);
  const Matrix6d J = arm.kinematics().jacobian(q0);
  const Vector6d t = 0.5 * J.col(4);  // the tool's twist of J5 alone at 0.5 rad/s
  bool stopped = false;
  for (int k = 0; k < 20; ++k) {
    const ArmStep s = arm.step(t, 0.01);
    ASSERT_LE(arm.q()[4], 0.0) << k;
    if (s.at_joint_limit) {
      stopped = true;
      EXPECT_EQ(s.limiting_joint, 4);
    }
  }
  EXPECT_TRUE(stopped);
  EXPECT_NEAR(arm.q()[4], 0.0, 1e-12);
  for (int k = 0; k < 10; ++k) arm.step(-t, 0.01);
  EXPECT_LT(arm.q()[4], -2 * kDeg);

  ResolvedRateOptions unkept;
  unkept.keep_configuration = false;
  SimArm flips(ArmKinematics::rv6s(), q0, unkept);
  for (int k = 0; k < 20; ++k) flips.step(t, 0.01);
  EXPECT_GT(flips.q()[4], 2 * kDeg);
}

TEST(SimArmSink, HaltsOnInvalidCommandsAndHoldsACommandAtMostMaxHold) {
  SimArmSink sink(home_arm(), LimitsSettings{}, 0.1);
  const double x0 = sink.tool_pose().translation().x();
  TwistCommand c;
  c.valid = true;
  c.twist = twist(0.05, 0, 0, 0, 0, 0);
  c.time_s = 0;
  sink.send(c);
  c.valid = false;
  c.twist.setZero();
  c.time_s = 0.1;
  sink.send(c);  // the first command held for 0.1 s: 5 mm
  EXPECT_NEAR(sink.tool_pose().translation().x() - x0, 0.005, 1e-6);
  c.time_s = 0.5;
  sink.send(c);
  EXPECT_NEAR(sink.tool_pose().translation().x() - x0, 0.005, 1e-6);
  // A "valid" command with NaN is taken as a halt, never integrated.
  c.valid = true;
  c.twist[1] = std::numeric_limits<double>::quiet_NaN();
  c.time_s = 0.6;
  sink.send(c);
  c.twist = twist(0.05, 0, 0, 0, 0, 0);
  c.time_s = 0.7;
  sink.send(c);
  EXPECT_NEAR(sink.tool_pose().translation().x() - x0, 0.005, 1e-6);
  EXPECT_FALSE(sink.pose_log()[3].valid);
  // A sender that goes silent for 5 s moves the arm for max_hold_s only.
  c.time_s = 5.7;
  sink.send(c);
  EXPECT_NEAR(sink.tool_pose().translation().x() - x0, 0.010, 1e-6);
  // After stop() nothing moves.
  sink.stop();
  sink.stop();
  c.time_s = 5.8;
  sink.send(c);
  EXPECT_NEAR(sink.tool_pose().translation().x() - x0, 0.010, 1e-6);
  EXPECT_EQ(sink.commands(), 6u);
  EXPECT_EQ(sink.name(), "sim");
}

// A sender that asks for four times the limits gets the limits, in the commands' own time.
TEST(SimArmSink, CutsEveryTwistToTheLimits) {
  const LimitsSettings limits;  // 0.25 m/s, 0.5 rad/s
  SimArmSink sink(home_arm(), limits);
  const Eigen::Isometry3d start = sink.tool_pose();
  drive(sink, twist(0.6, 0.8, 0, 0, 0, 2.0), 0.2);
  const Eigen::Isometry3d end = sink.tool_pose();
  const Eigen::Vector3d d = end.translation() - start.translation();
  EXPECT_NEAR(d.norm(), limits.linear_speed * 0.2, 2e-4);
  EXPECT_GT(d.normalized().dot(Eigen::Vector3d(0.6, 0.8, 0)), 0.999);  // direction kept
  EXPECT_NEAR(log_so3(end.linear() * start.linear().transpose()).norm(), limits.angular_speed * 0.2,
              2e-3);
  const std::vector<ToolPoseSample> log = sink.pose_log();
  for (std::size_t k = 1; k < log.size(); ++k) {
    const double dt = log[k].time_s - log[k - 1].time_s;
    EXPECT_LE((log[k].p_base_tool - log[k - 1].p_base_tool).norm(), limits.linear_speed * dt + 1e-9)
        << k;
  }
  LimitsSettings bad;
  bad.angular_speed = std::numeric_limits<double>::infinity();
  try {
    SimArmSink s(home_arm(), bad);
    FAIL() << "no Error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "limits.angular_speed = inf: must be a finite number > 0");
  }
}

// 10 000 commands into a log of at most 64: the whole span is kept (first and last command,
// evenly spaced between), the memory is bounded, and the travelled length counts every step.
TEST(SimArmSink, PoseLogIsBoundedAndKeepsTheWholeRun) {
  SimArmSink sink(home_arm(), LimitsSettings{}, 0.1, 64);
  const Eigen::Vector3d start = sink.tool_pose().translation();
  drive(sink, twist(0.001, 0, 0, 0, 0, 0), 99.99);  // 10 000 commands, 0.1 m
  const std::vector<ToolPoseSample> log = sink.pose_log();
  EXPECT_EQ(sink.commands(), 10000u);
  EXPECT_LE(log.size(), 65u);  // 64 and the last command
  EXPECT_GE(log.size(), 32u);
  EXPECT_NEAR(log.front().time_s, 0.0, 1e-12);
  EXPECT_NEAR(log.back().time_s, 99.99, 1e-9);
  EXPECT_LT((log.back().p_base_tool - sink.tool_pose().translation()).norm(), 1e-12);
  const double spacing = log[1].time_s - log[0].time_s;
  for (std::size_t k = 1; k + 1 < log.size(); ++k) {
    EXPECT_NEAR(log[k].time_s - log[k - 1].time_s, spacing, 1e-9) << k;
  }
  EXPECT_NEAR(sink.travelled_m(), (sink.tool_pose().translation() - start).norm(), 1e-6);
  EXPECT_NEAR(sink.travelled_m(), 0.001 * 99.99, 1e-5);
  try {
    SimArmSink s(home_arm(), LimitsSettings{}, 0.1, 1);
    FAIL() << "no Error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "max_log_samples = 1: must be >= 2");
  }
}

TEST(SimArmSink, CameraPoseIsTheFlangeTimesTheMountTransform) {
  Eigen::Isometry3d T_flange_camera = Eigen::Isometry3d::Identity();
  T_flange_camera.translation() = Eigen::Vector3d(0.05, 0, 0.02);
  T_flange_camera.linear() = exp_so3(Eigen::Vector3d(0, 0, std::numbers::pi / 2));
  SimArmSink sink(SimArm(ArmKinematics::rv6s(), SimArm::rv6s_home(), {}, T_flange_camera),
                  LimitsSettings{});
  const SimArm arm = sink.arm();
  EXPECT_TRUE(sink.camera_pose().isApprox(arm.kinematics().T_base_flange(arm.q()) * T_flange_camera,
                                          1e-12));
  EXPECT_EQ(sink.q(), SimArm::rv6s_home());
}

TEST(SimArm, RejectsPosesOutsideTheLimitsAndBadSteps) {
  Vector6d q = SimArm::rv6s_home();
  q[4] = 130 * kDeg;
  try {
    SimArm arm(ArmKinematics::rv6s(), q);
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(),
                 "q = [0, 0, 45, 0, 130, 0] deg: must be finite and within the joint limits");
  }
  SimArm arm = home_arm();
  EXPECT_THROW(arm.step(Vector6d::Zero(), -1), Error);
  EXPECT_THROW(arm.step(Vector6d::Constant(std::numeric_limits<double>::infinity()), 0.01), Error);
}

}  // namespace
}  // namespace markerservo
