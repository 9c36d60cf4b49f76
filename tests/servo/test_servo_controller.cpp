#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <thread>

#include "board_view.hpp"
#include "markerservo/core/enum_names.hpp"
#include "markerservo/core/error.hpp"
#include "markerservo/servo_controller.hpp"
#include "markerservo/synth/lighting.hpp"
#include "markerservo/synth/renderer.hpp"
#include "markerservo/synth/scenario.hpp"
#include "markerservo/synth/synth_source.hpp"

namespace markerservo {
namespace {

using testing::home_pose;
using testing::perfect_detection;

Config quiet_config() {
  Config c = default_config();
  c.servo.dead_zone_linear = 0;
  c.servo.dead_zone_angular = 0;
  c.servo.arm_frames = 1;  // ideal detections: the arming frame alone
  c.servo.start_sigmas = c.servo.stop_sigmas = 0;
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
  // The dead-man starts released: the board is seen, the target holds.
  EXPECT_TRUE(controller.new_position(moved, start, 0.01).isApprox(start));
  EXPECT_FALSE(controller.do_set_target());
  EXPECT_EQ(controller.target_halt_reason(), HaltReason::disabled);
  controller.set_enabled(true);
  // 0.04 m at 1/s, 0.04 m/s after the 40 ms ramp: called every ~10 ms on the steady clock
  // (a loaded machine may take longer, which the 10 ms period then caps).
  Eigen::Isometry3d target = start;
  for (int k = 0; k < 15; ++k) {
    const Eigen::Isometry3d next = controller.new_position(moved, target, 0.01);
    ASSERT_TRUE(controller.do_set_target()) << k;
    const Eigen::Vector3d step = next.translation() - target.translation();
    EXPECT_LE(step.norm(), 0.04 * 0.01 + 1e-5) << k;  // never more than 10 ms of the twist
    EXPECT_LE(step.x(), 1e-9);                        // along robot -x
    target = next;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_LT(target.translation().x(), -0.001);
  EXPECT_LT(std::hypot(target.translation().y(), target.translation().z()),
            0.05 * -target.translation().x());
  EXPECT_LT(Eigen::AngleAxisd(target.linear()).angle(), 0.005);

  // A blank frame: no target change.
  const cv::Mat blank(config.camera.height, config.camera.width, CV_8UC3, cv::Scalar(90, 90, 90));
  EXPECT_TRUE(controller.new_position(blank, target, 0.01).isApprox(target));
  EXPECT_FALSE(controller.do_set_target());
  EXPECT_EQ(controller.target_halt_reason(), HaltReason::not_seen);
}

Config fast(double gain) {
  Config c = quiet_config();
  c.servo.gain_linear = c.servo.gain_angular = gain;
  return c;
}

/// A controller armed at the home pose, enabled, seeing the board displaced by `d`.
struct TargetMode {
  explicit TargetMode(const Vector6d& d, double gain = 1.0) : controller(fast(gain)) {
    EXPECT_TRUE(controller.arm(perfect_detection(quiet_config(), home_pose())));
    controller.set_enabled(true);
    seen = perfect_detection(quiet_config(), apply_displacement(home_pose(), d));
  }
  ServoController controller;
  Detection seen;
};

Vector6d displacement(double x, double wz = 0) {
  Vector6d d = Vector6d::Zero();
  d[0] = x;
  d[5] = wz;
  return d;
}

TEST(ServoController, NewPositionRejectsAPeriodThatIsNotFiniteAndPositive) {
  TargetMode m(displacement(0.05));
  const Eigen::Isometry3d start = Eigen::Isometry3d::Identity();
  const auto error_of = [&](double period_s) {
    try {
      (void)m.controller.new_position(m.seen, start, period_s, 0.0, 0.0);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no Error");
  };
  EXPECT_EQ(error_of(std::numeric_limits<double>::infinity()),
            "period_s = inf: must be a finite number > 0");
  EXPECT_EQ(error_of(std::numeric_limits<double>::quiet_NaN()),
            "period_s = nan: must be a finite number > 0");
  EXPECT_EQ(error_of(0.0), "period_s = 0: must be a finite number > 0");
  EXPECT_EQ(error_of(-0.01), "period_s = -0.01: must be a finite number > 0");
  EXPECT_EQ(error_of(0.01), "no Error");
}

// A caller that calls every 10 ms but claims a period of a second (or infinitely fast):
// the target still moves at most the limits times the time that really passed, and starts
// under the acceleration limit.
TEST(ServoController, NewPositionHoldsTheLimitsInTheCallersRealTime) {
  const LimitsSettings limits;                   // 0.25 m/s, 0.5 rad/s, 1 m/s^2, 2 rad/s^2
  TargetMode m(displacement(0.06, 0.08), 10.0);  // at gain 10/s: 0.6 m/s, 0.8 rad/s wanted
  Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
  const double dt = 0.01;
  double last_v = 0, last_w = 0, peak_v = 0;
  for (int k = 0; k <= 100; ++k) {
    const double t = k * dt;
    const Eigen::Isometry3d next = m.controller.new_position(m.seen, target, 1.0, t, t);
    ASSERT_TRUE(m.controller.do_set_target()) << k;
    const double v = (next.translation() - target.translation()).norm() / dt;
    const double w = Eigen::AngleAxisd(next.linear() * target.linear().transpose()).angle() / dt;
    EXPECT_LE(v, limits.linear_speed + 1e-9) << k;
    EXPECT_LE(w, limits.angular_speed + 1e-9) << k;
    EXPECT_LE(v - last_v, limits.linear_accel * dt + 1e-9) << k;
    EXPECT_LE(w - last_w, limits.angular_accel * dt + 1e-9) << k;
    last_v = v;
    last_w = w;
    peak_v = std::max(peak_v, v);
    target = next;
  }
  EXPECT_NEAR(peak_v, limits.linear_speed, 1e-6);  // reached: the limit is what binds
  EXPECT_NEAR(target.translation().x(), 0.25 * 1.0 - 0.5 * 0.25 * 0.25, 0.003);
}

TEST(ServoController, NewPositionWatchdogHoldsOnAStaleFrameAndRestartsFromZeroAfterAGap) {
  TargetMode m(displacement(0.1));
  Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
  double t = 0;
  for (int k = 0; k < 50; ++k, t += 0.01)
    target = m.controller.new_position(m.seen, target, 0.01, t, t);
  // Cruising at 0.1 m/s: 1 mm per call.
  Eigen::Isometry3d next = m.controller.new_position(m.seen, target, 0.01, t, t);
  EXPECT_NEAR((next.translation() - target.translation()).norm(), 0.001, 1e-6);
  target = next;
  // A frame captured more than 100 ms (limits.watchdog_ms) before the call: held.
  t += 0.01;
  next = m.controller.new_position(m.seen, target, 0.01, t - 0.11, t);
  EXPECT_FALSE(m.controller.do_set_target());
  EXPECT_EQ(m.controller.target_halt_reason(), HaltReason::watchdog);
  EXPECT_TRUE(next.isApprox(target));
  // Cruise again, then the caller is silent for 0.3 s: the robot stood on its target, so
  // the next call does not resume at 0.1 m/s but ramps from zero.
  for (int k = 0; k < 30; ++k) {
    t += 0.01;
    target = m.controller.new_position(m.seen, target, 0.01, t, t);
  }
  t += 0.3;
  next = m.controller.new_position(m.seen, target, 0.01, t, t);
  EXPECT_LT((next.translation() - target.translation()).norm(), 1e-12);
  target = next;
  t += 0.01;
  next = m.controller.new_position(m.seen, target, 0.01, t, t);
  EXPECT_NEAR((next.translation() - target.translation()).norm(), 1.0 * 0.01 * 0.01, 1e-9);
}

TEST(ServoController, NewPositionMovesOnlyWhileEnabled) {
  TargetMode m(displacement(0.1));
  Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
  double t = 0;
  for (int k = 0; k < 20; ++k, t += 0.01)
    target = m.controller.new_position(m.seen, target, 0.01, t, t);
  EXPECT_GT(target.translation().x(), 0.0005);
  m.controller.set_enabled(false);
  const Eigen::Isometry3d held = target;
  for (int k = 0; k < 20; ++k, t += 0.01) {
    target = m.controller.new_position(m.seen, target, 0.01, t, t);
    EXPECT_FALSE(m.controller.do_set_target());
    EXPECT_EQ(m.controller.target_halt_reason(), HaltReason::disabled);
  }
  EXPECT_TRUE(target.isApprox(held));
  // A released dead-man starts released: a new controller holds too.
  ServoController fresh(quiet_config());
  ASSERT_TRUE(fresh.arm(perfect_detection(quiet_config(), home_pose())));
  const Eigen::Isometry3d start = Eigen::Isometry3d::Identity();
  for (int k = 0; k < 5; ++k) {
    EXPECT_TRUE(fresh.new_position(m.seen, start, 0.01, 0.01 * k, 0.01 * k).isApprox(start));
  }
}

}  // namespace
}  // namespace markerservo

namespace markerservo {
namespace {

/// Frames of `config`'s controller on the still board, after arming, that command motion.
int creeping_frames(const Config& config, const std::vector<Detection>& detections) {
  ServoController controller(config, nullptr);
  int creeping = 0;
  bool arming_started = false;
  for (const Detection& d : detections) {
    if (!arming_started) arming_started = controller.arm(d);
    const ServoOutput out = controller.update(d);
    if (out.valid() && (out.twist.array() != 0).any()) ++creeping;
  }
  EXPECT_TRUE(controller.armed());
  return creeping;
}

TEST(ServoController, AStillBoardOverRenderedFramesCommandsNothing) {
  const Config config = default_config();
  std::vector<Detection> detections;
  const std::unique_ptr<FrameSource> source = open_input("synth:still:morning", config);
  const std::unique_ptr<Detector> detector = make_detector(config.board, config.camera);
  for (int k = 0; k < 120; ++k) detections.push_back(detector->detect(*source->next()));
  EXPECT_EQ(creeping_frames(config, detections), 0);
  // The same frames with a one-frame arm and an angular zone of half a degree (less than the
  // hand sways) without the noise's margin do creep: the test can fail.
  Config old = config;
  old.servo.arm_frames = 1;
  old.servo.dead_zone_angular = 0.5 * std::numbers::pi / 180;
  old.servo.start_sigmas = old.servo.stop_sigmas = 0;
  EXPECT_GT(creeping_frames(old, detections), 10);
}

/// The board at the home pose displaced by `d`, each centre with Gaussian noise `noise_px`
/// [px] drawn from `rng`.
Detection noisy_detection(const Config& config, const Vector6d& d, double noise_px,
                          std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Detection det = perfect_detection(config, apply_displacement(home_pose(), d));
  for (MarkerObservation& m : det.markers) m.uv += noise_px * Eigen::Vector2d(n(rng), n(rng));
  return det;
}

/// Shows `controller` 60 frames of a still board under centre noise `noise_px`, then arms it.
void arm_on_a_still_board(ServoController& controller, const Config& config, double noise_px,
                          std::mt19937& rng) {
  const Vector6d still = Vector6d::Zero();
  for (int k = 0; k < 60; ++k)
    (void)controller.update(noisy_detection(config, still, noise_px, rng));
  EXPECT_TRUE(controller.arm(noisy_detection(config, still, noise_px, rng)));
}

/// Frames with a command over 300 of a still board under centre noise `noise_px`, after 60
/// frames seen before arming and the arming window.
int creeping_under_noise(const Config& config, double noise_px) {
  const Vector6d still = Vector6d::Zero();
  ServoController controller(config, nullptr);
  std::mt19937 rng(42);
  arm_on_a_still_board(controller, config, noise_px, rng);
  for (int k = 0; k < config.servo.arm_frames; ++k) {
    (void)controller.update(noisy_detection(config, still, noise_px, rng));
  }
  EXPECT_TRUE(controller.armed());
  int creeping = 0;
  for (int k = 0; k < 300; ++k) {
    const ServoOutput out = controller.update(noisy_detection(config, still, noise_px, rng));
    EXPECT_TRUE(out.valid());
    if ((out.twist.array() != 0).any()) ++creeping;
  }
  return creeping;
}

TEST(ServoController, AStillBoardUnderEveningNoiseCommandsNothing) {
  // 0.1 px: a little more than the evening preset's measured 0.064 px per centre.
  const Config config = default_config();
  EXPECT_EQ(creeping_under_noise(config, 0.1), 0);
  // The zones of the configured floor (0.02 px) alone, close to the fixed dead zones, creep
  // on the same frames: the measured noise is what keeps the board still.
  Config fixed = config;
  fixed.servo.start_sigmas = fixed.servo.stop_sigmas = 0;
  EXPECT_GT(creeping_under_noise(fixed, 0.1), 10);
}

/// The command about `axis` after a tilt of `degrees` held for 10 frames, the board still
/// before it, under centre noise `noise_px`.
double command_after_tilt(const Config& config, int axis, double noise_px, double degrees) {
  const Vector6d still = Vector6d::Zero();
  ServoController controller(config, nullptr);
  std::mt19937 rng(42);
  arm_on_a_still_board(controller, config, noise_px, rng);
  for (int k = 0; k < config.servo.arm_frames + 30; ++k) {
    const ServoOutput out = controller.update(noisy_detection(config, still, noise_px, rng));
    EXPECT_EQ(out.twist[axis], 0.0);
  }
  Vector6d d = Vector6d::Zero();
  d[axis] = degrees * std::numbers::pi / 180;
  ServoOutput out;
  for (int k = 0; k < 10; ++k) out = controller.update(noisy_detection(config, d, noise_px, rng));
  EXPECT_TRUE(out.valid());
  return out.twist[axis];
}

TEST(ServoController, AStillBoardUnderEveningNoiseCommandsNothingWithEveryLaw) {
  for (const LawKind law : {LawKind::triangles, LawKind::least_squares, LawKind::geometric}) {
    Config config = default_config();
    config.servo.law = law;
    EXPECT_EQ(creeping_under_noise(config, 0.1), 0) << enum_name(law);
    // Each law's own spread of the noise is what keeps it still: the zones of the floor alone
    // creep on the same frames.
    Config fixed = config;
    fixed.servo.start_sigmas = fixed.servo.stop_sigmas = 0;
    EXPECT_GT(creeping_under_noise(fixed, 0.1), 10) << enum_name(law);
  }
}

TEST(ServoController, ATiltUnderMorningNoiseStartsACommandWithEveryLaw) {
  // The IBVS laws see a tilt as the pose law does: 3 degrees start it. The geometric law's
  // tilt is the sides' shortening, 1 - cos: 3 degrees shorten a side by 0.14 %, less than
  // the noise does at rest, so it needs more.
  for (const auto& [law, degrees] :
       {std::pair{LawKind::triangles, 3.0}, std::pair{LawKind::least_squares, 3.0},
        std::pair{LawKind::geometric, 5.0}}) {
    Config config = default_config();
    config.servo.law = law;
    EXPECT_GT(std::abs(command_after_tilt(config, 3, 0.03, degrees)), 0) << enum_name(law);
    EXPECT_GT(std::abs(command_after_tilt(config, 4, 0.03, degrees)), 0) << enum_name(law);
  }
}

TEST(ServoController, AThreeDegreeTiltUnderMorningNoiseStartsACommand) {
  // 0.03 px: the morning preset's measured noise per centre.
  const Config config = default_config();
  EXPECT_GT(command_after_tilt(config, 3, 0.03, 3), 0);
  EXPECT_GT(command_after_tilt(config, 4, 0.03, 3), 0);
  // Zones from a noise assumed five times the true one (0.15 px) would need more.
  Config assumed = config;
  assumed.servo.noise_px = 0.15;
  EXPECT_EQ(command_after_tilt(assumed, 3, 0.03, 3), 0);
  EXPECT_EQ(command_after_tilt(assumed, 4, 0.03, 3), 0);
}

TEST(ServoController, ArmingOverAWindowRejectsASingleOutlierFrame) {
  const Config config = default_config();
  ServoController controller(config, nullptr);
  const Detection still = perfect_detection(config, home_pose());
  Detection outlier = still;
  outlier.markers[0].uv += Eigen::Vector2d(6, -4);  // one frame, one marker off by 7 px
  ASSERT_TRUE(controller.arm(still));
  for (int k = 0; k < config.servo.arm_frames; ++k) {
    EXPECT_TRUE(controller.arming());
    const ServoOutput out = controller.update(k == 4 ? outlier : still);
    EXPECT_EQ(out.valid(), k + 1 == config.servo.arm_frames) << k;
  }
  ASSERT_TRUE(controller.armed());
  EXPECT_FALSE(controller.arming());
  const ServoOutput out = controller.update(still);
  ASSERT_TRUE(out.valid());
  EXPECT_LT(out.displacement.head<3>().cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_LT(out.displacement.tail<3>().cwiseAbs().maxCoeff(), 1e-5);
}

TEST(ServoController, AMoveOfOneAndAHalfCentimetresOrThreeDegreesStartsACommand) {
  const Config config = default_config();
  for (int axis = 0; axis < 6; ++axis) {
    ServoController controller(config, nullptr);
    std::vector<Detection> window(static_cast<std::size_t>(config.servo.arm_frames),
                                  perfect_detection(config, home_pose()));
    ASSERT_TRUE(controller.arm_over(window));
    Vector6d d = Vector6d::Zero();
    d[axis] = axis < 3 ? 0.015 : 3 * std::numbers::pi / 180;
    const ServoOutput out =
        controller.update(perfect_detection(config, apply_displacement(home_pose(), d)));
    ASSERT_TRUE(out.valid()) << axis;
    EXPECT_GT(out.twist[axis] * d[axis], 0) << "axis " << axis;
  }
}

}  // namespace
}  // namespace markerservo
