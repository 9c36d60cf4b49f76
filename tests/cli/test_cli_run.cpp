// `markerservo run` through the real program: the twist CSV, the sinks, the errors.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <optional>
#include <span>
#include <sstream>
#include <string>
#include <vector>

#include "markerservo/sinks/udp_sink.hpp"
#include "markerservo/source/frame_source.hpp"
#include "run_cli.hpp"

namespace {

namespace fs = std::filesystem;
using markerservo::test::run_cli;

fs::path temp_dir() {
  const fs::path p =
      fs::temp_directory_path() / ("markerservo_cli_run_" + std::to_string(::getpid()));
  fs::create_directories(p);
  return p;
}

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
  const fs::path csv = temp_dir() / "twist.csv";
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
  for (std::size_t k = 1; k < rows.size(); ++k) {
    EXPECT_EQ(rows[k][1], "1") << "frame " << rows[k][0];
    max_vx = std::max(max_vx, std::stod(rows[k][2]));
    for (int c : {3, 4}) max_other = std::max(max_other, std::abs(std::stod(rows[k][c])));
  }
  EXPECT_GT(max_vx, 0.06);  // 12 cm less the 1 cm dead zone, at 1/s
  EXPECT_LT(max_other, 0.2 * max_vx);
}

// The whole chain to a UDP receiver: safety-filtered, numbered, within the limits, moving
// along +x.
TEST(CliRun, SendsThroughTheSafetyLayerToAUdpReceiver) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  socklen_t len = sizeof addr;
  ASSERT_EQ(::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len), 0);
  int buffer = 1 << 22;
  ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &buffer, sizeof buffer);
  const int port = ntohs(addr.sin_port);

  // Paced at the footage's 30 fps, so the 100 Hz loop sends a known number of commands
  // (about 270) however fast the machine renders; unpaced, an idle machine finished in
  // 0.2 s and sent fewer than 20.
  const auto r = run_cli(
      "run --input synth:axes:clean --frames 80 --headless --pace realtime "
      "--enable --sink udp:127.0.0.1:" +
      std::to_string(port));
  ASSERT_EQ(r.code, 0) << r.output;
  std::vector<markerservo::TwistCommand> got;
  std::vector<std::uint8_t> bytes(2048);
  for (;;) {
    const ssize_t n = ::recv(fd, bytes.data(), bytes.size(), MSG_DONTWAIT);
    if (n <= 0) break;
    const auto c = markerservo::decode_twist(
        std::span<const std::uint8_t>(bytes.data(), static_cast<std::size_t>(n)));
    ASSERT_TRUE(c.has_value());
    got.push_back(*c);
  }
  ::close(fd);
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
}

// A video played in real time at 1000 fps: every frame is due 1 ms after the one before,
// while decoding 1280x960 Motion JPEG and detecting takes several ms. The pipeline falls
// ever further behind, so its frames are soon older than the 100 ms watchdog although they
// keep coming, and the safety layer halts the sink for the rest of the run. (Judged by the
// time a frame was handed over instead of its capture, every command would move.)
TEST(CliRun, FramesOlderThanTheWatchdogHaltTheSinksThoughTheyKeepComing) {
  const fs::path video = temp_dir() / "behind.avi";
  {
    const std::unique_ptr<markerservo::FrameSource> synth =
        markerservo::open_source("synth:still:clean");
    cv::VideoWriter writer(video.string(), cv::CAP_OPENCV_MJPEG,
                           cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 1000.0, {1280, 960});
    ASSERT_TRUE(writer.isOpened());
    std::optional<cv::Mat> frame = synth->next();
    ASSERT_TRUE(frame.has_value());
    cv::Mat big;
    cv::resize(*frame, big, {1280, 960});
    for (int i = 0; i < 200; ++i) writer.write(big);
  }
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  socklen_t len = sizeof addr;
  ASSERT_EQ(::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len), 0);
  int buffer = 1 << 22;
  ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &buffer, sizeof buffer);
  const auto r = run_cli("run --input " + video.string() +
                         " --headless --pace realtime --enable --sink udp:127.0.0.1:" +
                         std::to_string(ntohs(addr.sin_port)));
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("armed at frame 0"), std::string::npos) << r.output;
  std::vector<markerservo::TwistCommand> got;
  std::vector<std::uint8_t> bytes(2048);
  for (;;) {
    const ssize_t n = ::recv(fd, bytes.data(), bytes.size(), MSG_DONTWAIT);
    if (n <= 0) break;
    if (auto c = markerservo::decode_twist({bytes.data(), static_cast<std::size_t>(n)})) {
      got.push_back(*c);
    }
  }
  ::close(fd);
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

}  // namespace

namespace {

// The README's first command on a short piece of footage: every file it promises, and the
// summary.
TEST(CliDemo, WritesTheVideoTheReportAndTheToolPath) {
  const fs::path out = temp_dir() / "demo";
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
