#include <dds/dds.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "markerservo/core/error.hpp"
#include "markerservo/safety/control_loop.hpp"
#include "markerservo/sinks/dds_sink.hpp"
#include "ros2_twist_stamped_copy.h"

extern char** environ;

namespace markerservo {
namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

// Cyclone on the loopback interface only, discovery by unicast to 127.0.0.1 (no multicast,
// which a container's lo may not route). The child processes inherit it.
constexpr const char* kLoopbackConfig =
    "<CycloneDDS><Domain id=\"any\"><General><Interfaces><NetworkInterface name=\"lo\"/>"
    "</Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery>"
    "<ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>30"
    "</MaxAutoParticipantIndex><Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery>"
    "</Domain></CycloneDDS>";

/// A domain id and a topic of this process alone: ctest runs each test in its own process,
/// possibly in parallel with others, and the pid keeps them apart twice over.
DdsSinkSettings test_config() {
  ::setenv("CYCLONEDDS_URI", kLoopbackConfig, 1);
  DdsSinkSettings c;
  c.domain_id = 1 + static_cast<int>(::getpid() % 230);
  c.topic = "/markerservo_test_" + std::to_string(::getpid()) + "/delta_twist_cmds";
  c.frame_id = "test_base";
  return c;
}

/// Waits for `done` with a deadline rather than sleeping a fixed time.
template <typename F>
bool wait_for(F done, std::chrono::seconds timeout = 30s) {
  const auto deadline = Clock::now() + timeout;
  while (!done()) {
    if (Clock::now() > deadline) return false;
    std::this_thread::sleep_for(5ms);
  }
  return true;
}

/// tests/sinks/dds_twist_listener as a child process, its output in a file.
class Listener {
 public:
  Listener(const DdsSink& sink, long count, double timeout_s, const std::string& mode) {
    static int serial = 0;
    out_ = std::filesystem::temp_directory_path() /
           ("markerservo_dds_" + std::to_string(::getpid()) + "_" + std::to_string(++serial));
    const std::vector<std::string> args{
        MARKERSERVO_DDS_LISTENER,  std::to_string(sink.config().domain_id),
        sink.dds_topic(),          std::to_string(count),
        std::to_string(timeout_s), mode};
    std::vector<char*> argv;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, out_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
    const int rc = posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    if (rc != 0) throw Error("cannot start " + args[0]);
  }

  ~Listener() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);  // our own child only
      ::waitpid(pid_, nullptr, 0);
    }
    std::error_code ignored;
    std::filesystem::remove(out_, ignored);
  }

  Listener(const Listener&) = delete;
  Listener& operator=(const Listener&) = delete;

  [[nodiscard]] std::string output() const {
    std::ifstream in(out_);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }

  /// True once the listener's readers matched the writer.
  [[nodiscard]] bool ready() const { return output().find("ready\n") != std::string::npos; }

  /// Waits for the listener to exit (deadline `timeout`); its exit code, -1 on timeout.
  int wait(std::chrono::seconds timeout = 60s) {
    int status = 0;
    const bool exited = wait_for(
        [&] {
          const pid_t r = ::waitpid(pid_, &status, WNOHANG);
          return r == pid_;
        },
        timeout);
    if (!exited) return -1;
    pid_ = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

  /// Lines starting with `kind` ("sample" or "raw"), split into fields after the kind.
  [[nodiscard]] std::vector<std::vector<std::string>> lines(const std::string& kind) const {
    std::vector<std::vector<std::string>> out;
    std::istringstream in(output());
    std::string line;
    while (std::getline(in, line)) {
      std::istringstream fields(line);
      std::string first;
      fields >> first;
      if (first != kind) continue;
      std::vector<std::string> f;
      for (std::string x; fields >> x;) f.push_back(x);
      out.push_back(f);
    }
    return out;
  }

 private:
  std::filesystem::path out_;
  pid_t pid_ = -1;
};

/// Command i of a test run: distinct values on every axis, valid.
TwistCommand command(std::uint64_t i, double rate_hz = 100.0) {
  TwistCommand c;
  c.sequence = i + 1;
  c.time_s = static_cast<double>(i) / rate_hz;
  c.valid = true;
  const double k = static_cast<double>(i + 1);
  c.twist << 1e-3 * k, -2e-3 * k, 0.125, 1e-4 * k, -0.5, 3e-4 * k;
  return c;
}

double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))];
}

/// Sends `command` and returns how long send() took [ms].
double timed_send(DdsSink& sink, const TwistCommand& c) {
  const auto t0 = Clock::now();
  sink.send(c);
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

/// Waits until both ends have matched, then sends zero twists (invalid commands) until the
/// listener's readers received one: a reader that has just matched may miss the first
/// samples (DDS volatile), and the listener ignores leading zeros. The number of warm-up
/// commands sent.
std::uint64_t connect(DdsSink& sink, Listener& listener) {
  EXPECT_TRUE(wait_for([&] { return sink.matched_readers() >= 2 && listener.ready(); }))
      << "no discovery within the deadline; listener said: " << listener.output();
  std::uint64_t sent = 0;
  EXPECT_TRUE(wait_for([&] {
    sink.send(TwistCommand{});
    ++sent;
    std::this_thread::sleep_for(5ms);
    return listener.output().find("synced\n") != std::string::npos;
  })) << listener.output();
  return sent;
}

TEST(DdsSink, TopicAndTypeNamesAreRos2s) {
  EXPECT_EQ(ros_topic_to_dds("/servo_node/delta_twist_cmds"), "rt/servo_node/delta_twist_cmds");
  EXPECT_EQ(ros_topic_to_dds("/cmd_vel"), "rt/cmd_vel");
  EXPECT_STREQ(ros_twist_stamped_type_name(), "geometry_msgs::msg::dds_::TwistStamped_");
  // The tests' own IDL copy gives the very same type name.
  EXPECT_STREQ(geometry_msgs_msg_dds__TwistStamped__desc.m_typename, ros_twist_stamped_type_name());
  EXPECT_TRUE(is_ros_topic_name("/a_1/b"));
  for (const char* bad : {"", "/", "a/b", "/a/", "//a", "/a//b", "/1a", "/a-b", "/a b", "~/a"}) {
    EXPECT_FALSE(is_ros_topic_name(bad)) << bad;
  }
  EXPECT_FALSE(is_ros_topic_name("/" + std::string(200, 'a')));
  try {
    static_cast<void>(ros_topic_to_dds("servo_node/delta_twist_cmds"));
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()),
              "topic = \"servo_node/delta_twist_cmds\": " + ros_topic_name_rule());
  }
}

TEST(DdsSink, ConstructorRejectsABadConfigByKey) {
  auto error_of = [](const DdsSinkSettings& c) -> std::string {
    try {
      DdsSink sink(c);
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  DdsSinkSettings c = test_config();
  c.domain_id = 233;
  EXPECT_EQ(error_of(c), "domain_id = 233: must be an integer in [0, 232]");
  c = test_config();
  c.rate_hz = 0.5;
  EXPECT_EQ(error_of(c), "rate_hz = 0.5: must be 0 (every command) or a number in [1, 1000]");
  c = test_config();
  c.frame_id = "";
  EXPECT_EQ(error_of(c), "frame_id = \"\": must be a non-empty text (the robot's base frame)");
  c = test_config();
  c.topic = "/a//b";
  EXPECT_EQ(error_of(c), "topic = \"/a//b\": " + ros_topic_name_rule());
}

TEST(DdsSink, NoSubscriberIsNotAnError) {
  DdsSink sink(test_config());
  EXPECT_EQ(sink.name(), "dds:" + sink.config().topic);
  EXPECT_EQ(sink.matched_readers(), 0);
  std::vector<double> ms;
  for (std::uint64_t i = 0; i < 200; ++i) ms.push_back(timed_send(sink, command(i)));
  DdsSink::Stats s = sink.stats();
  EXPECT_EQ(s.commands, 200u);
  EXPECT_EQ(s.published, 200u);
  EXPECT_EQ(s.failed, 0u);
  EXPECT_LT(percentile(ms, 0.5), 1.0);
  sink.stop();
  sink.stop();
  sink.send(command(200));  // after stop(): nothing
  s = sink.stats();
  EXPECT_EQ(s.commands, 200u);
  EXPECT_EQ(s.published, 201u);  // stop()'s last zero
  EXPECT_EQ(sink.matched_readers(), 0);
}

TEST(DdsSink, RateHzPublishesOnAScheduleAndHaltsAtOnce) {
  DdsSinkSettings c = test_config();
  c.rate_hz = 30;  // from a 100 Hz loop: 10 ms ticks do not divide 33.3 ms
  DdsSink sink(c);
  for (std::uint64_t i = 0; i < 300; ++i) sink.send(command(i));  // 3 s of commands
  EXPECT_EQ(sink.stats().published, 90u);
  EXPECT_EQ(sink.stats().skipped, 210u);
  // A halt goes out at the next command, not at the next slot; the halted stream then runs
  // at rate_hz again.
  TwistCommand halt = command(300);
  halt.valid = false;
  halt.twist.setZero();
  sink.send(halt);
  EXPECT_EQ(sink.stats().published, 91u);
  halt.time_s += 0.01;
  sink.send(halt);
  EXPECT_EQ(sink.stats().published, 91u);
  // A new run whose command clock starts again at 0 is published at once.
  sink.send(command(0));
  EXPECT_EQ(sink.stats().published, 92u);
}

TEST(DdsSink, AnotherProcessReceivesTwistStampedAsRos2SeesIt) {
  DdsSink sink(test_config());
  const int n = 100;
  Listener listener(sink, n + 1, 60, "normal");
  connect(sink, listener);
  const std::int64_t before_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                     std::chrono::system_clock::now().time_since_epoch())
                                     .count();
  for (int i = 0; i < n; ++i) {
    sink.send(command(static_cast<std::uint64_t>(i)));
    std::this_thread::sleep_for(2ms);
  }
  sink.stop();  // its last zero is sample n
  ASSERT_EQ(listener.wait(), 0) << listener.output();

  const auto samples = listener.lines("sample");
  const auto raws = listener.lines("raw");
  ASSERT_EQ(samples.size(), static_cast<std::size_t>(n + 1)) << listener.output();
  ASSERT_EQ(raws.size(), samples.size()) << listener.output();
  std::int64_t last_stamp = before_ns - 1;
  for (int i = 0; i <= n; ++i) {
    const auto& s = samples[static_cast<std::size_t>(i)];
    const auto& r = raws[static_cast<std::size_t>(i)];
    ASSERT_EQ(s.size(), 10u);
    ASSERT_EQ(r.size(), 11u) << "raw sample " << i << " malformed";
    const std::int64_t stamp = std::stoll(s[0]) * 1'000'000'000 + std::stoll(s[1]);
    EXPECT_GT(stamp, last_stamp) << "sample " << i;
    EXPECT_LT(std::stoul(s[1]), 1'000'000'000u);
    last_stamp = stamp;
    EXPECT_EQ(s[2], "test_base");
    const Vector6d expected =
        i < n ? command(static_cast<std::uint64_t>(i)).twist : Vector6d::Zero().eval();
    for (int k = 0; k < 6; ++k) {
      EXPECT_EQ(std::stod(s[3 + static_cast<std::size_t>(k)]), expected[k])
          << "sample " << i << " axis " << k;
    }
    // The bytes on the wire: CDR little-endian (XCDR1, encapsulation 0x0001), then sec,
    // nanosec, the string with its length and NUL, padding to 8, six doubles.
    EXPECT_EQ(r[0], "0001");
    const std::size_t body = 4 + 4 + 4 + sizeof("test_base");  // 21, padded to 24
    EXPECT_EQ(std::stoul(r[1]), 4 + (body + 7) / 8 * 8 + 6 * 8);
    for (std::size_t k = 2; k < 11; ++k) EXPECT_EQ(r[k], s[k - 2]) << "raw field " << k;
  }
  const std::int64_t after_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                    std::chrono::system_clock::now().time_since_epoch())
                                    .count();
  EXPECT_LT(last_stamp, after_ns);  // wall-clock stamps of this run
}

TEST(DdsSink, InvalidCommandsArePublishedAsZeroTwists) {
  DdsSink sink(test_config());
  Listener listener(sink, 3, 60, "normal");
  connect(sink, listener);
  sink.send(command(0));  // a valid one first: the listener skips leading zeros
  TwistCommand c = command(1);
  c.valid = false;  // with a non-zero twist: the sink must not trust it
  sink.send(c);
  c = command(2);
  c.twist[2] = std::numeric_limits<double>::quiet_NaN();  // never on the wire either
  sink.send(c);
  ASSERT_EQ(listener.wait(), 0) << listener.output();
  const auto samples = listener.lines("sample");
  ASSERT_EQ(samples.size(), 3u) << listener.output();
  EXPECT_EQ(std::stod(samples[0][3]), command(0).twist[0]);
  for (std::size_t k = 3; k < 9; ++k) {
    EXPECT_EQ(std::stod(samples[1][k]), 0.0);
    EXPECT_EQ(std::stod(samples[2][k]), 0.0);
  }
}

TEST(DdsSink, SubscribersComingAndGoingAreNotErrors) {
  DdsSink sink(test_config());
  std::uint64_t i = 0;
  std::uint64_t warmups = 0;
  {
    Listener first(sink, 20, 60, "normal");
    warmups += connect(sink, first);
    for (int k = 0; k < 20; ++k, ++i) sink.send(command(i));
    ASSERT_EQ(first.wait(), 0) << first.output();
    EXPECT_EQ(first.lines("sample").size(), 20u) << first.output();
  }
  // The reader left; the sink goes on publishing to nobody.
  EXPECT_TRUE(wait_for([&] { return sink.matched_readers() == 0; }));
  for (int k = 0; k < 50; ++k, ++i) sink.send(command(i));
  Listener second(sink, 10, 60, "normal");
  warmups += connect(sink, second);
  const std::uint64_t first_of_second = i;
  for (int k = 0; k < 10; ++k, ++i) sink.send(command(i));
  ASSERT_EQ(second.wait(), 0) << second.output();
  const auto samples = second.lines("sample");
  ASSERT_EQ(samples.size(), 10u);
  // Volatile: the late reader gets what was sent after it joined, nothing older.
  EXPECT_EQ(std::stod(samples[0][3]), command(first_of_second).twist[0]);
  EXPECT_EQ(sink.stats().failed, 0u);
  EXPECT_EQ(sink.stats().published, i + warmups);
}

/// A reliable keep-all reader whose history is full: Cyclone would make a reliable writer
/// wait up to max_blocking_time for room (in this process, on the writer's thread). With
/// the sink's zero max_blocking_time, send() returns at once and the sample is dropped for
/// that reader. Cyclone's default of 100 ms would make each send() take 100 ms.
TEST(DdsSink, AFullReaderInTheSameProcessDoesNotBlockSend) {
  DdsSink sink(test_config());
  const dds_entity_t participant = dds_create_participant(
      static_cast<dds_domainid_t>(sink.config().domain_id), nullptr, nullptr);
  ASSERT_GT(participant, 0);
  const dds_entity_t topic =
      dds_create_topic(participant, &geometry_msgs_msg_dds__TwistStamped__desc,
                       sink.dds_topic().c_str(), nullptr, nullptr);
  ASSERT_GT(topic, 0);
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_history(qos, DDS_HISTORY_KEEP_ALL, 0);
  dds_qset_resource_limits(qos, 1, DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
  const dds_entity_t reader = dds_create_reader(participant, topic, qos, nullptr);
  dds_delete_qos(qos);
  ASSERT_GT(reader, 0);
  ASSERT_TRUE(wait_for([&] { return sink.matched_readers() >= 1; }));

  std::vector<double> ms;
  for (std::uint64_t i = 0; i < 100; ++i) ms.push_back(timed_send(sink, command(i)));
  const double median = percentile(ms, 0.5);
  const double p90 = percentile(ms, 0.9);
  const double max = percentile(ms, 1.0);
  std::printf("send() with a full in-process reader: median %.3f ms, p90 %.3f ms, max %.3f ms\n",
              median, p90, max);
  EXPECT_LT(median, 1.0);
  EXPECT_LT(p90, 5.0);
  // The reader had room for the first sample; Cyclone reports the other 99 writes as timed
  // out (not delivered to every reader) and the sink counts them.
  EXPECT_EQ(sink.stats().published, 1u);
  EXPECT_EQ(sink.stats().failed, 99u);
  dds_delete(participant);
}

/// The same with a stalled reader in another process (its history full, never taken).
TEST(DdsSink, AStalledReaderInAnotherProcessDoesNotBlockSend) {
  DdsSink sink(test_config());
  Listener slow(sink, 0, 30, "slow");
  ASSERT_TRUE(wait_for([&] { return sink.matched_readers() >= 1 && slow.ready(); }))
      << slow.output();
  std::vector<double> ms;
  for (std::uint64_t i = 0; i < 500; ++i) {
    ms.push_back(timed_send(sink, command(i, 1000.0)));
    std::this_thread::sleep_for(1ms);
  }
  const double median = percentile(ms, 0.5);
  const double p90 = percentile(ms, 0.9);
  std::printf(
      "send() with a stalled reader in another process: median %.3f ms, p90 %.3f ms, "
      "max %.3f ms\n",
      median, p90, percentile(ms, 1.0));
  EXPECT_LT(median, 1.0);
  EXPECT_LT(p90, 5.0);
  EXPECT_EQ(sink.stats().failed, 0u);
  const auto t0 = Clock::now();
  sink.stop();  // waits at most 100 ms for the acknowledgement the stalled reader never sends
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - t0).count(), 2.0);
}

/// Publish-to-receive latency on loopback: the listener's wall clock at the take minus the
/// stamp the sink set just before writing. Printed; the bound is only a sanity check.
TEST(DdsSink, LatencyOnLoopback) {
  DdsSink sink(test_config());
  const int n = 1000;
  Listener listener(sink, n, 120, "normal");
  connect(sink, listener);
  std::vector<double> send_ms;
  for (int i = 0; i < n; ++i) {
    send_ms.push_back(timed_send(sink, command(static_cast<std::uint64_t>(i), 500.0)));
    std::this_thread::sleep_for(2ms);
  }
  ASSERT_EQ(listener.wait(), 0) << listener.output();
  const auto samples = listener.lines("sample");
  ASSERT_EQ(samples.size(), static_cast<std::size_t>(n));
  std::vector<double> latency_ms;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    EXPECT_EQ(std::stod(samples[i][3]), command(i).twist[0]);
    latency_ms.push_back(std::stod(samples[i][9]) * 1e-6);
  }
  const double median = percentile(latency_ms, 0.5);
  const double p90 = percentile(latency_ms, 0.9);
  std::printf("latency over %d messages on loopback: median %.3f ms, p90 %.3f ms, max %.3f ms\n", n,
              median, p90, percentile(latency_ms, 1.0));
  std::printf("send(): median %.3f ms, p90 %.3f ms, max %.3f ms\n", percentile(send_ms, 0.5),
              percentile(send_ms, 0.9), percentile(send_ms, 1.0));
  RecordProperty("latency_median_ms", std::to_string(median));
  RecordProperty("latency_p90_ms", std::to_string(p90));
  EXPECT_GT(percentile(latency_ms, 0.0), 0.0);  // the same clock on both ends
  EXPECT_LT(median, 100.0);
}

/// The sink as the control loop drives it: one sample per 10 ms tick from the loop's thread,
/// the safety filter's ramp, a last zero from ControlLoop::stop().
TEST(DdsSink, DrivenByTheControlLoop) {
  DdsSink sink(test_config());
  const int n = 40;  // the ramp reaches the limit at the 25th
  Listener listener(sink, n, 60, "normal");
  connect(sink, listener);
  LimitsSettings limits;
  // A feeder descheduled on a loaded machine must not read as a stalled camera here (the
  // watchdog would halt, and the ramp start again): the watchdog has its own tests.
  limits.watchdog_ms = 2000;
  const double start_s =
      std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch())
          .count();  // the samples' clock
  {
    ControlLoop loop(limits, {sink}, 100.0);
    loop.set_enabled(true);
    Vector6d twist = Vector6d::Zero();
    twist[0] = 1.0;  // [m/s], four times limits.linear_speed
    // Until the listener has its n samples (or the deadline), feeding fresh frames.
    const bool got_all = wait_for([&] {
      loop.submit(twist, loop.now_s());
      return listener.lines("sample").size() >= static_cast<std::size_t>(n);
    });
    EXPECT_TRUE(got_all) << listener.output();
    loop.stop();
    EXPECT_TRUE(loop.sink_errors().empty());
  }
  ASSERT_EQ(listener.wait(), 0) << listener.output();
  const auto samples = listener.lines("sample");
  ASSERT_EQ(samples.size(), static_cast<std::size_t>(n));
  std::vector<double> gaps_ms;
  double last_vx = 0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const double vx = std::stod(samples[i][3]);
    const double t1 = std::stod(samples[i][0]) + 1e-9 * std::stod(samples[i][1]);
    // Never more than the time since the loop started allows.
    EXPECT_LE(vx, limits.linear_accel * (t1 - start_s + 0.01) + 1e-12) << "sample " << i;
    double gap_s = 0.01;
    if (i > 0) {
      const double t0 = std::stod(samples[i - 1][0]) + 1e-9 * std::stod(samples[i - 1][1]);
      gap_s = t1 - t0;
      gaps_ms.push_back(gap_s * 1e3);
    }
    // The acceleration ramp toward the speed limit: never faster than the limits, never a
    // step of more than one period's acceleration between samples a tick apart. A loaded
    // reader can lose a sample, as a ROS 2 subscriber can (the writer keeps the last 10, and
    // overwrites one not yet acknowledged): then the step spans the ticks between the two
    // it received, and the time between them bounds it, give or take a tick's jitter.
    EXPECT_GE(vx, last_vx);
    EXPECT_LE(vx, limits.linear_speed + 1e-12);
    const double allowed_s = gap_s < 0.015 ? 0.01 : gap_s + 0.01;
    // The reader matched after the first samples went out (they are volatile) when the first
    // it received is not the first tick's.
    if (i > 0) {
      EXPECT_LE(vx - last_vx, limits.linear_accel * allowed_s + 1e-12)
          << "sample " << i << ", " << gap_s * 1e3 << " ms after the one before";
    }
    last_vx = vx;
    for (std::size_t k = 4; k < 9; ++k) EXPECT_EQ(std::stod(samples[i][k]), 0.0);
  }
  EXPECT_DOUBLE_EQ(last_vx, limits.linear_speed);  // the limit is what binds
  // One per 10 ms tick (the median, so that a descheduled tick does not fail the test).
  EXPECT_NEAR(percentile(gaps_ms, 0.5), 10.0, 3.0);
}

}  // namespace
}  // namespace markerservo
