#include <gtest/gtest.h>

#include "markerservo/sim/sim_run.hpp"

namespace markerservo {
namespace {

ServoOutput moving(double vz_camera) {
  ServoOutput out;
  out.status = LawStatus::ok;
  out.twist << 0, 0, vz_camera, 0, 0, 0;
  return out;
}

// A camera-z command through the axis map [z, -x, -y, ...] moves the TCP along base x, four
// control periods per frame at 25 frames per second and 100 Hz, from rest under the
// acceleration limit.
TEST(SimRobotChain, MapsLimitsAndMovesTheArm) {
  Config config = default_config();
  config.axes.map = {"z", "-x", "-y", "rz", "-rx", "-ry"};
  const ServoController controller(config, nullptr);
  const Vector6d q_home = SimArm::joints_from_degrees(config.robot.home_deg);
  SimRobotChain chain(config, SimArm(ArmKinematics::rv6s(), q_home));
  const Eigen::Vector3d p0 = chain.arm().tool_pose().translation();
  std::vector<TwistCommand> commands;
  for (int k = 0; k < 25; ++k) {
    const SimRobotFrame f =
        chain.frame(controller, moving(0.05), k * 0.04, (k + 1) * 0.04, &commands);
    EXPECT_EQ(f.commands, 4);
    EXPECT_EQ(f.halted, 0);
    if (k > 0) {
      EXPECT_TRUE(std::isfinite(f.arm.sigma_min));
      EXPECT_NE(f.q_end, f.q_start);
    }
  }
  ASSERT_EQ(commands.size(), 100u);
  EXPECT_NEAR(commands.back().twist[0], 0.05, 1e-12);
  // The ramp: at most linear_accel * period per period.
  EXPECT_LE(commands[0].twist[0], config.limits.linear_accel * 0.01 + 1e-12);
  EXPECT_NEAR(commands[1].twist[0] - commands[0].twist[0], config.limits.linear_accel * 0.01,
              1e-12);
  const Eigen::Vector3d d = chain.arm().tool_pose().translation() - p0;
  // 1 s at 0.05 m/s less the 0.05 s ramp's half and the last period still held.
  EXPECT_GT(d.x(), 0.045);
  EXPECT_LT(d.x(), 0.05);
  EXPECT_LT(d.tail<2>().norm(), 1e-6);
}

TEST(SimRobotChain, ReleasedDeadManHaltsEveryCommand) {
  const Config config = default_config();
  const ServoController controller(config, nullptr);
  SimRobotChain chain(config, SimArm(ArmKinematics::rv6s(), SimArm::rv6s_home()), false);
  for (int k = 0; k < 5; ++k) {
    const SimRobotFrame f = chain.frame(controller, moving(0.05), k * 0.04, (k + 1) * 0.04);
    EXPECT_EQ(f.halted, f.commands);
    EXPECT_EQ(f.q_end, SimArm::rv6s_home());
    EXPECT_FALSE(std::isfinite(f.arm.sigma_min));  // no integration
  }
}

}  // namespace
}  // namespace markerservo
