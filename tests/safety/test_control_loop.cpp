#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

#include "markerservo/core/error.hpp"
#include "markerservo/robot/sim_arm_sink.hpp"
#include "markerservo/safety/control_loop.hpp"

namespace markerservo {
namespace {

using namespace std::chrono_literals;

/// A sink that records every command with the steady-clock time it arrived.
class RecordingSink : public Sink {
 public:
  struct Entry {
    TwistCommand command;
    ControlLoop::Clock::time_point received;
  };
  [[nodiscard]] std::string name() const override { return "recording"; }
  void send(const TwistCommand& command) override {
    const std::lock_guard lock(mutex_);
    if (stopped_) return;
    entries_.push_back({command, ControlLoop::Clock::now()});
  }
  void stop() override {
    const std::lock_guard lock(mutex_);
    stopped_ = true;
    ++stop_calls_;
  }
  [[nodiscard]] std::vector<Entry> entries() const {
    const std::lock_guard lock(mutex_);
    return entries_;
  }
  [[nodiscard]] int stop_calls() const {
    const std::lock_guard lock(mutex_);
    return stop_calls_;
  }

 private:
  mutable std::mutex mutex_;
  std::vector<Entry> entries_;
  bool stopped_ = false;
  int stop_calls_ = 0;
};

class ThrowingSink : public Sink {
 public:
  [[nodiscard]] std::string name() const override { return "throwing"; }
  void send(const TwistCommand&) override { throw std::runtime_error("link down"); }
  void stop() override {}
};

Vector6d vx(double v) {
  Vector6d t = Vector6d::Zero();
  t[0] = v;
  return t;
}

TEST(ControlLoop, SendsOneNumberedCommandPerPeriodAndAFinalZeroOnStop) {
  RecordingSink a, b;
  ControlLoop loop(LimitsConfig{}, {a, b}, 100.0);
  EXPECT_DOUBLE_EQ(loop.period_s(), 0.01);
  std::this_thread::sleep_for(300ms);
  loop.stop();
  loop.stop();  // idempotent
  const auto ea = a.entries();
  ASSERT_GE(ea.size(), 10u);  // 30 expected; a loaded machine may skip ticks, never burst
  ASSERT_LE(ea.size(), 40u);
  for (std::size_t i = 0; i < ea.size(); ++i) {
    EXPECT_EQ(ea[i].command.sequence, i);
    EXPECT_FALSE(ea[i].command.valid);  // nothing submitted, dead-man released
    EXPECT_EQ(ea[i].command.twist, Vector6d::Zero());
  }
  EXPECT_EQ(b.entries().size(), ea.size());
  EXPECT_EQ(a.stop_calls(), 1);
  EXPECT_EQ(b.stop_calls(), 1);
  EXPECT_FALSE(loop.last_command().valid);
}

TEST(ControlLoop, WatchdogHaltsEverySinkWhenTheProducerHangs) {
  RecordingSink sink;
  LimitsConfig limits;  // watchdog 100 ms
  ControlLoop loop(limits, {sink}, 100.0);
  loop.set_enabled(true);
  // The producer runs at about 50 Hz for 0.3 s, then hangs (submits nothing at all).
  const auto until = ControlLoop::Clock::now() + 300ms;
  double last_frame_s = 0;
  while (ControlLoop::Clock::now() < until) {
    last_frame_s = loop.now_s();
    loop.submit(vx(0.1), last_frame_s);
    std::this_thread::sleep_for(20ms);
  }
  std::this_thread::sleep_for(400ms);
  EXPECT_EQ(loop.halt_reason(), HaltReason::watchdog);
  loop.stop();

  const auto entries = sink.entries();
  const auto moving =
      std::count_if(entries.begin(), entries.end(), [](const auto& e) { return e.command.valid; });
  EXPECT_GT(moving, 5);
  // The first halt after the last frame: not before the watchdog, and in time.
  const RecordingSink::Entry* halt = nullptr;
  for (const auto& e : entries) {
    if (e.command.time_s > last_frame_s && !e.command.valid) {
      halt = &e;
      break;
    }
  }
  ASSERT_NE(halt, nullptr);
  const double decided_s = halt->command.time_s - last_frame_s;
  const double arrived_s = loop.to_loop_time(halt->received) - last_frame_s;
  std::printf("watchdog: halt decided %.1f ms, arrived at the sink %.1f ms after the last frame\n",
              decided_s * 1e3, arrived_s * 1e3);
  RecordProperty("watchdog_latency_ms", std::to_string(arrived_s * 1e3));
  EXPECT_GE(decided_s, 0.1 - 1e-9);
  // Exactly within 100 ms + one period of the loop's clock; generous slack on top for the
  // scheduler of a loaded two-core machine.
  EXPECT_LE(arrived_s, 0.1 + loop.period_s() + 0.1);
  // After the halt, nothing moves any more.
  for (const auto& e : entries) {
    if (e.command.time_s >= halt->command.time_s) {
      EXPECT_FALSE(e.command.valid);
      EXPECT_EQ(e.command.twist, Vector6d::Zero());
    }
  }
}

TEST(ControlLoop, AThrowingSinkDoesNotStopTheOthers) {
  RecordingSink good;
  ThrowingSink bad;
  {
    ControlLoop loop(LimitsConfig{}, {bad, good}, 200.0);
    std::this_thread::sleep_for(100ms);
    loop.stop();
    ASSERT_FALSE(loop.sink_errors().empty());
    EXPECT_EQ(loop.sink_errors().front(), "throwing: link down");
  }
  EXPECT_GE(good.entries().size(), 3u);
  EXPECT_EQ(good.stop_calls(), 1);
}

// The producer asks for four times the speed limit: every command the loop sends is within
// the speed and acceleration limits, and the arm moves no faster than the limit.
TEST(ControlLoop, DrivesTheSimulatedArmWithinTheSpeedLimit) {
  const LimitsConfig limits;  // 0.25 m/s, 1 m/s^2
  SimArmSink arm(SimArm(ArmKinematics::rv6s(), SimArm::rv6s_home()), limits);
  RecordingSink commands;
  const Eigen::Vector3d start = arm.tool_pose().translation();
  double started_s = 0, ended_s = 0, period_s = 0;
  {
    ControlLoop loop(limits, {arm, commands}, 100.0);
    period_s = loop.period_s();
    loop.set_enabled(true);
    started_s = loop.now_s();
    const auto until = ControlLoop::Clock::now() + 400ms;
    while (ControlLoop::Clock::now() < until) {
      loop.submit(vx(1.0), loop.now_s());
      std::this_thread::sleep_for(10ms);
    }
    ended_s = loop.now_s();
    loop.stop();
  }
  const auto sent = commands.entries();
  double last_v = 0, peak_v = 0;
  for (const auto& e : sent) {
    const double v = e.command.twist.head<3>().norm();
    EXPECT_LE(v, limits.linear_speed + 1e-12) << e.command.sequence;
    EXPECT_LE(v - last_v, limits.linear_accel * period_s + 1e-12) << e.command.sequence;
    last_v = v;
    peak_v = std::max(peak_v, v);
  }
  EXPECT_GT(peak_v, 0.1);  // it did move, toward the limit
  const Eigen::Vector3d moved = arm.tool_pose().translation() - start;
  // At most the limit for the time it ran; less the ramp and any watchdog halt of a busy machine.
  EXPECT_GT(moved.x(), 0.005);
  EXPECT_LE(moved.x(), limits.linear_speed * (ended_s - started_s + 0.1) + 1e-6);
  EXPECT_LT(std::hypot(moved.y(), moved.z()), 1e-3);
  const std::size_t taken = arm.commands();
  std::this_thread::sleep_for(30ms);
  EXPECT_EQ(arm.commands(), taken);  // stopped: nothing more arrives
}

TEST(ControlLoop, RejectsABadRate) {
  RecordingSink sink;
  try {
    ControlLoop loop(LimitsConfig{}, {sink}, 0.0);
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "rate_hz = 0: must be a number in (0, 1000]");
  }
}

}  // namespace
}  // namespace markerservo
