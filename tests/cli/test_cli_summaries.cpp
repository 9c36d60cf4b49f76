// What the program says and plots at the end of a run, through the real program: the pacing
// of a live synth: input, the tool path's halted band, the twist figures and plot, and why a
// run was never armed.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "run_cli.hpp"
#include "support/temp_dir.hpp"

namespace {

namespace fs = std::filesystem;
using markerservo::test::run_cli;
using markerservo::test::temp_dir;

/// The tool path CSV of `run --tool-path`: time_s, valid and x per row.
struct ToolSample {
  double time = 0;
  bool valid = false;
  double x = 0;
};

std::vector<ToolSample> read_tool_path(const fs::path& csv) {
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);  // header
  std::vector<ToolSample> samples;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string time, valid, x;
    std::getline(ss, time, ',');
    std::getline(ss, valid, ',');
    std::getline(ss, x, ',');
    samples.push_back({std::stod(time), valid == "1", std::stod(x)});
  }
  return samples;
}

// A synth: input renders frames in batches, slower than real time on a small machine; on the
// wall clock the watchdog halted the arm between batches (a stair-stepped path). In the
// scene's own time every control period after arming moves the arm.
TEST(CliRunSynth, TheSimulatedArmMovesInEveryPeriodWithoutWatchdogHalts) {
  const fs::path csv = temp_dir("cli_summaries") / "synth_tool.csv";
  const auto r = run_cli(
      "run --input synth:combined --headless --sink sim --enable --frames 60 "
      "--tool-path " +
      csv.string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("run: synth input: the control loop runs in the scene's time"),
            std::string::npos)
      << r.output;
  const std::vector<ToolSample> path = read_tool_path(csv);
  ASSERT_GT(path.size(), 150u) << r.output;
  // 100 Hz over the 2 s of 60 frames; only the periods while arming (frames 0..8 of the
  // 10 it averages, which command nothing) and the final stop command are invalid.
  EXPECT_LE(path.size(), 201u);
  int invalid = 0;
  for (std::size_t k = 0; k + 1 < path.size(); ++k) {
    invalid += path[k].valid || path[k].time < 10 / 30.0 ? 0 : 1;
  }
  EXPECT_EQ(invalid, 0) << "halted periods in a run that was enabled throughout";
  EXPECT_FALSE(path.back().valid);
  EXPECT_LE(path.back().time, 60 / 30.0 + 1e-6) << "the scene's time, not the wall clock";
}

// The grey "halted" band covers the commands that did not move the arm (before --arm-frame
// 40, 1.33 s) and ends where the tool starts to move; it did reach 0.5 s further, under the
// moving tool (every tick drawn one second wide).
TEST(CliRunSynth, TheToolPlotsHaltedBandEndsWhereTheToolStartsToMove) {
  const fs::path csv = temp_dir("cli_summaries") / "band.csv",
                 png = temp_dir("cli_summaries") / "band.png";
  const auto r = run_cli(
      "run --input synth:axes:clean --headless --sink sim --enable --frames 90 --arm-frame 40 "
      "--tool-path " +
      csv.string() + " --tool-plot " + png.string());
  ASSERT_EQ(r.code, 0) << r.output;
  const std::vector<ToolSample> path = read_tool_path(csv);
  ASSERT_GT(path.size(), 10u);
  double moves_at = -1;
  for (const ToolSample& s : path) {
    if (std::abs(s.x - path.front().x) > 1e-5) {
      moves_at = s.time;
      break;
    }
  }
  ASSERT_GT(moves_at, 1.2) << r.output;
  const cv::Mat image = cv::imread(png.string());
  ASSERT_FALSE(image.empty());
  // The plot's x axis spans [70, width - 20] px over the samples' times (plot.cpp's layout).
  const double left = 70, right = image.cols - 20;
  const auto px = [&](double t) {
    return left + (t - path.front().time) / (path.back().time - path.front().time) * (right - left);
  };
  const auto grey = [&](int row, int col) {
    const cv::Vec3b p = image.at<cv::Vec3b>(row, col);
    return std::abs(p[0] - 127) < 8 && std::abs(p[1] - 127) < 8 && std::abs(p[2] - 127) < 8;
  };
  int band_row = -1;
  for (int row = 30; row < 50 && band_row < 0; ++row) {
    if (grey(row, static_cast<int>(left) + 5)) band_row = row;
  }
  ASSERT_GE(band_row, 0) << "no halted band at the start";
  int band_end = static_cast<int>(left) + 5;
  while (band_end + 1 < image.cols && grey(band_row, band_end + 1)) ++band_end;
  EXPECT_LE(band_end, px(moves_at) + 2) << "the band lies under a moving tool";
  EXPECT_GE(band_end, px(40 / 30.0) - 3) << "the band ends before the arm was armed";
}

// Too few frames: the twist figure cannot be computed, and says so instead of printing numbers.
TEST(CliDemoSummary, TheTwistFigureNeedsFramesAndMotion) {
  const fs::path out = temp_dir("cli_summaries") / "demo20";
  const auto r = run_cli("demo --frames 20 --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  // Arming takes frames 0..9 (servo.arm_frames), so 11 of the 20 command.
  EXPECT_NE(r.output.find("demo: twist (pose law): cannot be computed: 11 frames with a command, "
                          "at least 30 needed"),
            std::string::npos)
      << r.output;
  EXPECT_EQ(r.output.find("own coefficient >="), std::string::npos) << r.output;
  // The hand's sway turns and shifts the board at once: x and rz cannot be told apart.
  const auto sway = run_cli("eval --input synth:occluded --frames 90");
  ASSERT_EQ(sway.code, 0) << sway.output;
  EXPECT_NE(sway.output.find("x moved together with rz (correlation 1.00)"), std::string::npos)
      << sway.output;
  EXPECT_NE(sway.output.find("y moved 3.4 mm, at least 20.0 mm needed"), std::string::npos)
      << sway.output;
}

// All six axes at once: the axes that moved on their own are measured, and the lowest trace
// (rz) stays inside the plot's axes instead of running off the bottom.
TEST(CliDemoSummary, TheTwistPlotHoldsEveryAxis) {
  const fs::path out = temp_dir("cli_summaries") / "demo_combined";
  const auto r = run_cli("demo --scenario combined --frames 120 --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  // In 4 s (less the 10 frames of arming) the sinusoids are not yet apart: y, rx and ry moved
  // with others and are left out.
  EXPECT_NE(r.output.find("over x, z, rz (the axes that moved enough)"), std::string::npos)
      << r.output;
  const cv::Mat image = cv::imread((out / "report/twist_timeline.png").string());
  ASSERT_FALSE(image.empty());
  // The bottom axis line: the lowest row that is dark across most of the plot's width.
  int bottom = -1;
  for (int row = image.rows - 1; row > image.rows / 2 && bottom < 0; --row) {
    int dark = 0;
    for (int col = 100; col < image.cols - 40; ++col) {
      const cv::Vec3b p = image.at<cv::Vec3b>(row, col);
      dark += p[0] < 170 && p[1] < 170 && p[2] < 170 ? 1 : 0;
    }
    if (dark > (image.cols - 140) * 9 / 10) bottom = row;
  }
  ASSERT_GT(bottom, 0);
  // rz is drawn in (0.1, 0.6, 0.7): BGR about (179, 153, 26). Its lowest pixel must stay
  // clear of the axis line.
  int lowest = -1;
  for (int row = 0; row < bottom; ++row) {
    for (int col = 71; col < image.cols - 20; ++col) {
      const cv::Vec3b p = image.at<cv::Vec3b>(row, col);
      if (std::abs(p[0] - 179) < 25 && std::abs(p[1] - 153) < 25 && p[2] < 70) lowest = row;
    }
  }
  ASSERT_GT(lowest, 0) << "no rz trace";
  EXPECT_LT(lowest, bottom - 4) << "rz runs off the bottom of the axes at row " << bottom;
}

// Files written after the work are checked before it: no frame is processed. An output that
// cannot be written is a run-time failure (exit 1), named by its flag.
TEST(CliRunSummary, OutputsWrittenAtTheEndAreCheckedBeforeTheFirstFrame) {
  for (const std::string args :
       {"run --input synth:still --headless --sink sim --frames 5 --tool-path /nonexistent/t.csv",
        "run --input synth:still --headless --sink sim --frames 5 --tool-plot /nonexistent/t.png",
        "synth --frames 5 -o '' --truth /nonexistent/t.csv"}) {
    const auto r = run_cli(args);
    EXPECT_EQ(r.code, 1) << args << ": " << r.output;
    EXPECT_NE(r.output.find(": cannot write this file"), std::string::npos) << args << r.output;
    EXPECT_NE(r.output.find("markerservo: failed: --t"), std::string::npos) << args << r.output;
    EXPECT_EQ(r.output.find("frames ("), std::string::npos) << args << ": " << r.output;
  }
}

// With --no-auto-arm only the window's key a arms: a run quit before it says so, not that no
// frame showed the four markers (its screenshot shows 4/4).
TEST(CliRunSummary, NeverArmedWithoutKeyASaysWhy) {
  if (!markerservo::test::have_xvfb()) {
    GTEST_SKIP() << "xvfb-run is not installed (Debian packages xvfb, xauth)";
  }
  const auto r = markerservo::test::run_in_xvfb(
      "run --input synth:axes:clean --frames 60 --sink sim --no-auto-arm --keys 'q@30'", 2500);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("never armed: --no-auto-arm left arming to the window's key a, and it "
                          "did not arm"),
            std::string::npos)
      << r.output;
  EXPECT_EQ(r.output.find("no frame showed all four markers"), std::string::npos) << r.output;
}

}  // namespace
