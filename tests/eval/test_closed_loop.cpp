#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "markerservo/core/error.hpp"
#include "markerservo/sim/closed_loop.hpp"

namespace markerservo {
namespace {

class ClosedLoop : public ::testing::TestWithParam<LawKind> {};

// Free camera: seeded random starts within 10 cm and 25 degrees converge to under 0.1 px.
TEST_P(ClosedLoop, FreeCameraConvergesFromRandomStarts) {
  Config config = default_config();
  config.servo.law = GetParam();
  ClosedLoopOptions o;
  o.camera = ClosedLoopCamera::free;
  o.trials = 60;
  const ClosedLoopResult r = run_closed_loop(config, o);
  ASSERT_EQ(r.trials.size(), 60u);
  EXPECT_EQ(r.converged, 60) << enum_name(GetParam());
  EXPECT_EQ(r.count(TrialOutcome::converged), 60);
  EXPECT_LT(r.max_final_error_px, 0.1);
  for (const ClosedLoopTrial& t : r.trials) {
    EXPECT_LE(t.start_offset_m, 0.1);
    EXPECT_LE(t.start_angle_deg, 25.0);
    EXPECT_EQ(t.redraws, 0);  // a free camera reaches every start
  }
  // Starts are not trivial: most begin tens of pixels away.
  EXPECT_GT(r.trials[0].start_error_px + r.trials[1].start_error_px, 10.0);
}

// Arm camera, the default: the same starts (except those the arm cannot reach) converge
// through the axis map, the safety layer and the arm, within the configured limits.
TEST_P(ClosedLoop, ArmCameraConvergesFromRandomStarts) {
  Config config = default_config();
  config.servo.law = GetParam();
  ClosedLoopOptions o;
  o.trials = 40;
  const ClosedLoopResult r = run_closed_loop(config, o);
  ASSERT_EQ(r.trials.size(), 40u);
  EXPECT_EQ(r.converged, 40) << enum_name(GetParam());
  EXPECT_LT(r.max_final_error_px, 0.1);
  // The mount's map: camera z (forward) is base x, camera x (right) base -y, camera y (down)
  // base -z.
  const std::array<std::string, 6> map{"z", "-x", "-y", "rz", "-rx", "-ry"};
  EXPECT_EQ(r.axes.map, map);
  // The safety layer's limits held, and they were reached: these starts are far.
  EXPECT_LE(r.max_linear_speed, config.limits.linear_speed + 1e-12);
  EXPECT_LE(r.max_angular_speed, config.limits.angular_speed + 1e-12);
  EXPECT_GT(r.max_linear_speed, 0.9 * config.limits.linear_speed);
  // Limited speeds take longer than the free camera's median of about 25 steps.
  EXPECT_GT(r.median_steps, 26);
  EXPECT_LT(r.median_steps, 60);
  for (const ClosedLoopTrial& t : r.trials) {
    EXPECT_TRUE(std::isfinite(t.min_sigma));
    EXPECT_GT(t.min_sigma, 0);
  }
}

INSTANTIATE_TEST_SUITE_P(Laws, ClosedLoop,
                         ::testing::Values(LawKind::least_squares, LawKind::pose,
                                           LawKind::triangles, LawKind::geometric));

// The free camera gives the figures it gave before the arm existed (seed 42, 12 trials per
// law, recorded from that version): the same steps per trial, the same final errors.
TEST(ClosedLoopFree, GivesTheResultOfTheFreeFlyingVersion) {
  struct Golden {
    LawKind law;
    std::vector<int> steps;
    std::vector<double> final_px;
  };
  const std::vector<Golden> golden = {
      {LawKind::least_squares,
       {29, 24, 25, 29, 25, 25, 25, 27, 27, 24, 28, 24},
       {0.097515654985336181, 0.085318453797120455, 0.099911838163680933, 0.088476688403216083,
        0.084542915566200694, 0.094314609250628748, 0.087978697096113764, 0.098182168698270469,
        0.089926280880743711, 0.08451347225925937, 0.086529027436640177, 0.084515470761718919}},
      {LawKind::pose,
       {29, 24, 25, 29, 25, 25, 25, 28, 27, 25, 28, 24},
       {0.098825984211273005, 0.085987720889416919, 0.097083125546940471, 0.082087668843389666,
        0.092234697039112676, 0.099729787077762339, 0.092851189170622878, 0.080293397898363858,
        0.085597247338944665, 0.098497956049663465, 0.089215494893571223, 0.085786098665664223}},
      {LawKind::triangles,
       {29, 24, 25, 29, 25, 25, 25, 27, 27, 24, 28, 24},
       {0.097287386429166567, 0.085366369569580408, 0.099891788186568131, 0.088274143940333533,
        0.08450468536294789, 0.093877699867564099, 0.087873325472612618, 0.097452022638635685,
        0.088652088568967724, 0.084430803647927127, 0.086925009696138159, 0.085724407354038662}},
      {LawKind::geometric,
       {72, 51, 25, 68, 26, 26, 59, 99, 85, 77, 119, 100},
       {0.099272745861808537, 0.097946720215515259, 0.098105766108070605, 0.098684737017894125,
        0.094926645004059243, 0.096907043787489378, 0.099572371986791738, 0.099944147777218564,
        0.098746788905330452, 0.098157514422541781, 0.099644789254605237, 0.099022224724686983}},
  };
  for (const Golden& g : golden) {
    Config config = default_config();
    config.servo.law = g.law;
    ClosedLoopOptions o;
    o.camera = ClosedLoopCamera::free;
    o.trials = 12;
    o.max_steps = 200;
    const ClosedLoopResult r = run_closed_loop(config, o);
    ASSERT_EQ(r.trials.size(), g.steps.size());
    for (std::size_t i = 0; i < g.steps.size(); ++i) {
      EXPECT_EQ(r.trials[i].steps, g.steps[i]) << enum_name(g.law) << " trial " << i;
      EXPECT_NEAR(r.trials[i].final_error_px, g.final_px[i], 1e-9)
          << enum_name(g.law) << " trial " << i;
    }
  }
}

// Wider starts than the arm reaches are redrawn, deterministically: every trial's start is
// reached, the rejected draws are counted by reason and the same seed gives the same trials.
TEST(ClosedLoopArm, UnreachableStartsAreRedrawnFromTheSeed) {
  ClosedLoopOptions o;
  o.trials = 8;
  o.max_offset_m = 0.35;
  o.max_steps = 60;
  const ClosedLoopResult a = run_closed_loop(default_config(), o);
  const ClosedLoopResult b = run_closed_loop(default_config(), o);
  int per_trial = 0;
  for (const ClosedLoopTrial& t : a.trials) per_trial += t.redraws;
  EXPECT_GT(a.redraws(), 0);
  EXPECT_EQ(per_trial, a.redraws());
  int by_joint = 0;
  for (int n : a.redraws_joint_limit) by_joint += n;
  EXPECT_EQ(by_joint + a.redraws_not_reached, a.redraws());
  ASSERT_EQ(a.trials.size(), b.trials.size());
  for (std::size_t i = 0; i < a.trials.size(); ++i) {
    EXPECT_EQ(a.trials[i].redraws, b.trials[i].redraws);
    EXPECT_EQ(a.trials[i].start_offset_m, b.trials[i].start_offset_m);
    EXPECT_EQ(a.trials[i].steps, b.trials[i].steps);
    EXPECT_LE(a.trials[i].start_offset_m, 0.35);
  }
  // Another seed, other starts.
  o.seed = 7;
  const ClosedLoopResult c = run_closed_loop(default_config(), o);
  EXPECT_NE(c.trials[0].start_offset_m, a.trials[0].start_offset_m);
}

TEST(ClosedLoopArm, NoReachableStartIsAnError) {
  ClosedLoopOptions o;
  o.trials = 1;
  o.max_offset_m = 3.0;
  o.max_angle_deg = 0;
  o.max_draws = 3;
  // A ball of 3 m around the board is mostly out of the arm's reach: three draws rarely hit.
  o.seed = 1;
  try {
    (void)run_closed_loop(default_config(), o);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no start the arm reaches in 3 draws"), std::string::npos)
        << e.what();
  }
}

// Trial 49 of seed 42 used to start with the wrist bent the other way (J5 +19 deg, the armed
// pose has -70): the heavily damped solver let J5 through 0 on the way to the start, and the
// way back asked for J4 = 180 deg, beyond its 160 deg limit, where the arm stopped. The arm
// now keeps its wrist configuration: the start has J5 = -19 deg, and every one of the 50
// trials converges.
TEST(ClosedLoopArm, TheStartThatStoppedAtJ4Converges) {
  Config config = default_config();
  config.servo.law = LawKind::triangles;
  ClosedLoopOptions o;
  o.trials = 50;
  const ClosedLoopResult r = run_closed_loop(config, o);
  const ClosedLoopTrial& t = r.trials[49];
  EXPECT_NEAR(t.start_angle_deg, 22.3, 0.05);  // the same start as before
  EXPECT_NEAR(t.start_offset_m, 0.075, 0.0005);
  EXPECT_EQ(t.outcome, TrialOutcome::converged);
  EXPECT_GT(t.damped_steps, 0);  // it passes near the wrist singularity
  EXPECT_EQ(r.count(TrialOutcome::joint_limit), 0);
  EXPECT_EQ(r.converged, 50);
}

// Trial 41 of seed 7 with the thesis's triangles starts with J4 near its limit and the law's
// first commands push it further: the arm stops there. The trial is stopped and named, not
// left to run out of steps.
TEST(ClosedLoopArm, AJointLimitStopIsReportedAndNamed) {
  Config config = default_config();
  config.servo.law = LawKind::triangles;
  ClosedLoopOptions o;
  o.trials = 42;
  o.seed = 7;
  const ClosedLoopResult r = run_closed_loop(config, o);
  const ClosedLoopTrial& t = r.trials[41];
  EXPECT_EQ(t.outcome, TrialOutcome::joint_limit);
  EXPECT_FALSE(t.converged);
  EXPECT_EQ(t.joint, 3);    // J4
  EXPECT_LT(t.steps, 100);  // stopped after stall_frames, long before max_steps
  EXPECT_EQ(r.count(TrialOutcome::joint_limit), 1);
  EXPECT_EQ(r.joint_limit_stops[3], 1);
  EXPECT_EQ(r.converged, 41);
  const nlohmann::json j = closed_loop_to_json(r);
  EXPECT_EQ(j["outcomes"]["joint_limit"], 1);
  EXPECT_EQ(j["trials"][41]["outcome"], "joint_limit");
  EXPECT_EQ(j["trials"][41]["joint"], "J4");
}

// The default config's identity map drives the eye-in-hand camera the wrong way (forward is
// camera z but base x): no trial converges and every one says why.
TEST(ClosedLoopArm, TheIdentityAxisMapDoesNotConverge) {
  ClosedLoopOptions o;
  o.trials = 5;
  o.config_axes = true;
  o.max_steps = 100;
  const ClosedLoopResult r = run_closed_loop(default_config(), o);
  EXPECT_EQ(r.axes.map, AxesSettings{}.map);
  EXPECT_EQ(r.converged, 0);
  for (const ClosedLoopTrial& t : r.trials) {
    EXPECT_NE(t.outcome, TrialOutcome::converged);
    EXPECT_GT(t.final_error_px, t.start_error_px);
  }
}

// The flange as TCP (as `run --sink sim`): rotations about the flange swing the board
// through the image, so it converges, but more slowly than about the board centre.
TEST(ClosedLoopArm, FlangeTcpConvergesMoreSlowly) {
  ClosedLoopOptions o;
  o.trials = 20;
  const ClosedLoopResult board = run_closed_loop(default_config(), o);
  o.tcp = ClosedLoopTcp::flange;
  const ClosedLoopResult flange = run_closed_loop(default_config(), o);
  EXPECT_EQ(board.converged, 20);
  EXPECT_GE(flange.converged, 19);
  EXPECT_GT(flange.median_steps, board.median_steps + 5);
}

TEST(ClosedLoopOptions, BadOptionsAreAnError) {
  ClosedLoopOptions o;
  o.gain = 0;
  EXPECT_THROW((void)run_closed_loop(default_config(), o), Error);
  o = ClosedLoopOptions{};
  o.max_draws = 0;
  EXPECT_THROW((void)run_closed_loop(default_config(), o), Error);
  // A mount whose camera is not axis-aligned at the armed view has no axis map.
  o = ClosedLoopOptions{};
  o.T_flange_camera.rotate(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()));
  try {
    (void)run_closed_loop(default_config(), o);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("R_base_camera"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace markerservo
