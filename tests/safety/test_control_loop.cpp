#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

#include "markerservo/core/error.hpp"
#include "markerservo/robot/sim_arm_sink.hpp"
#include "markerservo/safety/control_loop.hpp"
#include "markerservo/sinks/udp_sink.hpp"
#include "markerservo/source/frame_source.hpp"
#include "support/recording_sink.hpp"

namespace markerservo {
namespace {

using namespace std::chrono_literals;

using test::RecordingSink;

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
  ControlLoop loop(LimitsSettings{}, {a, b}, 100.0);
  EXPECT_DOUBLE_EQ(loop.period_s(), 0.01);
  std::this_thread::sleep_for(300ms);
  loop.stop();
  loop.stop();  // idempotent
  const auto ea = a.entries();
  ASSERT_GE(ea.size(), 10u);  // 30 expected; a loaded machine may skip ticks, never burst
  ASSERT_LE(ea.size(), 40u);
  // Increasing numbers, each sink's own thread taking the newest command when it wakes; on
  // a loaded machine a thread woken late skips a number (never an older command after a
  // newer one).
  for (std::size_t i = 0; i < ea.size(); ++i) {
    if (i > 0) {
      EXPECT_GT(ea[i].command.sequence, ea[i - 1].command.sequence);
    }
    EXPECT_FALSE(ea[i].command.valid);  // nothing submitted, dead-man released
    EXPECT_EQ(ea[i].command.twist, Vector6d::Zero());
  }
  const auto eb = b.entries();
  ASSERT_GE(eb.size(), 10u);
  // Both end with the same final zero of stop().
  EXPECT_EQ(eb.back().command.sequence, ea.back().command.sequence);
  EXPECT_EQ(a.stop_calls(), 1);
  EXPECT_EQ(b.stop_calls(), 1);
  EXPECT_FALSE(loop.last_command().valid);
}

TEST(ControlLoop, WatchdogHaltsEverySinkWhenTheProducerHangs) {
  RecordingSink sink;
  LimitsSettings limits;  // watchdog 100 ms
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
    ControlLoop loop(LimitsSettings{}, {bad, good}, 200.0);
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
  const LimitsSettings limits;  // 0.25 m/s, 1 m/s^2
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
  // The acceleration between two commands the sink took, over the loop's time between them:
  // a sink busy when a command is due takes the newest one when it is free (on a loaded
  // machine the lane's thread once missed commands 12 to 19 at the start), so two commands it
  // took can lie several periods apart, and so may their speeds.
  double last_v = 0, last_t = 0, peak_v = 0;
  std::uint64_t last_sequence = 0;
  for (const auto& e : sent) {
    const double v = e.command.twist.head<3>().norm();
    EXPECT_LE(v, limits.linear_speed + 1e-12) << e.command.sequence;
    if (e.command.sequence > 0) {
      const double periods = static_cast<double>(e.command.sequence - last_sequence);
      EXPECT_LE(v - last_v, limits.linear_accel * period_s * periods + 1e-12)
          << "command " << e.command.sequence << " after " << last_sequence;
      EXPECT_LE(v - last_v, limits.linear_accel * (e.command.time_s - last_t) + 1e-9)
          << "command " << e.command.sequence << " after " << last_sequence;
    }
    last_v = v;
    last_t = e.command.time_s;
    last_sequence = e.command.sequence;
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

// The scene's clock: each frame runs the periods before its time, however long the wall
// clock took between frames, so the watchdog never sees the rendering time.
TEST(ControlLoop, ASimulatedClockRunsThePeriodsBeforeEachFrame) {
  RecordingSink sink;
  ControlLoop loop(LimitsSettings{}, {sink}, 100.0, ControlLoop::LoopClock::simulated);
  loop.set_enabled(true);
  std::this_thread::sleep_for(50ms);
  EXPECT_TRUE(sink.entries().empty()) << "no thread ticks on its own";
  for (int i = 0; i < 6; ++i) {
    loop.submit(vx(0.05), i / 30.0);
    EXPECT_DOUBLE_EQ(loop.now_s(), i / 30.0);
    std::this_thread::sleep_for(i == 3 ? 250ms : 0ms);  // a slow frame: longer than the watchdog
  }
  const auto e = sink.entries();
  // Periods at 0, 0.01, ..., 0.16: those before the last frame at 5/30 s.
  ASSERT_EQ(e.size(), 17u);
  for (std::size_t k = 0; k < e.size(); ++k) {
    EXPECT_NEAR(e[k].command.time_s, 0.01 * static_cast<double>(k), 1e-12);
    EXPECT_EQ(e[k].command.sequence, k);
    EXPECT_TRUE(e[k].command.valid) << "period " << k << " halted";
  }
  EXPECT_THROW(loop.submit(vx(0.05), 0.1), Error);  // before the last frame
  loop.stop();
  EXPECT_FALSE(sink.entries().back().command.valid);
  EXPECT_EQ(sink.stop_calls(), 1);
}

TEST(ControlLoop, RejectsABadRate) {
  RecordingSink sink;
  try {
    ControlLoop loop(LimitsSettings{}, {sink}, 0.0);
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "rate_hz = 0: must be a number in (0, 1000]");
  }
}

/// A camera whose frames are `age` old when handed out, as a driver that buffers them.
class BufferingCamera final : public FrameSource {
  using Clock = std::chrono::steady_clock;

 public:
  explicit BufferingCamera(std::chrono::milliseconds age) : age_(age) {}
  std::optional<cv::Mat> next() override {
    captured_ = Clock::now() - age_;
    return cv::Mat(48, 64, CV_8UC3, cv::Scalar::all(0));
  }
  double fps() const override { return 30; }
  cv::Size size() const override { return {64, 48}; }
  std::string description() const override { return "buffering camera"; }
  std::optional<int> frame_count() const override { return std::nullopt; }
  Clock::time_point capture_time() const override { return captured_; }
  bool live() const override { return true; }

 private:
  std::chrono::milliseconds age_;
  Clock::time_point captured_;
};

/// A UDP socket on a free loopback port that collects the datagrams of a UdpSink.
class UdpReceiver {
 public:
  UdpReceiver() {
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t len = sizeof a;
    int buffer = 1 << 22;
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &buffer, sizeof buffer);
    if (::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
        ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len) != 0) {
      std::abort();
    }
    port_ = ntohs(a.sin_port);
  }
  ~UdpReceiver() { ::close(fd_); }
  UdpReceiver(const UdpReceiver&) = delete;
  UdpReceiver& operator=(const UdpReceiver&) = delete;
  [[nodiscard]] int port() const { return port_; }
  [[nodiscard]] std::vector<TwistCommand> drain() const {
    std::vector<TwistCommand> got;
    std::vector<std::uint8_t> bytes(2048);
    for (;;) {
      const ssize_t n = ::recv(fd_, bytes.data(), bytes.size(), MSG_DONTWAIT);
      if (n <= 0) return got;
      if (auto c = decode_twist({bytes.data(), static_cast<std::size_t>(n)})) got.push_back(*c);
    }
  }

 private:
  int fd_ = -1;
  int port_ = 0;
};

struct StaleCase {
  int age_ms;
  bool moves;
};

class FrameAge : public ::testing::TestWithParam<StaleCase> {};

// A camera that delivers frames steadily, 30 a second, but each one 300 ms old: the loop
// halts every sink (the simulated arm, a UDP receiver, a recording sink) although frames keep
// coming. The same camera with fresh frames moves them all, so the halt is the frames' age.
TEST_P(FrameAge, ACameraDeliveringOldFramesHaltsEverySink) {
  const StaleCase c = GetParam();
  SimArmSink arm(SimArm(ArmKinematics::rv6s(), SimArm::rv6s_home()), LimitsSettings{});
  UdpReceiver receiver;
  UdpSinkSettings udp_config;
  udp_config.port = receiver.port();
  UdpSink udp(udp_config);
  RecordingSink recording;
  const Eigen::Vector3d start = arm.tool_pose().translation();
  BufferingCamera camera{std::chrono::milliseconds(c.age_ms)};
  LimitsSettings limits;  // watchdog 100 ms
  {
    ControlLoop loop(limits, {arm, udp, recording}, 100.0);
    loop.set_enabled(true);
    const auto until = ControlLoop::Clock::now() + 500ms;
    while (ControlLoop::Clock::now() < until) {
      ASSERT_TRUE(camera.next().has_value());
      loop.submit(vx(0.05), camera.capture_time());
      std::this_thread::sleep_for(33ms);
    }
    if (!c.moves) {
      EXPECT_EQ(loop.halt_reason(), HaltReason::watchdog);
    }
    loop.stop();
  }
  const auto entries = recording.entries();
  ASSERT_GE(entries.size(), 10u);
  const auto valid =
      std::count_if(entries.begin(), entries.end(), [](const auto& e) { return e.command.valid; });
  const std::vector<TwistCommand> datagrams = receiver.drain();
  ASSERT_GE(datagrams.size(), 10u);
  const auto valid_udp = std::count_if(datagrams.begin(), datagrams.end(),
                                       [](const TwistCommand& t) { return t.valid; });
  const double moved = (arm.tool_pose().translation() - start).norm();
  if (c.moves) {
    // A loaded machine may miss a frame now and then; most commands still move.
    EXPECT_GT(valid, static_cast<long>(entries.size() / 2));
    EXPECT_GT(valid_udp, static_cast<long>(datagrams.size() / 2));
    EXPECT_GT(moved, 0.005);
  } else {
    EXPECT_EQ(valid, 0);
    EXPECT_EQ(valid_udp, 0);
    EXPECT_LT(moved, 1e-9);
  }
}

std::string age_name(const ::testing::TestParamInfo<StaleCase>& p) {
  return "aged_" + std::to_string(p.param.age_ms) + "ms";
}

INSTANTIATE_TEST_SUITE_P(Camera, FrameAge,
                         ::testing::Values(StaleCase{0, true}, StaleCase{300, false}), age_name);

// A camera that starts buffering: fresh frames, then frames 300 ms old. The halt does not
// wait for the watchdog to run out after the last fresh frame's time: the first old frame
// is already too old, so the next tick halts.
TEST(ControlLoop, HaltsAtTheNextTickWhenFramesTurnOld) {
  RecordingSink sink;
  ControlLoop loop(LimitsSettings{}, {sink}, 100.0);
  loop.set_enabled(true);
  BufferingCamera fresh{0ms}, buffering{300ms};
  auto until = ControlLoop::Clock::now() + 300ms;
  while (ControlLoop::Clock::now() < until) {
    ASSERT_TRUE(fresh.next().has_value());
    loop.submit(vx(0.05), fresh.capture_time());
    std::this_thread::sleep_for(33ms);
  }
  const auto switched = ControlLoop::Clock::now();
  until = switched + 300ms;
  while (ControlLoop::Clock::now() < until) {
    ASSERT_TRUE(buffering.next().has_value());
    loop.submit(vx(0.05), buffering.capture_time());
    std::this_thread::sleep_for(33ms);
  }
  loop.stop();
  const auto e = sink.entries();
  EXPECT_TRUE(std::any_of(e.begin(), e.end(),
                          [&](const auto& x) { return x.command.valid && x.received < switched; }));
  const auto halt = std::find_if(e.begin(), e.end(), [&](const RecordingSink::Entry& x) {
    return x.received > switched && !x.command.valid;
  });
  ASSERT_NE(halt, e.end());
  const double after_s = std::chrono::duration<double>(halt->received - switched).count();
  std::printf("frame age: halt at the sink %.1f ms after the first 300 ms old frame\n",
              after_s * 1e3);
  RecordProperty("stale_frame_halt_ms", std::to_string(after_s * 1e3));
  // One period on an idle machine; slack for a loaded one, still below the watchdog's 100 ms
  // that a hand-over time would have needed (plus the 33 ms frame gap).
  EXPECT_LE(after_s, loop.period_s() + 0.05);
  for (const auto& x : e) {
    if (x.received > halt->received) {
      EXPECT_FALSE(x.command.valid);
    }
  }
}

/// A sink whose send() takes `delay` every time, as a network link that blocks.
class SlowSink final : public Sink {
 public:
  explicit SlowSink(std::chrono::milliseconds delay) : delay_(delay) {}
  [[nodiscard]] std::string name() const override { return "slow"; }
  void send(const TwistCommand& command) override {
    std::this_thread::sleep_for(delay_);
    inner_.send(command);
  }
  void stop() override { inner_.stop(); }
  [[nodiscard]] std::vector<RecordingSink::Entry> entries() const { return inner_.entries(); }

 private:
  std::chrono::milliseconds delay_;
  RecordingSink inner_;
};

// A sink that needs 150 ms per send at a 100 Hz loop: the other sink still gets a command
// about every period, and the watchdog's zero in time; the slow one gets the newest command
// each time it is free, the zero too, and its slow sends are counted and timed.
TEST(ControlLoop, ASlowSinkHoldsUpNeitherTheOthersNorTheirHalt) {
  SlowSink slow(150ms);
  RecordingSink fast;
  ControlLoop loop(LimitsSettings{}, {slow, fast}, 100.0);
  loop.set_enabled(true);
  const auto until = ControlLoop::Clock::now() + 400ms;
  double last_frame_s = 0;
  while (ControlLoop::Clock::now() < until) {
    last_frame_s = loop.now_s();
    loop.submit(vx(0.1), last_frame_s);
    std::this_thread::sleep_for(10ms);
  }
  std::this_thread::sleep_for(500ms);  // the producer hangs: the watchdog halts
  EXPECT_EQ(loop.halt_reason(), HaltReason::watchdog);
  const std::vector<RecordingSink::Entry> before_stop = slow.entries();
  loop.stop();

  const auto e = fast.entries();
  // 90 periods in 0.9 s; a loaded machine may lose some, the slow sink's pace would be 6.
  EXPECT_GE(e.size(), 40u);
  double worst_gap_s = 0;
  for (std::size_t i = 1; i < e.size(); ++i) {
    EXPECT_GT(e[i].command.sequence, e[i - 1].command.sequence) << "fast sink, entry " << i;
    worst_gap_s = std::max(
        worst_gap_s, std::chrono::duration<double>(e[i].received - e[i - 1].received).count());
  }
  EXPECT_LT(worst_gap_s, 0.1);  // a 150 ms send on the same thread would show here
  const auto halt = std::find_if(e.begin(), e.end(), [&](const RecordingSink::Entry& x) {
    return x.command.time_s > last_frame_s && !x.command.valid;
  });
  ASSERT_NE(halt, e.end());
  const double arrived_s = loop.to_loop_time(halt->received) - last_frame_s;
  std::printf("slow sink: the fast sink's halt arrived %.1f ms after the last frame\n",
              arrived_s * 1e3);
  EXPECT_LE(arrived_s, 0.1 + loop.period_s() + 0.1);
  EXPECT_TRUE(std::any_of(e.begin(), e.end(), [](const auto& x) { return x.command.valid; }));

  // The slow sink: increasing sequence numbers with gaps, the halt before stop(), then the
  // final zero.
  const auto s = slow.entries();
  ASSERT_GE(s.size(), 3u);
  for (std::size_t i = 1; i < s.size(); ++i) {
    EXPECT_GT(s[i].command.sequence, s[i - 1].command.sequence);
  }
  EXPECT_TRUE(std::any_of(before_stop.begin(), before_stop.end(), [&](const auto& x) {
    return x.command.time_s > last_frame_s + 0.1 && !x.command.valid;
  }));
  EXPECT_FALSE(s.back().command.valid);
  EXPECT_EQ(s.back().command.sequence, e.back().command.sequence);  // both got the last zero

  const std::vector<SlowSends> report = loop.slow_sends();
  ASSERT_EQ(report.size(), 1u);
  EXPECT_EQ(report[0].sink, "slow");
  EXPECT_EQ(report[0].count, s.size());
  EXPECT_GE(report[0].worst_s, 0.15);
  EXPECT_GT(report[0].superseded, 0u);
}

// Sends over a quarter of the period are counted per sink; a sink that keeps up is not.
TEST(ControlLoop, CountsSendsLongerThanAQuarterOfThePeriod) {
  SlowSink slow(30ms);
  RecordingSink fast;
  ControlLoop loop(LimitsSettings{}, {fast, slow}, 10.0);  // period 100 ms: 30 ms is slow
  std::this_thread::sleep_for(350ms);
  loop.stop();
  const std::vector<SlowSends> report = loop.slow_sends();
  ASSERT_EQ(report.size(), 1u);
  EXPECT_EQ(report[0].sink, "slow");
  EXPECT_EQ(report[0].count, slow.entries().size());
  EXPECT_GE(report[0].worst_s, 0.03);
  EXPECT_EQ(report[0].superseded, 0u);  // 30 ms sends keep up with 100 ms ticks
}

// A sink whose send() takes 40 ms, fed a frame every 100 ms (so it is free when the frame's
// command comes): its send-included latency holds the 40 ms, capture -> command does not.
TEST(ControlLoop, LatencyToTheSentCommandIncludesTheSinksSend) {
  SlowSink slow(40ms);
  RecordingSink fast;
  ControlLoop loop(LimitsSettings{}, {slow, fast}, 100.0);
  loop.set_enabled(true);
  constexpr int kFrames = 8;
  for (int i = 0; i < kFrames; ++i) {
    loop.submit(vx(0.05), ControlLoop::Clock::now());
    std::this_thread::sleep_for(100ms);
  }
  loop.stop();
  const LoopLatency l = loop.latency();
  EXPECT_EQ(l.to_command.count + l.superseded, static_cast<std::uint64_t>(kFrames));
  EXPECT_EQ(l.superseded, 0u);  // a frame every 100 ms, a tick every 10 ms
  ASSERT_EQ(l.sinks.size(), 2u);
  EXPECT_EQ(l.sinks[0].sink, "slow");
  const LatencySummary& sent = l.sinks[0].to_sent;
  std::printf(
      "capture -> command: median %.1f ms, max %.1f ms; -> slow sink's send: median %.1f "
      "ms, min %.1f ms\n",
      l.to_command.median_ms, l.to_command.max_ms, sent.median_ms, sent.min_ms);
  EXPECT_EQ(sent.count, static_cast<std::uint64_t>(kFrames));
  EXPECT_GE(sent.min_ms, 40.0);  // every measured frame waited for a whole send
  EXPECT_GE(sent.median_ms - l.to_command.median_ms, 40.0 - 1.0);
  EXPECT_LT(l.to_command.median_ms, 40.0);  // at most a period plus the scheduler
  EXPECT_GE(l.to_command.min_ms, 0.0);
  // The fast sink's figure holds no 40 ms send: it runs on its own thread.
  EXPECT_EQ(l.sinks[1].to_sent.count, static_cast<std::uint64_t>(kFrames));
  EXPECT_LT(l.sinks[1].to_sent.median_ms, 40.0);
  EXPECT_GE(l.sinks[1].to_sent.min_ms, l.to_command.min_ms);
}

// Frames 60 ms old when submitted (a buffering camera) are at least 60 ms late, all of it
// before the submission; the watchdog (100 ms) still lets them move.
TEST(ControlLoop, LatencyCountsTheAgeOfAFrameAtItsSubmission) {
  RecordingSink sink;
  ControlLoop loop(LimitsSettings{}, {sink}, 100.0);
  loop.set_enabled(true);
  for (int i = 0; i < 10; ++i) {
    loop.submit(vx(0.05), ControlLoop::Clock::now() - 60ms);
    std::this_thread::sleep_for(30ms);
  }
  loop.stop();
  const LoopLatency l = loop.latency();
  EXPECT_EQ(l.to_command.count, 10u);
  EXPECT_GE(l.to_command.min_ms, 60.0);
  EXPECT_LT(l.submit_to_command.median_ms, 60.0);
  EXPECT_GE(l.to_command.median_ms, 60.0 + l.submit_to_command.min_ms);
  EXPECT_GE(l.sinks[0].to_sent.min_ms, 60.0);
  const std::vector<RecordingSink::Entry> got = sink.entries();
  EXPECT_TRUE(std::any_of(got.begin(), got.end(), [](const auto& e) { return e.command.valid; }));
}

// At 1 Hz, five frames submitted between two ticks: the tick measures the last of them, the
// four before it are counted as superseded; a frame submitted just before stop() is too.
TEST(ControlLoop, FramesNoTickUsedAreCountedNotMeasured) {
  RecordingSink sink;
  ControlLoop loop(LimitsSettings{}, {sink}, 1.0);  // the first tick at once, then every 1 s
  const auto deadline = ControlLoop::Clock::now() + 5s;
  while (sink.entries().empty() && ControlLoop::Clock::now() < deadline) {
    std::this_thread::sleep_for(1ms);
  }
  const std::uint64_t first = loop.last_command().sequence;
  for (int i = 0; i < 5; ++i) loop.submit(vx(0.01), ControlLoop::Clock::now());
  while (loop.last_command().sequence == first && ControlLoop::Clock::now() < deadline) {
    std::this_thread::sleep_for(1ms);
  }
  LoopLatency l = loop.latency();
  EXPECT_EQ(l.to_command.count, 1u);
  EXPECT_EQ(l.superseded, 4u);
  EXPECT_GT(l.to_command.median_ms, 100.0);  // it waited most of the second for its tick
  loop.submit(vx(0.01), ControlLoop::Clock::now());
  loop.stop();  // long before the next tick
  l = loop.latency();
  EXPECT_EQ(l.to_command.count, 1u);
  EXPECT_EQ(l.superseded, 5u);
  EXPECT_EQ(l.sinks[0].to_sent.count, 1u);
}

TEST(ControlLoop, OnTheScenesClockNothingIsMeasured) {
  RecordingSink sink;
  ControlLoop loop(LimitsSettings{}, {sink}, 100.0, ControlLoop::LoopClock::simulated);
  for (int i = 0; i < 10; ++i) loop.submit(vx(0.01), i / 30.0);
  loop.stop();
  const LoopLatency l = loop.latency();
  EXPECT_EQ(l.to_command.count, 0u);
  EXPECT_TRUE(l.sinks.empty());
  EXPECT_TRUE(std::isnan(loop.recent_latency_ms()));
}

}  // namespace
}  // namespace markerservo
