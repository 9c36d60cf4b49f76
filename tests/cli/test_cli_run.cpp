// `markerservo run` through the real program: the twist CSV, the sinks, the errors.
#include <arpa/inet.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <optional>
#include <regex>
#include <span>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "markerservo/sinks/udp_sink.hpp"
#include "markerservo/synth/synth_source.hpp"
#include "run_cli.hpp"
#include "support/mjpeg_server.hpp"
#include "support/temp_dir.hpp"
#include "udp_receiver.hpp"

namespace {

namespace fs = std::filesystem;
using markerservo::test::read_text;
using markerservo::test::run_cli;
using markerservo::test::temp_dir;

std::vector<std::vector<std::string>> read_csv(const fs::path& path) {
  std::ifstream in(path);
  std::vector<std::vector<std::string>> rows;
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    rows.push_back(cells);
  }
  return rows;
}

// The axes scenario moves the board right first (peak +12 cm at about 2.5 s): the twist is
// +vx, and little else.
TEST(CliRun, WritesTheTwistCsvWithTheProductsSigns) {
  const fs::path csv = temp_dir("cli_run") / "twist.csv";
  const auto r =
      run_cli("run --input synth:axes:clean --frames 80 --headless --csv " + csv.string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("armed at frame 0"), std::string::npos) << r.output;
  const auto rows = read_csv(csv);
  ASSERT_EQ(rows.size(), 81u);
  ASSERT_GE(rows[0].size(), 8u);
  const std::vector<std::string> head(rows[0].begin(), rows[0].begin() + 8);
  EXPECT_EQ(head, (std::vector<std::string>{"frame", "valid", "vx", "vy", "vz", "wx", "wy", "wz"}));
  double max_vx = 0, max_other = 0;
  // Arming averages frames 0..9 (servo.arm_frames): the command starts at frame 9.
  for (std::size_t k = 1; k < rows.size(); ++k) {
    EXPECT_EQ(rows[k][1], k >= 10 ? "1" : "0") << "frame " << rows[k][0];
    max_vx = std::max(max_vx, std::stod(rows[k][2]));
    for (int c : {3, 4}) max_other = std::max(max_other, std::abs(std::stod(rows[k][c])));
  }
  EXPECT_GT(max_vx, 0.06);  // 12 cm less the 1 cm dead zone, at 1/s
  EXPECT_LT(max_other, 0.2 * max_vx);
}

// The whole chain to a UDP receiver: safety-filtered, numbered, within the limits, moving
// along +x.
TEST(CliRun, SendsThroughTheSafetyLayerToAUdpReceiver) {
  markerservo::test::UdpReceiver udp;
  const int port = udp.port;

  // Paced at the footage's 30 fps, so the 100 Hz loop sends a known number of commands
  // (about 270) however fast the machine renders; unpaced, an idle machine finished in
  // 0.2 s and sent fewer than 20.
  const auto r = run_cli("run --input " + markerservo::test::test_footage() +
                         " --frames 80 --headless --pace realtime --enable --sink udp:127.0.0.1:" +
                         std::to_string(port));
  ASSERT_EQ(r.code, 0) << r.output;
  std::vector<markerservo::TwistCommand> got;
  for (const auto& c : udp.drain()) {
    ASSERT_TRUE(c.has_value());
    got.push_back(*c);
  }
  ASSERT_GT(got.size(), 20u) << r.output;
  double max_vx = 0;
  for (std::size_t k = 0; k < got.size(); ++k) {
    if (k > 0) {
      EXPECT_GT(got[k].sequence, got[k - 1].sequence);
    }
    EXPECT_LE(got[k].twist.head<3>().norm(), 0.25 + 1e-9);
    EXPECT_LE(got[k].twist.tail<3>().norm(), 0.5 + 1e-9);
    if (!got[k].valid) {
      EXPECT_EQ(got[k].twist, markerservo::Vector6d::Zero());
    }
    max_vx = std::max(max_vx, got[k].twist[0]);
  }
  EXPECT_GT(max_vx, 0.03);
  EXPECT_FALSE(got.back().valid);  // the last command is the stop

  // The latency lines: every one of the 80 frames measured or superseded, finite figures in
  // order, and the send to the socket no earlier than the command.
  std::smatch m;
  const std::regex command_line(
      R"(run: latency capture->command: median ([0-9.]+) ms, p95 ([0-9.]+) ms, max ([0-9.]+) )"
      R"(ms over ([0-9]+) frames \(([0-9]+) superseded, waiting for the tick: median ([0-9.]+) ms\))");
  ASSERT_TRUE(std::regex_search(r.output, m, command_line)) << r.output;
  const double median = std::stod(m[1]), p95 = std::stod(m[2]), max = std::stod(m[3]);
  EXPECT_EQ(std::stoi(m[4]) + std::stoi(m[5]), 80) << r.output;
  EXPECT_GE(std::stoi(m[4]), 40) << r.output;
  EXPECT_LE(median, p95);
  EXPECT_LE(p95, max);
  EXPECT_LT(max, 1000.0) << r.output;  // a frame that old would have been halted long before
  EXPECT_LE(std::stod(m[6]), median);
  const std::regex sent_line("run: latency capture->sent udp:127\\.0\\.0\\.1:" +
                             std::to_string(port) + R"(: median ([0-9.]+) ms, p95 [0-9.]+ ms)");
  ASSERT_TRUE(std::regex_search(r.output, m, sent_line)) << r.output;
  EXPECT_GE(std::stod(m[1]), median);
}

// A video played in real time at 1000 fps: every frame is due 1 ms after the one before,
// while decoding 1280x960 Motion JPEG and detecting takes several ms. The pipeline falls
// ever further behind, so its frames are soon older than the 100 ms watchdog although they
// keep coming, and the safety layer halts the sink for the rest of the run. (Judged by the
// time a frame was handed over instead of its capture, every command would move.)
TEST(CliRun, FramesOlderThanTheWatchdogHaltTheSinksThoughTheyKeepComing) {
  const fs::path video = temp_dir("cli_run") / "behind.avi";
  {
    const std::unique_ptr<markerservo::FrameSource> synth =
        markerservo::open_input("synth:still:clean");
    cv::VideoWriter writer(video.string(), cv::CAP_OPENCV_MJPEG,
                           cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 1000.0, {1280, 960});
    ASSERT_TRUE(writer.isOpened());
    std::optional<cv::Mat> frame = synth->next();
    ASSERT_TRUE(frame.has_value());
    cv::Mat big;
    cv::resize(*frame, big, {1280, 960});
    for (int i = 0; i < 200; ++i) writer.write(big);
  }
  markerservo::test::UdpReceiver udp;
  const auto r = run_cli(
      "run --input " + video.string() +
      " --headless --pace realtime --enable --sink udp:127.0.0.1:" + std::to_string(udp.port));
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("armed at frame 0"), std::string::npos) << r.output;
  std::vector<markerservo::TwistCommand> got;
  for (const auto& c : udp.drain()) {
    if (c) got.push_back(*c);
  }
  // 200 frames of several ms each: at least 0.4 s of commands at 100 Hz.
  ASSERT_GE(got.size(), 40u) << r.output;
  std::size_t moving_late = 0;
  for (std::size_t k = got.size() / 2; k < got.size(); ++k) moving_late += got[k].valid ? 1 : 0;
  EXPECT_EQ(moving_late, 0u) << "of " << got.size() - got.size() / 2 << " commands in the "
                             << "second half of the run\n"
                             << r.output;
}

TEST(CliRun, BadSinksAndWindowOptionsWithHeadlessAreUsageErrors) {
  auto r = run_cli("run --input synth:axes --headless --sink robot");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("--sink = robot: unknown sink; use sim, spnav"), std::string::npos)
      << r.output;
  r = run_cli("run --input synth:axes --headless --sink udp:localhost:99999");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("--sink = udp:localhost:99999: must be udp:HOST:PORT with a port in "
                          "[1, 65535]"),
            std::string::npos)
      << r.output;
  r = run_cli("run --input synth:axes --headless --keys q@1");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("--keys/--screenshot: act on the live window; drop --headless"),
            std::string::npos)
      << r.output;
  r = run_cli("run --input synth:axes --headless --tool-plot x.png");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("need the simulated arm, --sink sim"), std::string::npos) << r.output;
}

TEST(CliRun, EnablingOptionsAreCheckedAndAnUnknownKeyNameIsAnErrorNamingIt) {
  auto r = run_cli(
      "run --input synth:axes --headless --sink sim --enable-device /dev/null --enable-key "
      "BTN_NOPE");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("--enable-key = BTN_NOPE: not a key or button name"), std::string::npos)
      << r.output;
  r = run_cli("run --input synth:axes --headless --sink sim --enable-key KEY_B");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("--enable-key = KEY_B: needs --enable-device"), std::string::npos)
      << r.output;
  r = run_cli("run --input synth:axes --headless --sink sim --enable-device /dev/null");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("--enable-device = /dev/null: needs --enable-key"), std::string::npos)
      << r.output;
  r = run_cli(
      "run --input synth:axes --headless --sink sim --enable --enable-device /dev/null "
      "--enable-key KEY_B");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("--enable and --enable-device: choose one"), std::string::npos)
      << r.output;
  r = run_cli(
      "run --input synth:axes --headless --frames 3 --sink sim --enable-device /dev/null "
      "--enable-key KEY_B");
  EXPECT_EQ(r.code, 1) << r.output;  // a device that cannot be used: a run-time failure
  EXPECT_NE(
      r.output.find("markerservo: failed: --enable-device = /dev/null: not an evdev input device"),
      std::string::npos)
      << r.output;
}

TEST(CliRun, EnableWithARealSinkSaysOnceThatNothingHoldsTheDeadMan) {
  const std::string warning = "motion is enabled for the whole run without an enabling device";
  auto r = run_cli(
      "run --input synth:axes:clean --frames 10 --headless --pace fast --enable --sink sim "
      "--sink udp:127.0.0.1:9");
  ASSERT_EQ(r.code, 0) << r.output;
  const std::size_t at = r.output.find(warning);
  ASSERT_NE(at, std::string::npos) << r.output;
  EXPECT_EQ(r.output.find(warning, at + 1), std::string::npos) << "printed once: " << r.output;
  EXPECT_NE(r.output.find("(udp:127.0.0.1:9)"), std::string::npos) << r.output;
  r = run_cli(
      "run --input synth:axes:clean --frames 10 --headless --pace fast --enable --sink sim");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(r.output.find(warning), std::string::npos) << "the simulator needs none: " << r.output;
  EXPECT_NE(r.output.find("run: latency: not measured, the control loop runs in the scene's time"),
            std::string::npos)
      << r.output;
}

using markerservo::test::UdpReceiver;

/// The real program in a child process, its output into `log`.
pid_t spawn_cli(const std::vector<std::string>& args, const fs::path& log) {
  std::vector<std::string> all{MARKERSERVO_CLI};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  const std::string log_path = log.string();
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  return pid;
}

/// The child's wait status, or nullopt when it did not end within `timeout_s`.
std::optional<int> wait_for(pid_t pid, double timeout_s) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < until) {
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) == pid) return status;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  return std::nullopt;
}

/// Runs the axes footage (long: it would run for many seconds) to a UDP receiver with the
/// dead-man held, sends `sig` once the robot moves, and returns what followed.
struct SignalRun {
  std::optional<int> status;
  std::string output;
  std::vector<markerservo::TwistCommand> after;  // the commands received after the signal
  double last_after_ms = -1;                     // signal -> last command received [ms]
  bool moved_before = false;
};

SignalRun run_and_signal(int sig, const std::string& name, int second_sig = 0) {
  UdpReceiver udp;
  const fs::path log = temp_dir("cli_run") / (name + ".log");
  const pid_t pid =
      spawn_cli({"run", "--input", markerservo::test::test_footage(), "--headless", "--pace",
                 "realtime", "--enable", "--sink", "udp:127.0.0.1:" + std::to_string(udp.port)},
                log);
  SignalRun out;
  const auto start = std::chrono::steady_clock::now();
  // Until the robot moves (the board moves right from the start), at most 20 s.
  while (!out.moved_before && std::chrono::steady_clock::now() - start < std::chrono::seconds(20)) {
    const auto c = udp.next(200);
    if (c && c->valid && c->twist.norm() > 0) out.moved_before = true;
  }
  const auto signalled = std::chrono::steady_clock::now();
  ::kill(pid, sig);
  if (second_sig != 0) ::kill(pid, second_sig);
  // Everything until 1 s of silence.
  while (const auto c = udp.next(1000)) {
    out.after.push_back(*c);
    out.last_after_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - signalled)
            .count();
  }
  out.status = wait_for(pid, 20);
  out.output = read_text(log);
  return out;
}

// Ctrl-C while the robot moves: the loop's last zero goes out at once, then the summary, exit
// code 130 (128 + SIGINT).
TEST(CliRunSignals, SigintStopsInOrderWithALastZeroAndExitCode130) {
  const SignalRun r = run_and_signal(SIGINT, "sigint");
  ASSERT_TRUE(r.moved_before) << r.output;
  ASSERT_TRUE(r.status.has_value()) << "did not end: " << r.output;
  ASSERT_TRUE(WIFEXITED(*r.status)) << "killed by the signal: " << r.output;
  EXPECT_EQ(WEXITSTATUS(*r.status), 130) << r.output;
  ASSERT_FALSE(r.after.empty()) << r.output;
  EXPECT_FALSE(r.after.back().valid) << r.output;
  EXPECT_EQ(r.after.back().twist, markerservo::Vector6d::Zero());
  std::printf("SIGINT -> last datagram: %.1f ms, %zu datagrams after the signal\n", r.last_after_ms,
              r.after.size());
  EXPECT_LT(r.last_after_ms, 500.0) << r.output;  // the watcher stops the loop at once
  EXPECT_NE(r.output.find("run: SIGINT: stopping"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("run: stopped by SIGINT"), std::string::npos) << r.output;
}

// SIGTERM (systemd, docker stop) the same, 143; the space-mouse socket file is removed.
TEST(CliRunSignals, SigtermStopsInOrderRemovesTheSpnavSocketAndExits143) {
  const fs::path socket = temp_dir("cli_run") / "spnav_sigterm.sock";
  fs::remove(socket);
  UdpReceiver udp;
  const fs::path log = temp_dir("cli_run") / "sigterm.log";
  const pid_t pid =
      spawn_cli({"run", "--input", markerservo::test::test_footage(), "--headless", "--pace",
                 "realtime", "--enable", "--sink", "spnav:" + socket.string(), "--sink",
                 "udp:127.0.0.1:" + std::to_string(udp.port)},
                log);
  bool moving = false;
  const auto start = std::chrono::steady_clock::now();
  while (!moving && std::chrono::steady_clock::now() - start < std::chrono::seconds(20)) {
    const auto c = udp.next(200);
    moving = c && c->valid && c->twist.norm() > 0;
  }
  ASSERT_TRUE(moving) << read_text(log);
  EXPECT_TRUE(fs::exists(socket)) << read_text(log);
  ::kill(pid, SIGTERM);
  std::optional<markerservo::TwistCommand> last;
  while (const auto c = udp.next(1000)) last = c;
  const std::optional<int> status = wait_for(pid, 20);
  const std::string output = read_text(log);
  ASSERT_TRUE(status.has_value()) << output;
  ASSERT_TRUE(WIFEXITED(*status)) << output;
  EXPECT_EQ(WEXITSTATUS(*status), 143) << output;
  ASSERT_TRUE(last.has_value()) << output;
  EXPECT_FALSE(last->valid) << output;
  EXPECT_FALSE(fs::exists(socket)) << "the socket file is left behind: " << output;
}

// A frame source blocked in a read (here an image that is a FIFO nobody writes) does not keep
// the stop from the sinks: the signal's watcher stops the loop at once (last zero, socket
// removed) and, when the frames do not end, the program after its grace period.
TEST(CliRunSignals, ABlockedFrameSourceDoesNotDelayTheStopOfTheSinks) {
  const fs::path dir = temp_dir("cli_run") / "blocked";
  fs::remove_all(dir);
  auto r = run_cli("synth --scenario axes --lighting clean --frames 10 -o '' --images " +
                   (dir / "f").string() + " --truth " + (dir / "t.csv").string());
  ASSERT_EQ(r.code, 0) << r.output;
  ASSERT_EQ(::mkfifo((dir / "f" / "frame_000010.png").c_str(), 0600), 0);
  const fs::path socket = dir / "spnav.sock";
  UdpReceiver udp;
  const fs::path log = dir / "run.log";
  const pid_t pid = spawn_cli(
      {"run", "--input", (dir / "f" / "frame_%06d.png").string(), "--headless", "--enable",
       "--sink", "spnav:" + socket.string(), "--sink", "udp:127.0.0.1:" + std::to_string(udp.port)},
      log);
  // The ten frames take a third of a second (longer on a loaded machine); then the frame
  // loop hangs in the eleventh. Its progress line for the tenth says when.
  const auto start = std::chrono::steady_clock::now();
  while (read_text(log).find("run: 10/11 frames") == std::string::npos &&
         std::chrono::steady_clock::now() - start < std::chrono::seconds(30)) {
    (void)udp.next(50);
  }
  ASSERT_NE(read_text(log).find("run: 10/11 frames"), std::string::npos) << read_text(log);
  const auto settle = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - settle < std::chrono::milliseconds(300)) {
    (void)udp.next(50);
  }
  ASSERT_TRUE(fs::exists(socket)) << read_text(log);
  ASSERT_TRUE(udp.next(500).has_value()) << "the loop ticks while the frames hang";
  const auto signalled = std::chrono::steady_clock::now();
  ::kill(pid, SIGINT);
  std::optional<markerservo::TwistCommand> last;
  double last_ms = 0;
  while (const auto c = udp.next(500)) {
    last = c;
    last_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - signalled)
            .count();
  }
  const bool socket_gone = !fs::exists(socket);
  const double gone_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - signalled)
          .count();
  const std::optional<int> status = wait_for(pid, 20);
  const std::string output = read_text(log);
  std::printf("blocked source: SIGINT -> last datagram %.1f ms, socket gone by %.0f ms\n", last_ms,
              gone_ms);
  EXPECT_TRUE(socket_gone) << "within " << gone_ms << " ms: " << output;
  ASSERT_TRUE(last.has_value()) << output;
  EXPECT_FALSE(last->valid);
  EXPECT_LT(last_ms, 500.0) << output;
  ASSERT_TRUE(status.has_value()) << output;
  ASSERT_TRUE(WIFEXITED(*status)) << output;
  EXPECT_EQ(WEXITSTATUS(*status), 130) << output;
  EXPECT_NE(output.find("the frame source did not return within 3 s of the signal"),
            std::string::npos)
      << output;
}

// A second signal does not wait for the orderly stop: it ends at once with its own code.
TEST(CliRunSignals, ASecondSignalEndsAtOnce) {
  const SignalRun r = run_and_signal(SIGINT, "second", SIGTERM);
  ASSERT_TRUE(r.moved_before) << r.output;
  ASSERT_TRUE(r.status.has_value()) << r.output;
  ASSERT_TRUE(WIFEXITED(*r.status)) << r.output;
  // Both arrive at once; the kernel may run either handler first, so either is "second".
  EXPECT_TRUE(WEXITSTATUS(*r.status) == 143 || WEXITSTATUS(*r.status) == 130) << r.output;
  EXPECT_NE(r.output.find("markerservo: second signal: ending at once"), std::string::npos)
      << r.output;
  EXPECT_EQ(r.output.find("run: stopped by"), std::string::npos) << r.output;
}

// Network streams: `run` on a Motion JPEG server on loopback (tests/support/mjpeg_server.hpp).

/// The first `count` frames of the test footage as JPEG, what an IP camera would send.
std::shared_ptr<const std::vector<std::vector<unsigned char>>> footage_jpegs(int count) {
  auto jpegs = std::make_shared<std::vector<std::vector<unsigned char>>>();
  cv::VideoCapture video(markerservo::test::test_footage());
  cv::Mat frame;
  while (static_cast<int>(jpegs->size()) < count && video.read(frame)) {
    std::vector<unsigned char> jpeg;
    cv::imencode(".jpg", frame, jpeg, {cv::IMWRITE_JPEG_QUALITY, 90});
    jpegs->push_back(std::move(jpeg));
  }
  return jpegs;
}

/// A command and when the test received it.
struct Received {
  markerservo::TwistCommand command;
  std::chrono::steady_clock::time_point at;
};

/// Receives commands for `seconds` [s], or until `stop(command)` holds, into `into`.
template <class Stop>
void receive_for(UdpReceiver& udp, double seconds, std::vector<Received>& into, Stop stop) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < until) {
    const auto c = udp.next(10);
    if (!c) continue;
    into.push_back({*c, std::chrono::steady_clock::now()});
    if (stop(*c)) return;
  }
}

/// Kills the program a test started when the test ends before it waited for it (a failed
/// ASSERT), so that no run is left reconnecting to a stream for ever.
struct KillUnlessWaited {
  pid_t pid;
  ~KillUnlessWaited() {
    if (pid <= 0) return;
    ::kill(pid, SIGKILL);
    ::waitpid(pid, nullptr, 0);
  }
  /// wait_for, after which there is nothing to kill.
  std::optional<int> wait(double timeout_s) {
    const std::optional<int> status = wait_for(pid, timeout_s);
    pid = -1;
    return status;
  }
};

bool moving(const markerservo::TwistCommand& c) { return c.valid && c.twist.norm() > 0; }
bool never(const markerservo::TwistCommand&) { return false; }

// The camera's server stops for a second while the robot moves: the watchdog halts the sink
// through the outage, `run` says it reconnects, and the robot moves again on the new frames.
TEST(CliRunStream, AStreamThatDropsHaltsTheSinkUntilItIsBack) {
  using markerservo::test::MjpegServer;
  MjpegServer::Options o;
  o.fps = 30;
  o.jpegs = footage_jpegs(150);
  ASSERT_EQ(o.jpegs->size(), 150u);
  auto server = std::make_unique<MjpegServer>(o);
  const std::string url = server->url();
  UdpReceiver udp;
  const fs::path log = temp_dir("cli_run") / "stream_drop.log";
  const pid_t pid = spawn_cli({"run", "--input", url, "--headless", "--enable", "--sink",
                               "udp:127.0.0.1:" + std::to_string(udp.port)},
                              log);
  KillUnlessWaited child{pid};
  std::vector<Received> before, outage, after;
  receive_for(udp, 20, before, moving);
  ASSERT_TRUE(!before.empty() && moving(before.back().command)) << read_text(log);
  receive_for(udp, 0.3, before, never);
  const auto stopped = std::chrono::steady_clock::now();
  o.port = server->port();
  server.reset();
  receive_for(udp, 1.0, outage, never);
  o.first_number = 45;  // the footage goes on where it stopped
  server = std::make_unique<MjpegServer>(o);
  receive_for(udp, 10, after, moving);
  receive_for(udp, 0.3, after, never);
  ::kill(pid, SIGINT);
  const std::optional<int> status = child.wait(20);
  const std::string output = read_text(log);
  ASSERT_TRUE(status.has_value()) << output;
  ASSERT_TRUE(WIFEXITED(*status)) << output;
  EXPECT_EQ(WEXITSTATUS(*status), 130) << output;

  // The last frame came before the stop: the watchdog (100 ms) halts within a period of
  // it; slack for a loaded machine.
  int halted = 0;
  for (const Received& r : outage) {
    if (r.at < stopped + std::chrono::milliseconds(300)) continue;
    ++halted;
    EXPECT_FALSE(r.command.valid) << std::chrono::duration<double>(r.at - stopped).count()
                                  << " s into the outage\n"
                                  << output;
    EXPECT_EQ(r.command.twist, markerservo::Vector6d::Zero());
  }
  EXPECT_GT(halted, 30) << "the loop ticks at 100 Hz through the outage";
  EXPECT_TRUE(std::any_of(after.begin(), after.end(), [](const Received& r) {
    return moving(r.command);
  })) << output;
  EXPECT_NE(output.find("run: stream " + url), std::string::npos) << output;
  EXPECT_NE(output.find("run: " + url + ": dropped (the stream ended); reconnecting in 0.25 s"),
            std::string::npos)
      << output;
  EXPECT_NE(output.find("run: " + url + ": reconnected after"), std::string::npos) << output;
}

// Ctrl-C while the stream is down and next() waits for it: the run ends at once, not after
// the program's grace period for a frame source that does not return.
TEST(CliRunStream, SigintDuringAnOutageEndsTheRunAtOnce) {
  using markerservo::test::MjpegServer;
  auto server = std::make_unique<MjpegServer>(MjpegServer::Options{});
  const std::string url = server->url();
  UdpReceiver udp;
  const fs::path log = temp_dir("cli_run") / "stream_sigint.log";
  const pid_t pid = spawn_cli({"run", "--input", url, "--headless", "--enable", "--sink",
                               "udp:127.0.0.1:" + std::to_string(udp.port)},
                              log);
  KillUnlessWaited child{pid};
  std::vector<Received> got;
  receive_for(udp, 20, got, [](const auto&) { return true; });
  ASSERT_FALSE(got.empty()) << read_text(log);
  receive_for(udp, 0.3, got, never);
  server.reset();
  const auto dropped = std::chrono::steady_clock::now();
  while (read_text(log).find(": dropped (") == std::string::npos &&
         std::chrono::steady_clock::now() - dropped < std::chrono::seconds(10)) {
    receive_for(udp, 0.05, got, never);
  }
  receive_for(udp, 0.3, got, never);
  const auto signalled = std::chrono::steady_clock::now();
  ::kill(pid, SIGINT);
  const std::optional<int> status = child.wait(20);
  const double took =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - signalled).count();
  const std::string output = read_text(log);
  ASSERT_TRUE(status.has_value()) << output;
  ASSERT_TRUE(WIFEXITED(*status)) << output;
  EXPECT_EQ(WEXITSTATUS(*status), 130) << output;
  EXPECT_LT(took, 2.0) << output;
  EXPECT_EQ(output.find("did not return"), std::string::npos) << output;
  EXPECT_NE(output.find("run: stopped by SIGINT"), std::string::npos) << output;
}

// An address nothing serves is a run-time failure at the start, naming --input.
TEST(CliRunStream, AStreamThatCannotBeOpenedIsExitOneNamingTheInput) {
  const int s = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(s, reinterpret_cast<sockaddr*>(&address), sizeof address);
  socklen_t length = sizeof address;
  ::getsockname(s, reinterpret_cast<sockaddr*>(&address), &length);
  ::close(s);  // nothing listens there now
  const std::string url =
      "rtsp://operator:hunter2@127.0.0.1:" + std::to_string(ntohs(address.sin_port)) + "/live";
  const auto r = run_cli("run --input " + url + " --headless");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("--input = rtsp://operator:***@127.0.0.1:"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("/live: cannot open this stream through FFmpeg within 5 s"),
            std::string::npos)
      << r.output;
  EXPECT_EQ(r.output.find("hunter2"), std::string::npos) << r.output;
}

}  // namespace

namespace {

// The README's first command on a short piece of footage: every file it promises, and the
// summary.
TEST(CliDemo, WritesTheVideoTheReportAndTheToolPath) {
  const fs::path out = temp_dir("cli_run") / "demo";
  const auto r = markerservo::test::run_cli("demo --frames 60 --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* f :
       {"footage.avi", "truth.csv", "annotated.avi", "tool_path.csv", "report/report.md",
        "report/twist_timeline.png", "report/tool_path.png", "report/error_timeline.png"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
    EXPECT_GT(fs::file_size(out / f), 100u) << f;
  }
  EXPECT_NE(r.output.find("demo: 60 frames of axes under afternoon light"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("simulated arm: armed at frame 0"), std::string::npos) << r.output;
  std::ifstream md(out / "report/report.md");
  const std::string text((std::istreambuf_iterator<char>(md)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("## Twist check"), std::string::npos);
  EXPECT_NE(text.find("## The simulated arm"), std::string::npos);
}

}  // namespace
