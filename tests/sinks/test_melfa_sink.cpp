// The MELFA sink end to end on loopback against the controller simulator.
#include <gtest/gtest.h>

#include <atomic>
#include <mutex>
#include <numbers>
#include <thread>

#include "markerservo/core/error.hpp"
#include "markerservo/robot/melfa_sim.hpp"
#include "markerservo/safety/control_loop.hpp"
#include "markerservo/sinks/melfa_sink.hpp"
#include "melfa_test_util.hpp"

namespace markerservo {
namespace {

using test::wait_for;

constexpr double kDeg = std::numbers::pi / 180.0;

Vector6d twist(double vx, double vy, double vz, double wx, double wy, double wz) {
  Vector6d t;
  t << vx, vy, vz, wx, wy, wz;
  return t;
}

MelfaSimOptions sim_options() {
  MelfaSimOptions o;
  o.port = 0;                     // a free port: tests may run in parallel
  o.error_after_missed = 100000;  // the sink's behaviour is under test, not the timeout
  return o;
}

MelfaConfig sink_config(int port) {
  MelfaConfig c;
  c.port = port;
  c.max_missed = 5;
  return c;
}

/// Sends a constant (settable) twist to a sink every 10 ms, as a 100 Hz control loop does.
class Feeder {
 public:
  explicit Feeder(Sink& sink) : sink_(sink), thread_([this] { run(); }) {}
  ~Feeder() {
    done_.store(true);
    thread_.join();
  }
  void set(const Vector6d& t, bool valid = true) {
    const std::lock_guard lock(mutex_);
    twist_ = t;
    valid_ = valid;
  }

 private:
  void run() {
    std::uint64_t seq = 0;
    const auto start = std::chrono::steady_clock::now();
    while (!done_.load()) {
      TwistCommand c;
      {
        const std::lock_guard lock(mutex_);
        c.twist = valid_ ? twist_ : Vector6d::Zero();
        c.valid = valid_;
      }
      c.sequence = seq++;
      c.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      sink_.send(c);
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  Sink& sink_;
  std::mutex mutex_;
  Vector6d twist_ = Vector6d::Zero();
  bool valid_ = false;
  std::atomic<bool> done_{false};
  std::thread thread_;
};

bool streaming(const MelfaSink& s) { return s.status().state == MelfaLinkState::streaming; }

TEST(MelfaSink, SendsOnlyNullBeforeAValidReply) {
  test::RawPeer controller;  // listens, never answers
  ASSERT_TRUE(controller.ok());
  MelfaSink sink(sink_config(controller.port()), LimitsConfig{});
  Feeder feeder(sink);
  feeder.set(twist(0.1, 0, 0, 0, 0, 0));
  int seen = 0;
  std::uint32_t last_ccount = 0;
  while (seen < 10) {
    const auto bytes = controller.receive(5.0);
    ASSERT_TRUE(bytes.has_value()) << "no packet from the sink";
    const mxt::Decoded d = mxt::decode(*bytes, mxt::Direction::to_controller);
    ASSERT_EQ(d.status, mxt::DecodeStatus::ok);
    EXPECT_EQ(d.packet->command, mxt::Command::null);
    EXPECT_EQ(d.packet->send_type, mxt::DataType::none);
    EXPECT_EQ(d.packet->recv_type, mxt::DataType::fb_pose);
    EXPECT_EQ(d.packet->extra[0].type, mxt::DataType::fb_joint);
    EXPECT_GT(d.packet->ccount, last_ccount);  // incremented per send
    last_ccount = d.packet->ccount;
    ++seen;
  }
  const MelfaStatus s = sink.status();
  EXPECT_EQ(s.state, MelfaLinkState::connecting);
  EXPECT_EQ(s.replies, 0u);
  EXPECT_GE(s.missed, 9u);
  EXPECT_EQ(s.losses, 0u);  // never streamed, so nothing to lose
  sink.stop();
  // The last packet is END.
  std::optional<std::vector<std::uint8_t>> last;
  while (auto b = controller.receive(0.2)) last = b;
  ASSERT_TRUE(last.has_value());
  EXPECT_EQ(mxt::decode(*last, mxt::Direction::to_controller).packet->command, mxt::Command::end);
}

TEST(MelfaSink, SeedsFromFeedbackAndHoldsWithoutCommand) {
  MelfaSim sim(sim_options());
  const Eigen::Isometry3d home = sim.tool_pose();
  MelfaSink sink(sink_config(sim.port()), LimitsConfig{});
  ASSERT_TRUE(wait_for([&] { return streaming(sink); }));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const MelfaStatus s = sink.status();
  EXPECT_EQ(s.seeds, 1u);
  EXPECT_TRUE(s.has_feedback);
  EXPECT_EQ(s.moves, 0u);
  EXPECT_LT((s.target.translation() - home.translation()).norm(), 1e-5);
  EXPECT_LT((sim.tool_pose().translation() - home.translation()).norm(), 1e-6);
  EXPECT_GT(sim.stats().moves, 10u);  // MOVE packets repeating the seeded pose
  EXPECT_EQ(sim.state(), MelfaSimState::streaming);
  for (Eigen::Index i = 0; i < 6; ++i) EXPECT_NEAR(s.feedback_joints[i], sim.q()[i], 1e-6);
  EXPECT_NE(describe(s).find("streaming"), std::string::npos);
}

TEST(MelfaSink, ToolFollowsTheTwistOfTheControlLoop) {
  MelfaSim sim(sim_options());
  MelfaSink sink(sink_config(sim.port()), LimitsConfig{});
  ASSERT_TRUE(wait_for([&] { return streaming(sink); }));
  const Eigen::Isometry3d start = sim.tool_pose();
  const Vector6d v = twist(0.04, -0.03, 0.02, 0, 0, 0.2);
  LimitsConfig limits;
  {
    // The real control loop at 100 Hz (not the MXT cycle): the two rates meet in the sink.
    ControlLoop loop(limits, {std::ref<Sink>(sink)}, 100.0);
    loop.set_enabled(true);
    const auto begin = std::chrono::steady_clock::now();
    while (std::chrono::steady_clock::now() - begin < std::chrono::milliseconds(1000)) {
      loop.submit(v, loop.now_s());
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    loop.set_enabled(false);
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // settle through the filter
    EXPECT_TRUE(loop.sink_errors().empty());
    loop.stop();  // stops the sink too: END
  }
  const MelfaStatus s = sink.status();
  EXPECT_EQ(s.state, MelfaLinkState::stopped);
  const Eigen::Isometry3d end = sim.tool_pose();
  const Eigen::Vector3d d = end.translation() - start.translation();
  const Eigen::Vector3d v_lin = v.head<3>();
  // Direction: as commanded, in the base frame.
  EXPECT_GT(d.normalized().dot(v_lin.normalized()), 0.999) << d.transpose();
  // Magnitude: one cycle of twist per reply; replies lost to a busy machine shorten it.
  const double expected = v_lin.norm() * 1.0;
  EXPECT_GT(d.norm(), 0.6 * expected);
  EXPECT_LT(d.norm(), 1.1 * expected);
  // The sink's own bookkeeping: every step it made is in the simulator.
  EXPECT_NEAR(d.norm(), v_lin.norm() * static_cast<double>(s.moves) * sink.cycle_s(),
              0.05 * d.norm());
  EXPECT_LT((end.translation() - s.target.translation()).norm(), 1e-4);
  // Rotation: about the base z, 0.2 rad/s.
  const Eigen::AngleAxisd turn(end.linear() * start.linear().transpose());
  EXPECT_GT(std::abs(turn.axis().dot(Eigen::Vector3d::UnitZ())), 0.999);
  EXPECT_NEAR(turn.angle() / d.norm(), 0.2 / v_lin.norm(), 0.05 * 0.2 / v_lin.norm());
  EXPECT_GT(turn.axis().z() * turn.angle(), 0);
  // END reached the simulator, which stopped following.
  EXPECT_TRUE(wait_for([&] { return sim.state() == MelfaSimState::ended; }));
  EXPECT_EQ(sim.error(), MelfaSimError::none);
  EXPECT_GT(s.replies, 100u);
}

TEST(MelfaSink, EndStopsTheRobotAndLaterCommandsDoNothing) {
  MelfaSim sim(sim_options());
  MelfaSink sink(sink_config(sim.port()), LimitsConfig{});
  ASSERT_TRUE(wait_for([&] { return streaming(sink); }));
  {
    Feeder feeder(sink);
    feeder.set(twist(0, 0.05, 0, 0, 0, 0));
    ASSERT_TRUE(wait_for([&] { return sink.status().moves > 20; }));
    sink.stop();
  }
  ASSERT_TRUE(wait_for([&] { return sim.state() == MelfaSimState::ended; }));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the filter settles
  const Eigen::Vector3d p = sim.tool_pose().translation();
  TwistCommand c;
  c.valid = true;
  c.twist = twist(0.1, 0, 0, 0, 0, 0);
  sink.send(c);
  sink.stop();  // idempotent
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_LT((sim.tool_pose().translation() - p).norm(), 1e-7);
  EXPECT_EQ(sink.status().state, MelfaLinkState::stopped);
}

TEST(MelfaSink, LostRepliesHoldThenReseedWithoutAJump) {
  MelfaSim sim(sim_options());
  MelfaSink sink(sink_config(sim.port()), LimitsConfig{});
  ASSERT_TRUE(wait_for([&] { return streaming(sink); }));
  Feeder feeder(sink);
  feeder.set(twist(0.05, 0, 0, 0, 0, 0));
  ASSERT_TRUE(wait_for([&] { return sink.status().moves > 30; }));
  sim.set_drop_all(true);
  ASSERT_TRUE(wait_for([&] { return sink.status().state == MelfaLinkState::lost; }));
  // Lost: no more motion commanded, the simulator's target holds.
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const Eigen::Vector3d held = sim.target_pose().translation();
  const std::uint64_t moves_held = sink.status().moves;
  std::this_thread::sleep_for(std::chrono::milliseconds(250));
  EXPECT_LT((sim.target_pose().translation() - held).norm(), 1e-9);
  EXPECT_EQ(sink.status().moves, moves_held);
  EXPECT_EQ(sink.status().losses, 1u);
  EXPECT_GE(sink.status().consecutive_missed, 5);
  // Replies return: re-seeded from the feedback, motion resumes from where the arm is.
  sim.set_drop_all(false);
  ASSERT_TRUE(wait_for([&] { return streaming(sink); }));
  ASSERT_TRUE(wait_for([&] { return sink.status().moves > moves_held + 30; }));
  const MelfaStatus s = sink.status();
  EXPECT_EQ(s.seeds, 2u);
  EXPECT_EQ(s.deviations, 0u);
  EXPECT_EQ(sim.error(), MelfaSimError::none);  // never a target jump
  EXPECT_GT(sim.target_pose().translation().x(), held.x() + 0.005);
}

TEST(MelfaSink, SingleMissesHoldOneCycleAndKeepStreaming) {
  MelfaSimOptions o = sim_options();
  o.drop_every = 4;
  MelfaSim sim(o);
  MelfaSink sink(sink_config(sim.port()), LimitsConfig{});
  ASSERT_TRUE(wait_for([&] { return streaming(sink); }));
  Feeder feeder(sink);
  feeder.set(twist(0, 0, 0.05, 0, 0, 0));
  ASSERT_TRUE(wait_for([&] { return sink.status().replies > 150; }));
  const MelfaStatus s = sink.status();
  EXPECT_EQ(s.losses, 0u);
  EXPECT_EQ(s.state, MelfaLinkState::streaming);
  // About a quarter of the cycles missed, each held (no step), none stepped twice.
  EXPECT_GT(s.missed, s.replies / 5);
  EXPECT_LT(s.moves, s.replies);
  EXPECT_EQ(sim.error(), MelfaSimError::none);
}

TEST(MelfaSink, LateRepliesAreNeverUsed) {
  MelfaSimOptions o = sim_options();
  o.reply_delay_ms = 25;  // beyond two cycles (14.2 ms)
  MelfaSim sim(o);
  MelfaSink sink(sink_config(sim.port()), LimitsConfig{});
  Feeder feeder(sink);
  feeder.set(twist(0.05, 0, 0, 0, 0, 0));
  ASSERT_TRUE(wait_for([&] { return sink.status().late > 10; }));
  MelfaStatus s = sink.status();
  EXPECT_EQ(s.state, MelfaLinkState::connecting);
  EXPECT_EQ(s.replies, 0u);
  EXPECT_EQ(sim.stats().moves, 0u);
  // A delay within the timeout is fine.
  sim.set_reply_delay_ms(3);
  ASSERT_TRUE(wait_for([&] { return streaming(sink) && sink.status().moves > 20; }));
  s = sink.status();
  EXPECT_EQ(s.seeds, 1u);
  EXPECT_EQ(sim.error(), MelfaSimError::none);
}

TEST(MelfaSink, RestartedSimulatorIsFollowedFromItsOwnPose) {
  MelfaSimOptions o = sim_options();
  auto sim = std::make_unique<MelfaSim>(o);
  const int port = sim->port();
  MelfaSink sink(sink_config(port), LimitsConfig{});
  ASSERT_TRUE(wait_for([&] { return streaming(sink); }));
  Feeder feeder(sink);
  feeder.set(twist(0, 0.05, 0, 0, 0, 0));
  ASSERT_TRUE(wait_for([&] { return sink.status().moves > 20; }));
  sim.reset();  // the controller goes away
  ASSERT_TRUE(wait_for([&] { return sink.status().state == MelfaLinkState::lost; }));
  // A controller restarted elsewhere: J1 turned by 20 deg.
  o.port = port;
  o.q_home[0] = 20 * kDeg;
  sim = std::make_unique<MelfaSim>(o);
  const Eigen::Isometry3d new_home = sim->tool_pose();
  const std::uint64_t moves_before = sink.status().moves;
  ASSERT_TRUE(wait_for([&] { return streaming(sink) && sink.status().moves > moves_before + 20; }));
  const MelfaStatus s = sink.status();
  EXPECT_EQ(s.seeds, 2u);
  EXPECT_EQ(sim->error(), MelfaSimError::none);
  const Eigen::Vector3d d = sim->target_pose().translation() - new_home.translation();
  EXPECT_GT(d.y(), 0.0);
  EXPECT_LT(d.norm(), 0.05);
}

TEST(MelfaSink, GarbageRepliesAreCountedAndIgnored) {
  MelfaSimOptions o = sim_options();
  o.garbage_every = 3;
  MelfaSim sim(o);
  MelfaSink sink(sink_config(sim.port()), LimitsConfig{});
  Feeder feeder(sink);
  feeder.set(twist(0.05, 0, 0, 0, 0, 0));
  ASSERT_TRUE(wait_for([&] { return sink.status().moves > 60; }));
  const MelfaStatus s = sink.status();
  EXPECT_GT(s.garbage, 30u);
  EXPECT_EQ(s.losses, 0u);
  EXPECT_EQ(s.seeds, 1u);
  EXPECT_EQ(sim.error(), MelfaSimError::none);
}

TEST(MelfaSink, UnreachableTargetsDoNotWindUp) {
  MelfaSim sim(sim_options());
  MelfaSink sink(sink_config(sim.port()), LimitsConfig{});
  ASSERT_TRUE(wait_for([&] { return streaming(sink); }));
  Feeder feeder(sink);
  feeder.set(twist(0.25, 0, 0, 0, 0, 0));  // out of the RV-6S's reach within ~2 s
  ASSERT_TRUE(wait_for([&] { return sink.status().deviations >= 20; }, 8.0));
  EXPECT_GT(sim.stats().ik_residual_max_mm, 1.0);
  // The target stays within max_deviation (50 mm) of the arm.
  const double lead_mm =
      1000 * (sink.status().target.translation() - sim.tool_pose().translation()).norm();
  EXPECT_LT(lead_mm, 50.0 + 2.0);
  EXPECT_GT(lead_mm, 10.0);
  // Back: the windup to unwind is at most the 50 mm lead, 0.5 s at 0.1 m/s.
  const double x = sim.tool_pose().translation().x();
  feeder.set(twist(-0.1, 0, 0, 0, 0, 0));
  const auto back = std::chrono::steady_clock::now();
  ASSERT_TRUE(wait_for([&] { return sim.tool_pose().translation().x() < x - 0.002; }, 3.0));
  const double back_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - back).count();
  EXPECT_LT(back_s, 1.5);
  RecordProperty("lead_mm", std::to_string(lead_mm));
  RecordProperty("back_s", std::to_string(back_s));
  EXPECT_EQ(sim.error(), MelfaSimError::none);
  for (const MelfaSimSample& p : sim.path()) {
    ASSERT_TRUE(sim.kinematics().within_limits(p.q));
  }
}

TEST(MelfaSink, SpecAndConfigErrors) {
  const MelfaConfig base;
  EXPECT_EQ(melfa_config_from_spec("melfa", base), base);
  EXPECT_EQ(melfa_config_from_spec("melfa:192.168.0.20", base).host, "192.168.0.20");
  EXPECT_EQ(melfa_config_from_spec("melfa:192.168.0.20", base).port, 10000);
  const MelfaConfig c = melfa_config_from_spec("melfa:robot.local:10001", base);
  EXPECT_EQ(c.host, "robot.local");
  EXPECT_EQ(c.port, 10001);
  const auto error_of = [&](const char* spec) {
    try {
      (void)melfa_config_from_spec(spec, base);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(error_of("melfa:h:x"), "--sink = melfa:h:x: PORT must be an integer in [1, 65535]");
  EXPECT_EQ(error_of("melfa:h:0"), "--sink = melfa:h:0: PORT must be an integer in [1, 65535]");
  EXPECT_EQ(error_of("melfa::10000"), "--sink = melfa::10000: HOST must not be empty");
  EXPECT_EQ(error_of("melfax"), "--sink = melfax: must be melfa, melfa:HOST or melfa:HOST:PORT");
  MelfaConfig bad;
  bad.cycle_ms = 0.5;
  try {
    MelfaSink sink(bad, LimitsConfig{});
    FAIL() << "no Error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "sinks.melfa.cycle_ms = 0.5: must be a number in [1, 50]");
  }
  MelfaSink sink(base, LimitsConfig{});
  EXPECT_EQ(sink.name(), "melfa:127.0.0.1:10000");
  EXPECT_DOUBLE_EQ(sink.cycle_s(), 0.00711);
}

}  // namespace
}  // namespace markerservo
