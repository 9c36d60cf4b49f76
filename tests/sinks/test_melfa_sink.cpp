// The MELFA sink end to end on loopback against the controller simulator.
#include <gtest/gtest.h>

#include <atomic>
#include <functional>
#include <mutex>
#include <numbers>
#include <thread>

#include "markerservo/core/error.hpp"
#include "markerservo/robot/melfa_sim.hpp"
#include "markerservo/safety/control_loop.hpp"
#include "markerservo/sinks/melfa_sink.hpp"
#include "melfa_test_util.hpp"
#include "support/units.hpp"

namespace markerservo {
namespace {

using test::wait_for;

using test::kDeg;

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

MelfaSinkSettings sink_config(int port) {
  MelfaSinkSettings c;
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
  MelfaSink sink(sink_config(controller.port()), LimitsSettings{});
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
  MelfaSink sink(sink_config(sim.port()), LimitsSettings{});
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
  MelfaSink sink(sink_config(sim.port()), LimitsSettings{});
  ASSERT_TRUE(wait_for([&] { return streaming(sink); }));
  const Eigen::Isometry3d start = sim.tool_pose();
  const Vector6d v = twist(0.04, -0.03, 0.02, 0, 0, 0.2);
  LimitsSettings limits;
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
  // Magnitude: the twist over the time that passed (1 s, less the ramp and any watchdog
  // halt of a busy machine), never more.
  const double expected = v_lin.norm() * 1.0;
  EXPECT_GT(d.norm(), 0.6 * expected);
  EXPECT_LT(d.norm(), 1.03 * expected);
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
  MelfaSink sink(sink_config(sim.port()), LimitsSettings{});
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
  MelfaSink sink(sink_config(sim.port()), LimitsSettings{});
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
  MelfaSink sink(sink_config(sim.port()), LimitsSettings{});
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
  MelfaSink sink(sink_config(sim.port()), LimitsSettings{});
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
  MelfaSink sink(sink_config(port), LimitsSettings{});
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
  MelfaSink sink(sink_config(sim.port()), LimitsSettings{});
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
  MelfaSink sink(sink_config(sim.port()), LimitsSettings{});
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

mxt::Packet feedback_reply(std::uint32_t ccount, const Eigen::Vector3d& p_mm) {
  mxt::Packet r;
  r.recv_type = mxt::DataType::fb_pose;
  mxt::Pose pose;
  pose.x = static_cast<float>(p_mm.x());
  pose.y = static_cast<float>(p_mm.y());
  pose.z = static_cast<float>(p_mm.z());
  pose.a = static_cast<float>(std::numbers::pi);
  r.dat = pose;
  r.extra[0].type = mxt::DataType::fb_joint;
  r.extra[0].dat = mxt::Joint{};
  r.ccount = ccount;
  return r;
}

/// The next packet the sink sends to `controller`, decoded, and the sink's port.
std::optional<mxt::Packet> next_from_sink(test::RawPeer& controller, int* sink_port = nullptr) {
  const auto bytes = controller.receive(5.0, sink_port);
  if (!bytes) return std::nullopt;
  return mxt::decode(*bytes, mxt::Direction::to_controller).packet;
}

/// Answers the sink's packets with FB_POSE at `p_mm` until `done` holds (at most 100 packets:
/// a busy machine may time a packet out before its reply comes).
bool answer_until(test::RawPeer& controller, const Eigen::Vector3d& p_mm,
                  const std::function<bool()>& done) {
  for (int i = 0; i < 100 && !done(); ++i) {
    int sink_port = 0;
    const std::optional<mxt::Packet> p = next_from_sink(controller, &sink_port);
    if (!p) return false;
    controller.send_to(sink_port,
                       mxt::encode(feedback_reply(p->ccount, p_mm), mxt::Direction::to_pc));
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return done();
}

// Steps follow the time that passed, cut to the limits: a controller answering twice as fast
// as cycle_ms, or at once, does not make the tool faster, and a twist above the limits is
// cut to them. Measured on the simulator's side from the MOVE targets it received.
TEST(MelfaSink, SpeedFollowsTimeNotRepliesAndIsCutToTheLimits) {
  const LimitsSettings limits;  // 0.25 m/s
  for (const bool immediate : {false, true}) {
    MelfaSimOptions o = sim_options();
    o.cycle_ms = 3.5;  // the sink keeps cycle_ms 7.11
    o.reply_immediately = immediate;
    MelfaSim sim(o);
    MelfaSink sink(sink_config(sim.port()), limits);
    ASSERT_TRUE(wait_for([&] { return streaming(sink); }));
    Feeder feeder(sink);
    feeder.set(twist(0.1, 0, 0, 0, 0, 0));
    std::this_thread::sleep_for(std::chrono::milliseconds(600));
    feeder.set(twist(0, 1.0, 0, 0, 0, 0));  // four times the limit
    std::this_thread::sleep_for(std::chrono::milliseconds(400));
    feeder.set(twist(0, 0, 0, 0, 0, 0));
    const std::vector<MelfaSimMove> moves = sim.moves();
    ASSERT_GT(moves.size(), 100u);
    std::vector<MelfaSimMove> slow, fast;
    for (const MelfaSimMove& m : moves) {
      (m.time_s < moves.front().time_s + 0.55 ? slow : fast).push_back(m);
    }
    const double v_slow = peak_speed(slow, 0.1), v_fast = peak_speed(fast, 0.1);
    RecordProperty(immediate ? "immediate_mm_s" : "every_3_5_ms_mm_s",
                   std::to_string(1000 * v_slow) + " / " + std::to_string(1000 * v_fast));
    // Receive times jitter with the simulator thread's scheduling on a busy machine: 10 %.
    EXPECT_LT(v_slow, 0.1 * 1.1) << immediate;
    EXPECT_GT(v_slow, 0.1 * 0.7) << immediate;
    EXPECT_LT(v_fast, limits.linear_speed * 1.1) << immediate;
    EXPECT_GT(sink.status().speed_capped, 10u);
    const MelfaStatus s = sink.status();
    EXPECT_TRUE(s.cycle_mismatch) << s.measured_cycle_ms;
    EXPECT_EQ(sim.error(), MelfaSimError::none);
  }
}

TEST(MelfaSink, AMatchingControllerIsNotReported) {
  MelfaSim sim(sim_options());  // 7.11 ms, as the sink
  MelfaSink sink(sink_config(sim.port()), LimitsSettings{});
  ASSERT_TRUE(wait_for([&] { return sink.status().replies > 80; }));
  const MelfaStatus s = sink.status();
  EXPECT_NEAR(s.measured_cycle_ms, 7.11, 1.4);  // within the 20 %
  EXPECT_FALSE(s.cycle_mismatch);
  EXPECT_TRUE(s.cycle_message.empty());
  EXPECT_NE(describe(s).find("measured cycle"), std::string::npos);
}

// A third party that knows the sink's port and even the CCount of its packet cannot feed it
// a pose: the socket is connected to the controller, the kernel drops the rest.
TEST(MelfaSink, OnlyTheControllerIsHeard) {
  test::RawPeer controller, intruder;
  ASSERT_TRUE(controller.ok() && intruder.ok());
  MelfaSink sink(sink_config(controller.port()), LimitsSettings{});
  int sink_port = 0;
  std::optional<mxt::Packet> p = next_from_sink(controller, &sink_port);
  ASSERT_TRUE(p.has_value());
  const Eigen::Vector3d elsewhere(300, 100, 500);  // reachable, but not the controller's
  for (int i = 0; i < 30; ++i) {
    intruder.send_to(sink_port,
                     mxt::encode(feedback_reply(p->ccount, elsewhere), mxt::Direction::to_pc));
    intruder.send_to(sink_port,
                     mxt::encode(feedback_reply(p->ccount + 1, elsewhere), mxt::Direction::to_pc));
    p = next_from_sink(controller);
    ASSERT_TRUE(p.has_value());
  }
  MelfaStatus s = sink.status();
  EXPECT_EQ(s.replies, 0u);
  EXPECT_EQ(s.seeds, 0u);
  EXPECT_EQ(s.late + s.garbage, 0u);  // never even seen
  EXPECT_EQ(s.state, MelfaLinkState::connecting);
  // The controller's own reply is taken.
  const Eigen::Vector3d home(400, 0, 600);
  ASSERT_TRUE(answer_until(controller, home, [&] { return sink.status().seeds == 1; }));
  s = sink.status();
  EXPECT_LT((s.target.translation() - home / 1000.0).norm(), 1e-6);
}

TEST(MelfaSink, CCountStartsAtARandomValue) {
  std::vector<std::uint32_t> first;
  for (int i = 0; i < 3; ++i) {
    test::RawPeer controller;
    MelfaSink sink(sink_config(controller.port()), LimitsSettings{});
    const std::optional<mxt::Packet> p = next_from_sink(controller);
    ASSERT_TRUE(p.has_value());
    first.push_back(p->ccount);
  }
  // Three 32-bit draws: equal ones (or the old fixed start 1) fail with odds of about 1e-9.
  EXPECT_NE(first[0], first[1]);
  EXPECT_NE(first[1], first[2]);
  EXPECT_NE(first[0], 1u);
}

// A first feedback pose no RV-6S can take (a controller with another arm, a corrupt reply)
// seeds nothing and moves nothing; a reachable one afterwards is taken.
TEST(MelfaSink, FeedbackBeyondTheArmsReachIsRefused) {
  test::RawPeer controller;
  MelfaSink sink(sink_config(controller.port()), LimitsSettings{});
  Feeder feeder(sink);
  feeder.set(twist(0.1, 0, 0, 0, 0, 0));
  int sink_port = 0;
  std::optional<mxt::Packet> p = next_from_sink(controller, &sink_port);
  ASSERT_TRUE(p.has_value());
  // 1.5 m from the base, beyond 0.6955 m + the 0.3 m tool allowance; and a huge finite one.
  for (const Eigen::Vector3d& far : {Eigen::Vector3d(1500, 0, 350), Eigen::Vector3d(3e7, 0, 0)}) {
    for (int i = 0; i < 10; ++i) {
      controller.send_to(sink_port,
                         mxt::encode(feedback_reply(p->ccount, far), mxt::Direction::to_pc));
      p = next_from_sink(controller);
      ASSERT_TRUE(p.has_value());
      EXPECT_EQ(p->command, mxt::Command::null) << i;  // never a MOVE
    }
  }
  MelfaStatus s = sink.status();
  EXPECT_GE(s.out_of_reach, 5u);
  EXPECT_EQ(s.seeds, 0u);
  EXPECT_EQ(s.moves, 0u);
  EXPECT_FALSE(s.has_feedback);
  EXPECT_EQ(s.state, MelfaLinkState::connecting);
  EXPECT_NE(describe(s).find("out of reach"), std::string::npos);
  const Eigen::Vector3d home(400, 0, 600);
  ASSERT_TRUE(answer_until(controller, home, [&] { return sink.status().seeds == 1; }));
  p = next_from_sink(controller);
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(p->command, mxt::Command::move);
}

TEST(MelfaSink, SpecAndConfigErrors) {
  const MelfaSinkSettings base;
  EXPECT_EQ(melfa_config_from_spec("melfa", base), base);
  EXPECT_EQ(melfa_config_from_spec("melfa:192.168.0.20", base).host, "192.168.0.20");
  EXPECT_EQ(melfa_config_from_spec("melfa:192.168.0.20", base).port, 10000);
  const MelfaSinkSettings c = melfa_config_from_spec("melfa:robot.local:10001", base);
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
  EXPECT_EQ(error_of("melfa:h:x"), "melfa:h:x: PORT must be an integer in [1, 65535]");
  EXPECT_EQ(error_of("melfa:h:0"), "melfa:h:0: PORT must be an integer in [1, 65535]");
  EXPECT_EQ(error_of("melfa::10000"), "melfa::10000: HOST must not be empty");
  EXPECT_EQ(error_of("melfax"), "melfax: must be melfa, melfa:HOST or melfa:HOST:PORT");
  MelfaSinkSettings bad;
  bad.cycle_ms = 0.5;
  try {
    MelfaSink sink(bad, LimitsSettings{});
    FAIL() << "no Error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "sinks.melfa.cycle_ms = 0.5: must be a number in [1, 50]");
  }
  LimitsSettings no_speed;
  no_speed.linear_speed = 0;
  try {
    MelfaSink sink(base, no_speed);
    FAIL() << "no Error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "limits.linear_speed = 0: must be a finite number > 0");
  }
  MelfaSink sink(base, LimitsSettings{});
  EXPECT_EQ(sink.name(), "melfa:127.0.0.1:10000");
  EXPECT_DOUBLE_EQ(sink.cycle_s(), 0.00711);
}

}  // namespace
}  // namespace markerservo
