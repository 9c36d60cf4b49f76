// The windows of `markerservo run` and `markerservo calibrate` (under Xvfb) and the headless
// calibration, through the real program.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <regex>
#include <span>
#include <sstream>
#include <string>
#include <vector>

#include "markerservo/config/config.hpp"
#include "markerservo/config/config_edit.hpp"
#include "markerservo/sinks/udp_sink.hpp"
#include "run_cli.hpp"
#include "support/temp_dir.hpp"
#include "udp_receiver.hpp"

namespace {

namespace fs = std::filesystem;
using markerservo::test::have_xvfb;
using markerservo::test::run_cli;
using markerservo::test::run_in_xvfb;
using markerservo::test::temp_dir;

/// One rendered frame of the default board (synth axes, clean light) and its truth: the
/// red marker A's centre [px].
struct RenderedFrame {
  fs::path folder;
  double a_u = 0, a_v = 0;
};

const RenderedFrame& rendered_frame() {
  static const RenderedFrame frame = [] {
    RenderedFrame f;
    f.folder = temp_dir("cli_view") / "frame";
    fs::create_directories(f.folder);
    const fs::path truth = f.folder.parent_path() / "truth.csv";
    const auto r = run_cli("synth --scenario axes --lighting clean --frames 1 -o '' --images " +
                           f.folder.string() + " --truth " + truth.string());
    EXPECT_EQ(r.code, 0) << r.output;
    std::ifstream in(truth);
    std::string head, row;
    std::getline(in, head);
    std::getline(in, row);
    const auto cells = [](const std::string& line) {
      std::vector<std::string> out;
      std::stringstream ss(line);
      for (std::string c; std::getline(ss, c, ',');) out.push_back(c);
      return out;
    };
    const auto names = cells(head), values = cells(row);
    for (std::size_t k = 0; k < names.size() && k < values.size(); ++k) {
      if (names[k] == "A_u") f.a_u = std::stod(values[k]);
      if (names[k] == "A_v") f.a_v = std::stod(values[k]);
    }
    EXPECT_GT(f.a_u, 0) << head;
    return f;
  }();
  return frame;
}

/// A 9x9 px rectangle on the red marker's inner square (about 14 px wide at the start).
std::string red_roi() {
  const RenderedFrame& f = rendered_frame();
  return std::to_string(static_cast<int>(f.a_u) - 4) + "," +
         std::to_string(static_cast<int>(f.a_v) - 4) + ",9,9";
}

/// The config file the tests calibrate: the default, with its comments.
fs::path default_config_file() {
  const fs::path p = temp_dir("cli_view") / "config.yaml";
  std::ofstream(p) << markerservo::default_config_text();
  return p;
}

/// The rest of the config (all but red's range) equals the default's.
void expect_only_red_changed(const markerservo::Config& c) {
  markerservo::Config expected = markerservo::default_config();
  ASSERT_EQ(c.board.colours.size(), expected.board.colours.size());
  expected.board.colours[0].hsv = c.board.colours[0].hsv;
  EXPECT_EQ(c, expected);
}

TEST(CalibrateHeadless, TheRedMarkersRectangleGivesARangeHoldingItsColour) {
  const fs::path config = default_config_file(), out = temp_dir("cli_view") / "calibrated.yaml";
  const auto r = run_cli("calibrate --headless --config " + config.string() + " --input " +
                         rendered_frame().folder.string() + " --colour red --roi " + red_roi() +
                         " --output " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("only their lines changed, comments kept"), std::string::npos)
      << r.output;
  std::ifstream in(out);
  std::stringstream text;
  text << in.rdbuf();
  const markerservo::Config c = markerservo::parse_config(text.str(), out.string());
  const markerservo::HsvRange& red = c.board.colours[0].hsv;
  // The printed red #d42a2a is hue 0, saturation 204, value 212 in OpenCV's HSV.
  EXPECT_TRUE(red.contains(0, 204, 212)) << r.output;
  EXPECT_TRUE(red.wraps() || red.h_lo == 0) << r.output;
  EXPECT_FALSE(red.contains(30, 204, 212)) << "yellow must stay out: " << r.output;
  expect_only_red_changed(c);
  EXPECT_NE(text.str().find("# A hue range with h[0] > h[1] wraps through 0"), std::string::npos);
}

// A rectangle on the white plate between A and B gives a range of every hue: refused with
// the reasons and what the rectangle held (a run-time failure, exit 1); --force writes it.
TEST(CalibrateHeadless, APlateRectangleIsRefusedUnlessForced) {
  const RenderedFrame& f = rendered_frame();
  const std::string plate = std::to_string(static_cast<int>(f.a_u) + 30) + "," +
                            std::to_string(static_cast<int>(f.a_v) - 4) + ",9,9";
  const fs::path config = default_config_file(), out = temp_dir("cli_view") / "plate.yaml";
  fs::remove(out);
  const std::string args = "calibrate --headless --config " + config.string() + " --input " +
                           f.folder.string() + " --colour red --roi " + plate + " --output " +
                           out.string();
  const auto refused = run_cli(args);
  EXPECT_EQ(refused.code, 1) << refused.output;
  EXPECT_NE(refused.output.find("markerservo: failed: calibrate: red: h [0, 180]"),
            std::string::npos)
      << refused.output;
  EXPECT_NE(refused.output.find("not written: the rectangle is mostly grey (100 % of its pixels "
                                "below saturation 32)"),
            std::string::npos)
      << refused.output;
  EXPECT_NE(refused.output.find("it overlaps yellow"), std::string::npos) << refused.output;
  EXPECT_NE(refused.output.find("% of the frame outside the rectangle for red"), std::string::npos)
      << refused.output;
  EXPECT_NE(refused.output.find("the rectangle holds mean h "), std::string::npos)
      << refused.output;
  EXPECT_NE(refused.output.find("--force to write it anyway"), std::string::npos) << refused.output;
  EXPECT_FALSE(fs::exists(out)) << refused.output;

  const auto forced = run_cli(args + " --force");
  ASSERT_EQ(forced.code, 0) << forced.output;
  EXPECT_NE(forced.output.find("calibrate: warning: red: written anyway (--force)"),
            std::string::npos)
      << forced.output;
  EXPECT_TRUE(fs::exists(out));
}

TEST(CalibrateHeadless, WrongRectanglesAndColoursAreErrors) {
  const std::string input = " --input " + rendered_frame().folder.string();
  const auto outside = run_cli("calibrate --headless --colour red --roi 630,10,20,20" + input);
  EXPECT_EQ(outside.code, 2);
  EXPECT_NE(outside.output.find("--roi = 630,10,20,20: must lie inside the 640x480 frame"),
            std::string::npos)
      << outside.output;
  const auto colour = run_cli("calibrate --headless --colour pink --roi 1,1,5,5" + input);
  EXPECT_EQ(colour.code, 2);
  EXPECT_NE(colour.output.find("--colour = pink: must be one of the configured colours"),
            std::string::npos)
      << colour.output;
  const auto write = run_cli("calibrate --headless --write --colour red --roi 1,1,5,5" + input);
  EXPECT_EQ(write.code, 2);
  EXPECT_NE(write.output.find("--write: needs --config"), std::string::npos) << write.output;
}

/// Runs the program with `env` (arguments of env(1)) before it.
markerservo::test::CliResult run_with_env(const std::string& env, const std::string& args) {
  return markerservo::test::run_shell("env " + env + " " + std::string(MARKERSERVO_CLI) + " " +
                                      args + " 2>&1");
}

TEST(RunWindow, WithoutADisplayItSaysSoAndExits2) {
  for (const std::string args :
       {"run --input synth:axes:clean --frames 5", "calibrate --input synth:axes"}) {
    const auto r = run_with_env("-u DISPLAY -u WAYLAND_DISPLAY", args);
    EXPECT_EQ(r.code, 2) << args << ": " << r.output;
    EXPECT_NE(
        r.output.find("no display (neither DISPLAY nor WAYLAND_DISPLAY is set): use --headless"),
        std::string::npos)
        << args << ": " << r.output;
  }
}

// A display that is named but not there: Qt's highgui would abort the process (exit 134);
// the test window in a child process turns that into the same error.
TEST(RunWindow, AnUnreachableDisplayIsTheSameErrorNotACrash) {
  for (const std::string args :
       {"run --input synth:axes:clean --frames 5", "calibrate --input synth:axes"}) {
    const auto r = run_with_env("-u WAYLAND_DISPLAY DISPLAY=:5999", args);
    EXPECT_EQ(r.code, 2) << args << ": " << r.output;
    EXPECT_NE(r.output.find("markerservo: error: no display ("), std::string::npos)
        << args << ": " << r.output;
    EXPECT_NE(r.output.find("): use --headless\n"), std::string::npos) << args << ": " << r.output;
  }
}

TEST(RunCamera, ACameraThatCannotBeOpenedIsAClearRunTimeFailure) {
  const auto r = run_cli("run --headless --input /dev/video97");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(
      r.output.find(
          "markerservo: failed: --input = /dev/video97: cannot open this camera through V4L2"),
      std::string::npos)
      << r.output;
}

TEST(RunWindow, KeysArmEnableAndQuitAndTheScreenshotShowsIt) {
  if (!have_xvfb()) GTEST_SKIP() << "xvfb-run is not installed (Debian packages xvfb, xauth)";
  const fs::path shot = temp_dir("cli_view") / "run.png";
  const auto r = run_in_xvfb(
      "run --input synth:axes:clean --frames 60 --sink sim --no-auto-arm "
      "--keys 'a@10, @20-45,q@50' --screenshot " +
      shot.string() + "@40");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("run: frame 10: armed (key a)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("run: frame 20: ENABLED (space held)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("run: frame 50: quit (key q)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("run: 51 frames"), std::string::npos) << "q ends the run: " << r.output;
  EXPECT_NE(r.output.find("armed at frame 10"), std::string::npos) << r.output;
  // Enabled from frame 20 (space held to frame 45) while the board moves right: the simulated
  // tool moved.
  // (The distance is parsed: "40.0 mm travelled" holds "0.0 mm travelled".)
  std::smatch travelled;
  ASSERT_TRUE(std::regex_search(r.output, travelled, std::regex(R"(([0-9.]+) mm travelled)")))
      << r.output;
  EXPECT_GT(std::stod(travelled[1].str()), 1.0) << r.output;
  const cv::Mat image = cv::imread(shot.string());
  ASSERT_FALSE(image.empty()) << r.output;
  EXPECT_EQ(image.size(), cv::Size(640, 480));
  // The ENABLED box in the top-right corner is green.
  const cv::Vec3b box = image.at<cv::Vec3b>(10, 632);
  EXPECT_LT(std::abs(box[1] - 170), 12) << box;
  EXPECT_LT(box[2], 30) << box;
  // Green (current) and red (armed) squares are drawn: both colours are present.
  cv::Mat green, red;
  cv::inRange(image, cv::Scalar(0, 200, 0), cv::Scalar(60, 255, 60), green);
  cv::inRange(image, cv::Scalar(20, 20, 200), cv::Scalar(70, 70, 255), red);
  EXPECT_GT(cv::countNonZero(green), 100);
  EXPECT_GT(cv::countNonZero(red), 40);
}

/// The span of the valid commands a windowed run sends to a UDP receiver with `keys` [s];
/// nullopt when none was valid.
/// The frames' watchdog is set to 2 s: on a loaded machine the window's frames come late,
/// and the watchdog's halts (tested elsewhere) would hide the lease this measures.
std::optional<double> valid_span_s(const std::string& keys, std::string& output) {
  markerservo::test::UdpReceiver udp;
  markerservo::Config config = markerservo::default_config();
  config.limits.watchdog_ms = 2000;
  const fs::path config_file = temp_dir("cli_view") / "lease.yaml";
  std::ofstream(config_file) << markerservo::to_yaml(config);
  const auto r = run_in_xvfb("run --config " + config_file.string() + " --input " +
                             markerservo::test::test_footage() + " --frames 75 --keys '" + keys +
                             "' --sink udp:127.0.0.1:" + std::to_string(udp.port));
  output = r.output;
  EXPECT_EQ(r.code, 0) << r.output;
  std::optional<double> first, last;
  for (const auto& c : udp.drain()) {
    if (!c || !c->valid) continue;
    if (!first) first = c->time_s;
    last = c->time_s;
  }
  if (!first) return std::nullopt;
  return *last - *first;
}

// Space is hold-to-run: one key event enables for the 0.5 s lease and no longer (the robot
// halts by itself when the key's events stop); events every frame keep it enabled.
TEST(RunWindow, SpaceEnablesOnlyWhileItsEventsKeepComing) {
  if (!have_xvfb()) GTEST_SKIP() << "xvfb-run is not installed (Debian packages xvfb, xauth)";
  std::string output;
  const std::optional<double> tap = valid_span_s(" @20", output);
  ASSERT_TRUE(tap.has_value()) << output;
  std::printf("one space event: valid commands for %.3f s\n", *tap);
  EXPECT_GT(*tap, 0.3) << output;
  EXPECT_LT(*tap, 0.5 + 0.1) << output;  // the lease, one period and the loop's jitter
  EXPECT_NE(output.find("run: frame 20: ENABLED (space held)"), std::string::npos) << output;
  EXPECT_NE(output.find("disabled (space released)"), std::string::npos) << output;
  const std::optional<double> held = valid_span_s(" @20-50", output);
  ASSERT_TRUE(held.has_value()) << output;
  EXPECT_GT(*held, 1.2) << output;  // 31 frames at 30 fps, then the lease
}

TEST(CalibrateWindow, TheRectanglesRangeIsAcceptedWithNAndWritten) {
  if (!have_xvfb()) GTEST_SKIP() << "xvfb-run is not installed (Debian packages xvfb, xauth)";
  const fs::path config = default_config_file(), out = temp_dir("cli_view") / "window.yaml";
  const fs::path shot = temp_dir("cli_view") / "calibrate.png";
  const auto r = run_in_xvfb("calibrate --config " + config.string() + " --input " +
                             rendered_frame().folder.string() + " --colour red --roi " + red_roi() +
                             " --keys 'n@6' --screenshot " + shot.string() + "@3" + " --output " +
                             out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  // The keys the window shows: q keeps what was accepted, Esc throws it away.
  EXPECT_NE(r.output.find("q: finish, write the accepted  Esc: abandon, write nothing"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("calibrate: frame 6: red accepted"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("calibrate: wrote"), std::string::npos) << r.output;
  std::ifstream in(out);
  std::stringstream text;
  text << in.rdbuf();
  const markerservo::Config c = markerservo::parse_config(text.str(), out.string());
  EXPECT_TRUE(c.board.colours[0].hsv.contains(0, 204, 212)) << r.output;
  expect_only_red_changed(c);
  const cv::Mat image = cv::imread(shot.string(), cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(image.empty()) << r.output;
  ASSERT_EQ(image.size(), cv::Size(1280, 480));
  // The mask half: the red marker is white, and little else is (below the text lines).
  const cv::Mat mask = image(cv::Rect(640, 40, 640, 400)) > 128;
  const int white = cv::countNonZero(mask);
  EXPECT_GT(white, 60);
  EXPECT_LT(white, 640 * 400 / 50);
}

// In the window, n on a rectangle's refused range does not accept it (the colour stays on),
// and with --force it does.
TEST(CalibrateWindow, APlateRectanglesRangeIsNotAcceptedUnlessForced) {
  if (!have_xvfb()) GTEST_SKIP() << "xvfb-run is not installed (Debian packages xvfb, xauth)";
  const RenderedFrame& f = rendered_frame();
  const std::string plate = std::to_string(static_cast<int>(f.a_u) + 30) + "," +
                            std::to_string(static_cast<int>(f.a_v) - 4) + ",9,9";
  const fs::path config = default_config_file(), out = temp_dir("cli_view") / "window_plate.yaml";
  fs::remove(out);
  const std::string args = "calibrate --config " + config.string() + " --input " +
                           f.folder.string() + " --colour red --roi " + plate + " --output " +
                           out.string() + " --keys 'n@3,q@6'";
  const auto r = run_in_xvfb(args);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("calibrate: frame 3: red not accepted: the rectangle is mostly grey"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("calibrate: no colour accepted, nothing written"), std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(out));
  const auto forced = run_in_xvfb(args + " --force");
  ASSERT_EQ(forced.code, 0) << forced.output;
  EXPECT_NE(forced.output.find("calibrate: frame 3: red accepted"), std::string::npos)
      << forced.output;
  EXPECT_TRUE(fs::exists(out));
}

}  // namespace
