// The enabling device: its hold-to-run logic on events, and the device's thread driving a real
// control loop from struct input_event records written into a pipe (this machine has no
// /dev/uinput; the uinput test runs where there is one).
#include <fcntl.h>
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <libevdev/libevdev-uinput.h>
#include <libevdev/libevdev.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <deque>
#include <filesystem>
#include <mutex>
#include <thread>
#include <vector>

#include "markerservo/core/error.hpp"
#include "markerservo/safety/control_loop.hpp"
#include "markerservo/safety/enabling_device.hpp"
#include "support/error_of.hpp"
#include "support/recording_sink.hpp"

namespace markerservo {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

input_event key(unsigned code, int value) {
  input_event e{};
  e.type = EV_KEY;
  e.code = static_cast<std::uint16_t>(code);
  e.value = value;
  return e;
}

input_event syn(unsigned code) {
  input_event e{};
  e.type = EV_SYN;
  e.code = static_cast<std::uint16_t>(code);
  return e;
}

TEST(EnablingKey, APressEnablesAndItsReleaseHalts) {
  EnablingKey k(BTN_TRIGGER);
  EXPECT_FALSE(k.held());
  k.feed(key(BTN_TRIGGER, 1));
  EXPECT_TRUE(k.held());
  k.feed(syn(SYN_REPORT));
  k.feed(key(BTN_THUMB, 0));  // another button leaves it alone
  EXPECT_TRUE(k.held());
  k.feed(key(BTN_TRIGGER, 2));  // auto-repeat while held
  EXPECT_TRUE(k.held());
  k.feed(key(BTN_TRIGGER, 0));
  EXPECT_FALSE(k.held());
  EXPECT_EQ(k.state(), EnableKeyState::released);
}

TEST(EnablingKey, AKeyAlreadyDownAtTheStartDoesNotEnableUntilPressedAfresh) {
  EnablingKey k(KEY_B);
  for (int i = 0; i < 5; ++i) {
    k.feed(key(KEY_B, 2));  // the keyboard repeats a key held since before the start
    k.feed(syn(SYN_REPORT));
    EXPECT_FALSE(k.held());
  }
  k.feed(key(KEY_B, 0));
  EXPECT_FALSE(k.held());
  k.feed(key(KEY_B, 1));
  EXPECT_TRUE(k.held());
}

TEST(EnablingKey, DroppedEventsHaltAndTheRestOfTheirFrameIsIgnored) {
  EnablingKey k(BTN_TRIGGER);
  k.feed(key(BTN_TRIGGER, 1));
  ASSERT_TRUE(k.held());
  k.feed(syn(SYN_DROPPED));
  EXPECT_FALSE(k.held());
  EXPECT_EQ(k.state(), EnableKeyState::dropped);
  k.feed(key(BTN_TRIGGER, 1));  // before the SYN_REPORT: part of the lost picture
  EXPECT_FALSE(k.held());
  k.feed(syn(SYN_REPORT));
  k.feed(key(BTN_TRIGGER, 2));
  EXPECT_FALSE(k.held());
  k.feed(key(BTN_TRIGGER, 1));  // a fresh press after the drop
  EXPECT_TRUE(k.held());
}

TEST(EnablingKey, AFailureHaltsAndOnlyAFreshPressEnablesAgain) {
  EnablingKey k(BTN_TRIGGER);
  k.feed(key(BTN_TRIGGER, 1));
  k.fail();
  EXPECT_FALSE(k.held());
  EXPECT_EQ(k.state(), EnableKeyState::failed);
  k.feed(key(BTN_TRIGGER, 2));
  EXPECT_FALSE(k.held());
  k.feed(key(BTN_TRIGGER, 1));
  EXPECT_TRUE(k.held());
}

TEST(EnablingKey, NamesResolveThroughLibevdevAndAnUnknownNameIsAnErrorNamingIt) {
  EXPECT_EQ(enable_key_code("BTN_TRIGGER"), static_cast<unsigned>(BTN_TRIGGER));
  EXPECT_EQ(enable_key_code("KEY_B"), static_cast<unsigned>(KEY_B));
  EXPECT_EQ(enable_key_name(BTN_TRIGGER), "BTN_TRIGGER");
  for (const char* bad : {"BTN_NOPE", "ABS_X", "b", ""}) {
    EXPECT_EQ(test::error_of([&] { (void)enable_key_code(bad); }),
              fmt::format("{}: not a key or button name of "
                          "linux/input-event-codes.h (e.g. BTN_TRIGGER, BTN_SOUTH, KEY_B; "
                          "`evtest` shows a device's codes)",
                          bad));
  }
}

using test::RecordingSink;

/// A 100 Hz control loop fed a fresh twist every 5 ms, so only the dead-man halts it.
struct Rig {
  RecordingSink sink;
  ControlLoop loop{LimitsSettings{}, {sink}, 100.0};
  std::atomic<bool> done{false};
  std::thread producer{[this] {
    Vector6d t = Vector6d::Zero();
    t[0] = 0.05;
    while (!done) {
      loop.submit(t, loop.now_s());
      std::this_thread::sleep_for(5ms);
    }
  }};
  ~Rig() {
    done = true;
    producer.join();
    loop.stop();
  }
  /// Waits up to 3 s (a loaded machine) for the loop's last command to be `valid`.
  bool becomes(bool valid) {
    const auto until = Clock::now() + 3s;
    while (Clock::now() < until) {
      if (loop.last_command().valid == valid) return true;
      std::this_thread::sleep_for(2ms);
    }
    return false;
  }
  /// True when no command in the next `d` is valid.
  bool stays_halted(std::chrono::milliseconds d) {
    const auto until = Clock::now() + d;
    while (Clock::now() < until) {
      if (loop.last_command().valid) return false;
      std::this_thread::sleep_for(2ms);
    }
    return true;
  }
};

/// Pipes handed to the device one after the other; -1 when none is queued.
class Pipes {
 public:
  /// A new pipe whose read end the device gets at its next open; returns the write end.
  int queue() {
    int fds[2];
    EXPECT_EQ(::pipe2(fds, O_CLOEXEC), 0);
    const std::lock_guard lock(mutex_);
    readers_.push_back(fds[0]);
    return fds[1];
  }
  /// Queues another descriptor as it is (e.g. one whose read() fails).
  void queue_fd(int fd) {
    const std::lock_guard lock(mutex_);
    readers_.push_back(fd);
  }
  std::function<int()> opener() {
    return [this] {
      const std::lock_guard lock(mutex_);
      if (readers_.empty()) return -1;
      const int fd = readers_.front();
      readers_.pop_front();
      return fd;
    };
  }

 private:
  std::mutex mutex_;
  std::deque<int> readers_;
};

void write_event(int fd, const input_event& e) {
  ASSERT_EQ(::write(fd, &e, sizeof e), static_cast<ssize_t>(sizeof e));
  const input_event r = syn(SYN_REPORT);
  ASSERT_EQ(::write(fd, &r, sizeof r), static_cast<ssize_t>(sizeof r));
}

// A long renewal period and lease: only an immediate revocation halts within the tolerance.
constexpr EnablingDeviceOptions kSlowRenewal{2.0, 1.0, 0.05};

TEST(EnablingDevice, MovesWhileHeldAndHaltsAtTheNextPeriodAfterTheRelease) {
  Rig rig;
  Pipes pipes;
  const int w = pipes.queue();
  EnablingDevice device(pipes.opener(), BTN_TRIGGER, rig.loop, kSlowRenewal);
  EXPECT_TRUE(rig.stays_halted(100ms)) << "enabled before any press";
  write_event(w, key(BTN_TRIGGER, 1));
  ASSERT_TRUE(rig.becomes(true));
  EXPECT_EQ(device.status().state, EnableKeyState::held);
  std::this_thread::sleep_for(100ms);
  const auto released = Clock::now();
  write_event(w, key(BTN_TRIGGER, 0));
  ASSERT_TRUE(rig.becomes(false));
  std::this_thread::sleep_for(100ms);
  // The first halted command after the release, and nothing valid after it.
  const auto entries = rig.sink.entries();
  std::optional<Clock::time_point> first_zero;
  for (const auto& e : entries) {
    if (e.received <= released) continue;
    if (!e.command.valid && !first_zero) first_zero = e.received;
    if (first_zero) {
      EXPECT_FALSE(e.command.valid) << "moved again after the release";
    }
  }
  ASSERT_TRUE(first_zero.has_value());
  const double latency_ms =
      std::chrono::duration<double, std::milli>(*first_zero - released).count();
  std::printf("release -> first zero command: %.1f ms\n", latency_ms);
  // One period is 10 ms; the rest is the scheduler of a loaded machine. The lease would
  // have lasted 2 s.
  EXPECT_LT(latency_ms, 150.0);
  EXPECT_EQ(rig.loop.halt_reason(), HaltReason::disabled);
  close(w);
}

TEST(EnablingDevice, KeepsMovingWhileHeldLongerThanOneLease) {
  Rig rig;
  Pipes pipes;
  const int w = pipes.queue();
  EnablingDevice device(pipes.opener(), BTN_TRIGGER, rig.loop, {0.15, 0.03, 0.05});
  write_event(w, key(BTN_TRIGGER, 1));
  ASSERT_TRUE(rig.becomes(true));
  const auto from = Clock::now();
  std::this_thread::sleep_for(600ms);  // four leases, no event: the thread renews
  int halted = 0;
  for (const auto& e : rig.sink.entries()) {
    if (e.received > from && !e.command.valid) ++halted;
  }
  EXPECT_EQ(halted, 0);
  close(w);
}

TEST(EnablingDevice, AKeyDownAtTheStartRepeatingDoesNotEnable) {
  Rig rig;
  Pipes pipes;
  const int w = pipes.queue();
  EnablingDevice device(pipes.opener(), KEY_B, rig.loop, kSlowRenewal);
  for (int i = 0; i < 10; ++i) {
    write_event(w, key(KEY_B, 2));
    std::this_thread::sleep_for(20ms);
  }
  EXPECT_TRUE(rig.stays_halted(100ms));
  write_event(w, key(KEY_B, 0));
  write_event(w, key(KEY_B, 1));
  EXPECT_TRUE(rig.becomes(true)) << "a fresh press enables";
  close(w);
}

TEST(EnablingDevice, EndOfStreamAndReadErrorsHaltUntilAFreshPressAfterRecovery) {
  Rig rig;
  Pipes pipes;
  const int w1 = pipes.queue();
  EnablingDevice device(pipes.opener(), BTN_TRIGGER, rig.loop, kSlowRenewal);
  write_event(w1, key(BTN_TRIGGER, 1));
  ASSERT_TRUE(rig.becomes(true));
  ::close(w1);  // end of stream while held (an unplugged pedal)
  ASSERT_TRUE(rig.becomes(false));
  EXPECT_EQ(device.status().state, EnableKeyState::failed);
  EXPECT_EQ(device.status().last_error, "end of the event stream");
  EXPECT_TRUE(rig.stays_halted(200ms));
  // It comes back as a descriptor whose read() fails: a read error, halted still.
  const int dir = ::open(std::filesystem::temp_directory_path().c_str(), O_RDONLY | O_CLOEXEC);
  ASSERT_GE(dir, 0);
  pipes.queue_fd(dir);
  const auto until = Clock::now() + 3s;
  while (device.status().failures < 2 && Clock::now() < until) std::this_thread::sleep_for(5ms);
  EXPECT_EQ(device.status().failures, 2u);
  EXPECT_NE(device.status().last_error.find("read error: Is a directory"), std::string::npos)
      << device.status().last_error;
  EXPECT_TRUE(rig.stays_halted(100ms));
  // Back for good, the key still down (repeating): not enabled until pressed afresh.
  const int w2 = pipes.queue();
  while (device.status().reopens < 2 && Clock::now() < until + 3s) {
    std::this_thread::sleep_for(5ms);
  }
  ASSERT_TRUE(device.status().open);
  write_event(w2, key(BTN_TRIGGER, 2));
  EXPECT_TRUE(rig.stays_halted(150ms));
  write_event(w2, key(BTN_TRIGGER, 1));
  EXPECT_TRUE(rig.becomes(true));
  close(w2);
}

TEST(EnablingDevice, APathThatIsNotAnEvdevDeviceIsAnErrorNamingIt) {
  Rig rig;
  const std::string dir = std::filesystem::temp_directory_path().string();
  const std::string err = test::error_of([&] { EnablingDevice d(dir, BTN_TRIGGER, rig.loop); });
  EXPECT_EQ(err.rfind(dir + ": not an evdev input device (", 0), 0u) << err;
  // A device that cannot be used is a run-time failure (exit 1), not bad usage.
  EXPECT_THROW({ EnablingDevice d(dir, BTN_TRIGGER, rig.loop); }, Failure);
  const std::string missing =
      test::error_of([&] { EnablingDevice d("/dev/input/event-none", BTN_TRIGGER, rig.loop); });
  EXPECT_EQ(missing, "/dev/input/event-none: cannot open it: No such file or directory");
}

// A real evdev device through uinput: grabbed, read by libevdev, halted when unplugged.
TEST(EnablingDevice, AUinputButtonEnablesWhileHeld) {
  if (::access("/dev/uinput", W_OK) != 0) GTEST_SKIP() << "no writable /dev/uinput here";
  libevdev* proto = libevdev_new();
  libevdev_set_name(proto, "markerservo test pedal");
  libevdev_enable_event_type(proto, EV_KEY);
  libevdev_enable_event_code(proto, EV_KEY, BTN_TRIGGER, nullptr);
  libevdev_uinput* ui = nullptr;
  ASSERT_EQ(libevdev_uinput_create_from_device(proto, LIBEVDEV_UINPUT_OPEN_MANAGED, &ui), 0);
  const std::string node = libevdev_uinput_get_devnode(ui);
  std::this_thread::sleep_for(200ms);  // udev makes the node accessible
  Rig rig;
  {
    EnablingDevice device(node, BTN_TRIGGER, rig.loop, kSlowRenewal);
    EXPECT_TRUE(rig.stays_halted(100ms));
    libevdev_uinput_write_event(ui, EV_KEY, BTN_TRIGGER, 1);
    libevdev_uinput_write_event(ui, EV_SYN, SYN_REPORT, 0);
    EXPECT_TRUE(rig.becomes(true));
    libevdev_uinput_write_event(ui, EV_KEY, BTN_TRIGGER, 0);
    libevdev_uinput_write_event(ui, EV_SYN, SYN_REPORT, 0);
    EXPECT_TRUE(rig.becomes(false));
    libevdev_uinput_write_event(ui, EV_KEY, BTN_TRIGGER, 1);
    libevdev_uinput_write_event(ui, EV_SYN, SYN_REPORT, 0);
    EXPECT_TRUE(rig.becomes(true));
    libevdev_uinput_destroy(ui);  // unplugged while held
    EXPECT_TRUE(rig.becomes(false));
    EXPECT_EQ(device.status().state, EnableKeyState::failed);
  }
  libevdev_free(proto);
}

}  // namespace
}  // namespace markerservo
