#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cstring>
#include <fstream>
#include <optional>
#include <random>
#include <thread>

#include "markerservo/core/error.hpp"
#include "markerservo/sinks/spnav_protocol.hpp"
#include "markerservo/sinks/spnav_server.hpp"
#include "sink_test_util.hpp"
// clang-format off
// Last: libspnav's header includes X11's Xlib.h, whose macros (Success, None ...) break Eigen.
#include <spnav.h>
// clang-format on

namespace markerservo {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

SpnavServer make_server(const std::string& path) {
  return SpnavServer(SpnavSinkSettings{path, 350}, LimitsSettings{});  // 0.25 m/s, 0.5 rad/s
}

TwistCommand command(std::uint64_t seq, double t, Vector6d twist, bool valid = true) {
  TwistCommand c;
  c.sequence = seq;
  c.time_s = t;
  c.valid = valid;
  c.twist = twist;
  return c;
}

Vector6d twist_of(double vx, double vy, double vz, double wx, double wy, double wz) {
  Vector6d t;
  t << vx, vy, vz, wx, wy, wz;
  return t;
}

/// The next libspnav event, waiting at most `timeout`; type 0 when none came.
spnav_event next_event(std::chrono::milliseconds timeout = 5000ms) {
  spnav_event e{};
  pollfd p{spnav_fd(), POLLIN, 0};
  if (::poll(&p, 1, static_cast<int>(timeout.count())) <= 0) return e;
  if (spnav_wait_event(&e) == 0) e.type = 0;
  return e;
}

void expect_motion(const spnav_event& e, std::array<int, 6> xyz, unsigned period) {
  ASSERT_EQ(e.type, SPNAV_EVENT_MOTION);
  EXPECT_EQ((std::array<int, 6>{e.motion.x, e.motion.y, e.motion.z, e.motion.rx, e.motion.ry,
                                e.motion.rz}),
            xyz);
  EXPECT_EQ(e.motion.period, period);
}

/// A raw client socket connected to `path` (-1 on failure).
int connect_raw(const std::string& path) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  std::strncpy(a.sun_path, path.c_str(), sizeof a.sun_path - 1);
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

bool write_word(int fd, std::int32_t w) { return ::write(fd, &w, sizeof w) == sizeof w; }

/// Waits (generously) until `done` holds.
template <class F>
bool eventually(F done, std::chrono::milliseconds timeout = 10s) {
  const auto deadline = Clock::now() + timeout;
  while (!done()) {
    if (Clock::now() > deadline) return false;
    std::this_thread::sleep_for(2ms);
  }
  return true;
}

/// Reads everything until the server closes the connection; false after `timeout`.
bool reads_until_closed(int fd, std::chrono::milliseconds timeout = 10s) {
  const auto deadline = Clock::now() + timeout;
  char buffer[4096];
  for (;;) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    pollfd p{fd, POLLIN, 0};
    if (left.count() <= 0 || ::poll(&p, 1, static_cast<int>(left.count())) <= 0) return false;
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n == 0 || (n < 0 && errno == ECONNRESET)) return true;
    if (n < 0) return false;
  }
}

class SpnavServerTest : public ::testing::Test {
 protected:
  test::TempDir dir;
  std::string path = dir.file("spnav.sock");
  void SetUp() override { ::setenv("SPNAV_SOCKET", path.c_str(), 1); }
};

TEST_F(SpnavServerTest, LibspnavClientNegotiatesAndReadsMotionAndButtons) {
  SpnavServer server = make_server(path);
  EXPECT_EQ(server.name(), "spnav:" + path);
  ASSERT_EQ(spnav_open(), 0);
  EXPECT_EQ(spnav_protocol(), 1);
  char name[64] = "";
  EXPECT_EQ(spnav_dev_name(name, sizeof name), static_cast<int>(std::strlen(spnav::kDeviceName)));
  EXPECT_STREQ(name, spnav::kDeviceName);
  EXPECT_EQ(spnav_dev_axes(), 6);
  EXPECT_EQ(spnav_dev_buttons(), 2);
  EXPECT_EQ(spnav_dev_type(), SPNAV_DEV_SNAV);
  unsigned vendor = 0, product = 0;
  EXPECT_EQ(spnav_dev_usbid(&vendor, &product), -1);  // not a USB device
  EXPECT_EQ(spnav_client_name("markerservo test"), 0);
  EXPECT_EQ(spnav_evmask(SPNAV_EVMASK_MOTION | SPNAV_EVMASK_BUTTON), 0);
  EXPECT_EQ(server.clients(), 1u);

  // Robot frame half speed forward, a fifth left, a tenth up; rotations likewise.
  server.send(command(0, 1.0, twist_of(0.125, -0.05, 0.025, 0.1, -0.25, 0.5)));
  expect_motion(next_event(), {70, 35, 175, 175, 350, 70}, 0);
  server.send(command(1, 1.02, twist_of(0, 0, -0.25, 0, 0, 0)));
  expect_motion(next_event(), {0, -350, 0, 0, 0, 0}, 20);

  server.send_button(1, true);
  spnav_event e = next_event();
  ASSERT_EQ(e.type, SPNAV_EVENT_BUTTON);
  EXPECT_EQ(e.button.bnum, 1);
  EXPECT_EQ(e.button.press, 1);
  server.send_button(1, false);
  e = next_event();
  ASSERT_EQ(e.type, SPNAV_EVENT_BUTTON);
  EXPECT_EQ(e.button.bnum, 1);
  EXPECT_EQ(e.button.press, 0);

  // Back to rest: one zero motion, then silence; an invalid command counts as zero.
  server.send(command(2, 1.04, Vector6d::Zero()));
  expect_motion(next_event(), {0, 0, 0, 0, 0, 0}, 20);
  server.send(command(3, 1.06, Vector6d::Zero()));
  server.send(command(4, 1.08, twist_of(0.25, 0, 0, 0, 0, 0), false));
  EXPECT_EQ(next_event(300ms).type, 0);
  server.send(command(5, 1.10, twist_of(0.25, 0, 0, 0, 0, 0)));
  expect_motion(next_event(), {0, 0, 350, 0, 0, 0}, 60);
  server.send(command(6, 1.12, twist_of(0.25, 0, 0, 0, 0, 0), false));
  expect_motion(next_event(), {0, 0, 0, 0, 0, 0}, 20);

  // stop(): a last zero motion, the connection closed, the socket file gone.
  server.send(command(7, 1.14, twist_of(0, 0.25, 0, 0, 0, 0)));
  expect_motion(next_event(), {-350, 0, 0, 0, 0, 0}, 20);
  server.stop();
  expect_motion(next_event(), {0, 0, 0, 0, 0, 0}, 0);
  EXPECT_EQ(next_event().type, 0);
  EXPECT_FALSE(std::filesystem::exists(path));
  server.stop();  // idempotent
  server.send(command(8, 1.16, twist_of(0.25, 0, 0, 0, 0, 0)));
  EXPECT_EQ(spnav_close(), 0);
}

TEST_F(SpnavServerTest, SensitivityScalesTheMotionOfThatClient) {
  SpnavServer server = make_server(path);
  ASSERT_EQ(spnav_open(), 0);
  // libspnav 1.0 sends the low half of the double (0.0f for 2.0), which is refused; later
  // versions send 2.0f, which is taken. Either way the motion must match the answer.
  const int r = spnav_sensitivity(2.0);
  const int scale = r == 0 ? 2 : 1;
  server.send(command(0, 0, twist_of(0.125, 0, 0, 0, 0, 0)));
  expect_motion(next_event(), {0, 0, 175 * scale, 0, 0, 0}, 0);
  spnav_close();

  // A raw protocol-1 client that sends a proper float gets it.
  const int fd = connect_raw(path);
  ASSERT_GE(fd, 0);
  ASSERT_TRUE(write_word(fd, 0x7faa5501));
  std::int32_t echo = 0;
  ASSERT_EQ(::read(fd, &echo, 4), 4);
  EXPECT_EQ(echo, 0x7faa5501);
  std::array<std::int32_t, 8> q{spnav::kRequestTag | spnav::kSetSens,
                                std::bit_cast<std::int32_t>(0.5f)};
  ASSERT_EQ(::write(fd, q.data(), 32), 32);
  std::array<std::int32_t, 8> answer{};
  ASSERT_EQ(::read(fd, answer.data(), 32), 32);
  EXPECT_EQ(answer[0], q[0]);
  EXPECT_EQ(answer[7], 0);
  server.send(command(1, 0.01, twist_of(0.25, 0, 0, 0, 0, 0)));
  std::array<std::int32_t, 8> ev{};
  ASSERT_EQ(::read(fd, ev.data(), 32), 32);
  EXPECT_EQ(ev, (std::array<std::int32_t, 8>{0, 0, 0, 175, 0, 0, 0, 10}));
  ::close(fd);
}

/// The next 32-byte event on a raw socket, waiting at most `timeout`.
std::optional<std::array<std::int32_t, 8>> raw_event(int fd, std::chrono::milliseconds timeout) {
  pollfd p{fd, POLLIN, 0};
  if (::poll(&p, 1, static_cast<int>(timeout.count())) <= 0) return std::nullopt;
  std::array<std::int32_t, 8> e{};
  if (::recv(fd, e.data(), 32, MSG_WAITALL) != 32) return std::nullopt;
  return e;
}

TEST_F(SpnavServerTest, Protocol0ClientsGetEventsAfterASensitivityOrWithoutAHandshake) {
  SpnavServer server = make_server(path);
  // An old client that starts with a float sensitivity is protocol 0 at once.
  const int old_client = connect_raw(path);
  ASSERT_GE(old_client, 0);
  ASSERT_TRUE(write_word(old_client, std::bit_cast<std::int32_t>(2.0f)));
  // One that sends nothing is taken for protocol 0 after a second.
  const int silent = connect_raw(path);
  ASSERT_GE(silent, 0);
  ASSERT_TRUE(eventually([&] { return server.clients() == 2; }));
  const auto t0 = Clock::now();
  std::optional<std::array<std::int32_t, 8>> got_old, got_silent;
  for (int i = 0; (!got_old || !got_silent) && Clock::now() - t0 < 10s; ++i) {
    server.send(command(static_cast<std::uint64_t>(i), 0.02 * i, twist_of(0, 0, 0.025, 0, 0, 0)));
    if (!got_old) got_old = raw_event(old_client, 20ms);
    if (!got_silent) got_silent = raw_event(silent, 20ms);
  }
  ASSERT_TRUE(got_old.has_value());
  ASSERT_TRUE(got_silent.has_value());
  EXPECT_GE(Clock::now() - t0, 500ms);  // the silent one had to wait for its deadline
  EXPECT_EQ((*got_old)[0], 0);
  EXPECT_EQ((*got_old)[2], 70);  // y, doubled by the sensitivity
  EXPECT_EQ((*got_silent)[0], 0);
  EXPECT_EQ((*got_silent)[2], 35);
  ::close(old_client);
  ::close(silent);
}

TEST_F(SpnavServerTest, SeveralLibspnavProgramsAtOnce) {
  SpnavServer server = make_server(path);
  std::vector<std::unique_ptr<test::Child>> programs;
  for (int i = 0; i < 2; ++i) {
    programs.push_back(
        std::make_unique<test::Child>(MARKERSERVO_SPNAV_PRINT, std::vector<std::string>{"3", "10"},
                                      std::vector<std::string>{"SPNAV_SOCKET=" + path}));
    ASSERT_TRUE(programs.back()->started());
  }
  for (auto& p : programs) {
    EXPECT_EQ(p->line(), "protocol 1");
    EXPECT_EQ(p->line(), std::string("device ") + spnav::kDeviceName);
    EXPECT_EQ(p->line(), "axes 6");
    EXPECT_EQ(p->line(), "buttons 2");  // its queries are done: motion cannot interleave
  }
  EXPECT_EQ(server.clients(), 2u);
  server.send(command(0, 0.0, twist_of(0, 0, 0, 0, 0, 0.05)));
  server.send(command(1, 0.01, twist_of(0, 0, 0, 0, 0, -0.05)));
  server.send_button(0, true);
  for (auto& p : programs) {
    EXPECT_EQ(p->line(), "motion 0 0 0 0 35 0 0");
    EXPECT_EQ(p->line(), "motion 0 0 0 0 -35 0 10");
    EXPECT_EQ(p->line(), "button 0 press");
    EXPECT_EQ(p->wait(), 0);
  }
  EXPECT_TRUE(eventually([&] { return server.clients() == 0; }));
  EXPECT_EQ(server.dropped(), 0u);
}

TEST_F(SpnavServerTest, StalledGarbageAndVanishingClientsBlockNeitherSendNorTheGoodClient) {
  SpnavServer server = make_server(path);
  ASSERT_EQ(spnav_open(), 0);
  ASSERT_EQ(spnav_protocol(), 1);

  // Stalled: a proper handshake, then never reads.
  const int stalled = connect_raw(path);
  ASSERT_GE(stalled, 0);
  ASSERT_TRUE(write_word(stalled, 0x7faa5501));
  // Protocol breaker: a handshake, then a request without the tag.
  const int breaker = connect_raw(path);
  ASSERT_GE(breaker, 0);
  ASSERT_TRUE(write_word(breaker, 0x7faa5501));
  const std::vector<std::uint8_t> junk(32, 0x5a);
  ASSERT_EQ(::write(breaker, junk.data(), junk.size()), 32);
  // Garbage: random bytes from the first one on, never reading.
  const int garbage = connect_raw(path);
  ASSERT_GE(garbage, 0);
  std::atomic<bool> done{false};
  std::thread flooder([&] {
    std::mt19937 rng{7};
    std::vector<std::uint8_t> bytes(1024);
    while (!done) {
      for (auto& b : bytes) b = static_cast<std::uint8_t>(rng());
      if (::send(garbage, bytes.data(), bytes.size(), MSG_NOSIGNAL | MSG_DONTWAIT) < 0 &&
          errno != EAGAIN) {
        break;
      }
      std::this_thread::sleep_for(1ms);
    }
  });
  // Vanishing: clients that connect, shake hands and hang up, again and again.
  std::thread vanisher([&] {
    while (!done) {
      const int fd = connect_raw(path);
      if (fd >= 0) {
        write_word(fd, 0x7faa5501);
        ::close(fd);
      }
      std::this_thread::sleep_for(5ms);
    }
  });
  ASSERT_TRUE(eventually([&] { return server.dropped() >= 1; }));  // the breaker

  // The good client reads on its own thread; motion z carries a counter 1..300.
  constexpr int kSends = 1000;
  std::atomic<int> received{0};
  std::atomic<bool> in_order{true};
  std::thread good([&] {
    int expected = 1;
    while (received < kSends) {
      const spnav_event e = next_event(10s);
      if (e.type != SPNAV_EVENT_MOTION) break;
      if (e.motion.z != expected) in_order = false;
      expected = expected % 300 + 1;
      ++received;
    }
  });
  std::vector<double> ms;
  for (int i = 0; i < kSends; ++i) {
    const double vz = 0.25 * (i % 300 + 1) / 350.0;
    const auto t0 = Clock::now();
    server.send(command(static_cast<std::uint64_t>(i), i * 0.0015, twist_of(vz, 0, 0, 0, 0, 0)));
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    std::this_thread::sleep_for(1500us);
  }
  good.join();
  done = true;
  flooder.join();
  vanisher.join();

  std::sort(ms.begin(), ms.end());
  const double median = ms[ms.size() / 2], p99 = ms[ms.size() * 99 / 100], max = ms.back();
  std::printf(
      "send() with stalled, garbage and vanishing clients: median %.3f ms, p99 %.3f ms, "
      "max %.3f ms over %d sends\n",
      median, p99, max, kSends);
  RecordProperty("send_median_ms", std::to_string(median));
  RecordProperty("send_max_ms", std::to_string(max));
  EXPECT_LT(median, 1.0);
  EXPECT_LT(max, 50.0);  // generous for a loaded machine; typically well under 1 ms
  EXPECT_EQ(received.load(), kSends);
  EXPECT_TRUE(in_order.load());
  // The stalled and the garbage client were dropped; the good one is still there.
  EXPECT_GE(server.dropped(), 3u);
  EXPECT_TRUE(reads_until_closed(stalled));
  EXPECT_TRUE(reads_until_closed(breaker));
  EXPECT_TRUE(reads_until_closed(garbage));
  EXPECT_GT(server.accepted(), 10u);
  EXPECT_TRUE(eventually([&] { return server.clients() == 1; }));
  server.send(command(kSends, 1.9985, twist_of(0, 0, 0, 0, 0, 0.5)));
  expect_motion(next_event(), {0, 0, 0, 0, 350, 0}, 500);
  ::close(stalled);
  ::close(breaker);
  ::close(garbage);
  spnav_close();
}

TEST_F(SpnavServerTest, SocketIsTheOwnersOnlyWhateverTheUmask) {
  const mode_t old = ::umask(0);
  SpnavServer server = make_server(path);
  ::umask(old);
  struct stat st {};
  ASSERT_EQ(::stat(path.c_str(), &st), 0);
  EXPECT_TRUE(S_ISSOCK(st.st_mode));
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  EXPECT_EQ(st.st_uid, ::getuid());
}

std::string error_of(const std::string& path) {
  try {
    SpnavServer s = make_server(path);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST_F(SpnavServerTest, RefusesAFileALiveServerAndALongPathButReplacesAStaleSocket) {
  { std::ofstream(dir.file("file")) << "not a socket"; }
  EXPECT_EQ(error_of(dir.file("file")),
            "sinks.spnav.socket = " + dir.file("file") +
                ": exists and is not a socket; remove it or choose another path");
  {
    SpnavServer live = make_server(path);
    EXPECT_EQ(error_of(path),
              "sinks.spnav.socket = " + path + ": another server is listening there");
  }
  const std::string long_path = "/tmp/" + std::string(110, 'x');
  EXPECT_EQ(error_of(long_path),
            "sinks.spnav.socket = " + long_path + ": must be a path of 1 to 107 bytes");
  EXPECT_EQ(
      error_of(dir.file("no/such/dir.sock"))
          .rfind("sinks.spnav.socket = " + dir.file("no/such/dir.sock") + ": cannot bind: ", 0),
      0u);
  // A socket file left by a crashed run.
  const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  std::strncpy(a.sun_path, path.c_str(), sizeof a.sun_path - 1);
  ASSERT_EQ(::bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a), 0);
  ::close(fd);
  ASSERT_TRUE(std::filesystem::exists(path));
  SpnavServer server = make_server(path);
  ASSERT_EQ(spnav_open(), 0);
  EXPECT_EQ(spnav_protocol(), 1);
  spnav_close();
}

TEST_F(SpnavServerTest, ButtonNumbersAreChecked) {
  SpnavServer server = make_server(path);
  try {
    server.send_button(2, true);
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "button = 2: must be in [0, 1]");
  }
  EXPECT_THROW(server.send_button(-1, false), Error);
}

/// Restores an environment variable at the end of the scope.
class EnvGuard {
 public:
  explicit EnvGuard(const char* name) : name_(name) {
    if (const char* v = std::getenv(name)) old_ = v;
  }
  ~EnvGuard() {
    if (old_) {
      ::setenv(name_, old_->c_str(), 1);
    } else {
      ::unsetenv(name_);
    }
  }
  EnvGuard(const EnvGuard&) = delete;
  EnvGuard& operator=(const EnvGuard&) = delete;

 private:
  const char* name_;
  std::optional<std::string> old_;
};

unsigned mode_of(const std::string& path) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) return 0;
  return st.st_mode & 07777;
}

std::string private_dir_error(const std::string& dir) {
  try {
    ensure_private_directory(dir, "sinks.spnav.socket = auto");
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

std::string refusal(const std::string& dir, const std::string& what) {
  return "sinks.spnav.socket = auto: " + dir + " " + what +
         "; it must be a directory (not a symbolic link) owned by uid " +
         std::to_string(::getuid()) +
         " with mode 0700, so that no other user can reach or replace the socket: remove it, "
         "or set XDG_RUNTIME_DIR or sinks.spnav.socket";
}

TEST(SpnavSocketPath, AutoIsInTheRuntimeDirectoryElseInAPrivateDirectory) {
  const EnvGuard xdg("XDG_RUNTIME_DIR"), tmp("TMPDIR");
  ::setenv("XDG_RUNTIME_DIR", "/run/user/4242", 1);
  EXPECT_EQ(resolve_spnav_socket("auto"), "/run/user/4242/markerservo-spnav.sock");
  ::unsetenv("XDG_RUNTIME_DIR");
  ::unsetenv("TMPDIR");
  const std::string uid = std::to_string(::getuid());
  EXPECT_EQ(resolve_spnav_socket("auto"), "/tmp/markerservo-" + uid + "/spnav.sock");
  ::setenv("TMPDIR", "/var/tmp/", 1);
  EXPECT_EQ(resolve_spnav_socket("auto"), "/var/tmp/markerservo-" + uid + "/spnav.sock");
  EXPECT_EQ(resolve_spnav_socket("/var/run/x.sock"), "/var/run/x.sock");
}

// Without XDG_RUNTIME_DIR the socket lives in a directory only its owner can enter; the
// server creates it 0700 whatever the umask, and the socket file goes at stop.
TEST(SpnavSocketPath, AutoWithoutRuntimeDirectoryCreatesAPrivateDirectoryAndCleansUp) {
  const EnvGuard xdg("XDG_RUNTIME_DIR"), tmp("TMPDIR");
  const test::TempDir base;
  ::unsetenv("XDG_RUNTIME_DIR");
  ::setenv("TMPDIR", base.file("").c_str(), 1);
  const std::string dir = base.file("markerservo-" + std::to_string(::getuid()));
  const mode_t umask = ::umask(0);  // the most permissive umask must not leak into the mode
  std::optional<SpnavServer> server;
  server.emplace(SpnavSinkSettings{"auto", 350}, LimitsSettings{});
  ::umask(umask);
  EXPECT_EQ(server->path(), dir + "/spnav.sock");
  EXPECT_EQ(server->name(), "spnav:" + dir + "/spnav.sock");
  EXPECT_EQ(mode_of(dir), 0700u);
  struct stat st {};
  ASSERT_EQ(::lstat(dir.c_str(), &st), 0);
  EXPECT_TRUE(S_ISDIR(st.st_mode));
  EXPECT_EQ(st.st_uid, ::getuid());
  ASSERT_EQ(::lstat(server->path().c_str(), &st), 0);
  EXPECT_TRUE(S_ISSOCK(st.st_mode));
  const int fd = connect_raw(server->path());
  EXPECT_GE(fd, 0);
  if (fd >= 0) ::close(fd);
  server->stop();
  EXPECT_FALSE(std::filesystem::exists(dir + "/spnav.sock"));
  EXPECT_TRUE(std::filesystem::is_directory(dir));  // kept, and reused by the next run
  server.reset();
  server.emplace(SpnavSinkSettings{"auto", 350}, LimitsSettings{});
  EXPECT_TRUE(std::filesystem::exists(dir + "/spnav.sock"));
}

TEST(SpnavSocketPath, APrivateDirectoryThatIsNotPrivateIsRefused) {
  const test::TempDir base;
  // Fresh: created 0700.
  const std::string fresh = base.file("fresh");
  EXPECT_EQ(private_dir_error(fresh), "no error");
  EXPECT_EQ(mode_of(fresh), 0700u);
  EXPECT_EQ(private_dir_error(fresh), "no error");  // and accepted again as it is
  // Readable by others.
  const std::string open_dir = base.file("open");
  ASSERT_EQ(::mkdir(open_dir.c_str(), 0700), 0);
  ASSERT_EQ(::chmod(open_dir.c_str(), 0755), 0);
  EXPECT_EQ(private_dir_error(open_dir), refusal(open_dir, "has mode 0755"));
  EXPECT_EQ(mode_of(open_dir), 0755u);  // refused, not repaired
  // A symbolic link to a private directory, as another user would plant one to a directory
  // of theirs.
  const std::string link = base.file("link");
  ASSERT_EQ(::symlink(fresh.c_str(), link.c_str()), 0);
  EXPECT_EQ(private_dir_error(link), refusal(link, "is a symbolic link"));
  // A file.
  const std::string file = base.file("file");
  std::ofstream(file) << "x";
  EXPECT_EQ(private_dir_error(file), refusal(file, "is not a directory"));
  // Owned by someone else (only root can make one).
  if (::getuid() == 0) {
    const std::string foreign = base.file("foreign");
    ASSERT_EQ(::mkdir(foreign.c_str(), 0700), 0);
    ASSERT_EQ(::chown(foreign.c_str(), 65534, 65534), 0);
    EXPECT_EQ(private_dir_error(foreign), refusal(foreign, "is owned by uid 65534"));
  }
  // A missing parent is not created.
  const std::string orphan = base.file("no/such");
  EXPECT_EQ(private_dir_error(orphan).rfind(
                "sinks.spnav.socket = auto: " + orphan + " cannot be created: ", 0),
            0u)
      << private_dir_error(orphan);
}

// The server refuses to bind where the private directory is not private.
TEST(SpnavSocketPath, TheServerRefusesAnUnsafeDirectory) {
  const EnvGuard xdg("XDG_RUNTIME_DIR"), tmp("TMPDIR");
  const test::TempDir base, elsewhere;
  ::unsetenv("XDG_RUNTIME_DIR");
  ::setenv("TMPDIR", base.file("").c_str(), 1);
  const std::string dir = base.file("markerservo-" + std::to_string(::getuid()));
  ASSERT_EQ(::symlink(elsewhere.file("").c_str(), dir.c_str()), 0);
  try {
    SpnavServer server(SpnavSinkSettings{"auto", 350}, LimitsSettings{});
    FAIL() << "bound at " << server.path();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), refusal(dir, "is a symbolic link"));
  }
  EXPECT_FALSE(std::filesystem::exists(elsewhere.file("spnav.sock")));
}

}  // namespace
}  // namespace markerservo
