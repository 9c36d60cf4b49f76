#include <gtest/gtest.h>

#include <limits>

#include "board_view.hpp"
#include "markerservo/servo_controller.hpp"
#include "markerservo/synth/lighting.hpp"
#include "markerservo/synth/renderer.hpp"
#include "markerservo/synth/scenario.hpp"

namespace markerservo {
namespace {

using testing::home_pose;
using testing::perfect_detection;

Config quiet_config() {
  Config c = default_config();
  c.servo.dead_zone_linear = 0;
  c.servo.dead_zone_angular = 0;
  return c;
}

TEST(ServoController, ArmsOnTheWholeBoardAndCommandsFromIt) {
  ServoController controller(quiet_config());
  EXPECT_FALSE(controller.armed());
  Detection three = perfect_detection(quiet_config(), home_pose());
  three.markers[2].status = MarkerStatus::missing;
  EXPECT_FALSE(controller.arm(three));
  EXPECT_FALSE(controller.armed_detection().has_value());

  EXPECT_EQ(controller.update(perfect_detection(quiet_config(), home_pose())).status,
            LawStatus::not_armed);
  ASSERT_TRUE(controller.arm());  // on the last detection
  ASSERT_TRUE(controller.armed_detection().has_value());

  Vector6d d = Vector6d::Zero();
  d[1] = 0.03;
  const ServoOutput out =
      controller.update(perfect_detection(quiet_config(), apply_displacement(home_pose(), d)));
  ASSERT_TRUE(out.valid());
  EXPECT_NEAR(out.twist[1], 0.03, 0.002);  // gain 1/s
  EXPECT_TRUE(controller.do_set_target());

  EXPECT_EQ(controller.update(three).status, LawStatus::ok);  // three measured suffice
  Detection none;
  const ServoOutput lost = controller.update(none);
  EXPECT_EQ(lost.status, LawStatus::too_few_markers);
  EXPECT_EQ(lost.twist, Vector6d::Zero());
  EXPECT_FALSE(controller.do_set_target());
}

TEST(ServoController, NonFiniteDetectionsNeverGiveACommand) {
  ServoController controller(quiet_config());
  ASSERT_TRUE(controller.arm(perfect_detection(quiet_config(), home_pose())));
  Detection bad = perfect_detection(quiet_config(), home_pose());
  bad.markers[0].uv.x() = std::numeric_limits<double>::quiet_NaN();
  bad.markers[1].uv.y() = std::numeric_limits<double>::infinity();
  bad.markers[2].size_px = std::numeric_limits<double>::infinity();  // pose ignores sizes
  const ServoOutput out = controller.update(bad);
  EXPECT_EQ(out.status, LawStatus::too_few_markers);  // a non-finite marker is not measured
  EXPECT_FALSE(out.valid());
  EXPECT_TRUE(out.twist.allFinite());
  EXPECT_EQ(out.twist, Vector6d::Zero());
}

// The thesis's target mode on rendered frames: the board moved right of its armed pose
// moves the target along the robot axis the map assigns to camera x.
TEST(ServoController, NewPositionMovesTheTargetOnRenderedFrames) {
  Config config = quiet_config();
  config.axes.map = {"-x", "z", "y", "-rx", "rz", "ry"};
  const SceneRenderer renderer(config.camera, config.board, lighting_preset("clean"),
                               RenderOptions{}, 7);
  SceneState scene;
  scene.T_camera_board = home_pose();
  const cv::Mat armed = renderer.render({scene}, 0);
  Vector6d d = Vector6d::Zero();
  d[0] = 0.04;
  scene.T_camera_board = apply_displacement(home_pose(), d);
  const cv::Mat moved = renderer.render({scene}, 1);

  ServoController controller(config);
  const Eigen::Isometry3d start = Eigen::Isometry3d::Identity();
  EXPECT_TRUE(controller.new_position(armed, start, 0.01).isApprox(start));
  EXPECT_FALSE(controller.do_set_target());  // not armed yet
  controller.update(armed);
  ASSERT_TRUE(controller.arm());
  const Eigen::Isometry3d target = controller.new_position(moved, start, 0.01);
  ASSERT_TRUE(controller.do_set_target());
  // 0.04 m at 1/s for 10 ms: 0.4 mm along robot -x.
  EXPECT_NEAR(target.translation().x(), -0.0004, 0.00005);
  EXPECT_NEAR(target.translation().y(), 0.0, 0.00003);
  EXPECT_NEAR(target.translation().z(), 0.0, 0.00003);
  EXPECT_LT(Eigen::AngleAxisd(target.linear()).angle(), 0.0005);

  // A blank frame: no target change.
  const cv::Mat blank(config.camera.height, config.camera.width, CV_8UC3, cv::Scalar(90, 90, 90));
  EXPECT_TRUE(controller.new_position(blank, target, 0.01).isApprox(target));
  EXPECT_FALSE(controller.do_set_target());
}

}  // namespace
}  // namespace markerservo
