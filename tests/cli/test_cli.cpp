// The program's contract: exit codes and messages, through the real binary.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/videoio.hpp>
#include <string>
#include <vector>

#include "run_cli.hpp"
#include "support/temp_dir.hpp"

namespace {

namespace fs = std::filesystem;
using markerservo::test::temp_dir;

using Result = markerservo::test::CliResult;

Result run(const std::string& args) { return markerservo::test::run_cli(args); }

TEST(Cli, HelpOnEveryCommandSucceeds) {
  for (const char* cmd : {"", "board", "synth"}) {
    const Result r = run(std::string(cmd) + " --help");
    EXPECT_EQ(r.code, 0) << cmd << "\n" << r.output;
    EXPECT_NE(r.output.find("Usage:"), std::string::npos) << cmd;
  }
}

TEST(Cli, BadUsageExitsWithTwo) {
  EXPECT_EQ(run("").code, 2);
  EXPECT_EQ(run("fly").code, 2);
  EXPECT_EQ(run("synth --bogus").code, 2);
  const Result r = run("synth --supersample 99");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("--supersample"), std::string::npos) << r.output;
}

// CLI11's own messages, in the product's words: the option and its value, a readable range,
// an unknown command or option by name with the nearest known one, and the common prefix.
TEST(Cli, ParserMessagesNameTheBadWordAndTheAllowedRange) {
  const auto expect_error = [](const std::string& args, const std::string& message) {
    const Result r = run(args);
    EXPECT_EQ(r.code, 2) << args << ": " << r.output;
    EXPECT_NE(r.output.find("markerservo: error: " + message), std::string::npos)
        << args << ": " << r.output;
    EXPECT_EQ(r.output.find("179769"), std::string::npos) << args << ": " << r.output;
  };
  expect_error("synth --frames -5 -o '' --truth ''", "--frames = -5: must be an integer >= 0");
  expect_error("detect --input x.avi --frames -5", "--frames = -5: must be an integer >= 0");
  expect_error("eval --closed-loop --trials 0", "--trials = 0: must be an integer >= 1");
  expect_error("run --input x.avi --fps 0", "--fps = 0: must be a number > 0");
  expect_error("synth --supersample 99", "--supersample = 99: must be an integer in [1, 8]");
  expect_error("detec", "unknown command 'detec' (did you mean detect?)");
  expect_error("fly", "unknown command 'fly'; the commands are demo, run, board, detect");
  expect_error("detect --inptu x.avi",
               "unknown option '--inptu' for detect (did you mean --input?)");
  expect_error("detect --input x.avi --bogus 3", "unknown option '--bogus' for detect");
  expect_error("detect", "--input is required");
}

TEST(Cli, BadConfigExitsWithTwoAndNamesTheKey) {
  const fs::path dir = temp_dir("cli");
  const fs::path cfg = dir / "bad.yaml";
  std::ofstream(cfg) << "camera:\n  width: -5\n";
  const Result r = run("synth --config " + cfg.string() + " --frames 1 -o '' --truth ''");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("camera.width = -5: must be an integer in [16, 8192]"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("markerservo: error: --config = " + cfg.string() +
                          ": camera.width = -5: must be an integer in [16, 8192]"),
            std::string::npos)
      << r.output;
  const Result missing = run("synth --config /nonexistent.yaml");
  EXPECT_EQ(missing.code, 2);
  EXPECT_NE(missing.output.find("--config = /nonexistent.yaml: cannot read this file"),
            std::string::npos);
  const Result scenario = run("synth --scenario spin -o '' --truth ''");
  EXPECT_EQ(scenario.code, 2);
  EXPECT_NE(scenario.output.find("unknown scenario"), std::string::npos);
  const Result size = run("synth --size 12 -o '' --truth ''");
  EXPECT_EQ(size.code, 2);
  EXPECT_NE(size.output.find("--size = \"12\": must be WIDTHxHEIGHT"), std::string::npos);
  fs::remove_all(dir);
}

// Exit code 2 is bad usage: a flag, a config value or an input that is wrong; exit code 1 is
// a run-time failure: the request was right, an output or a device failed. Each message
// names the flag, the value and what was wrong.
TEST(Cli, UsageErrorsExitWithTwoAndRunTimeFailuresWithOne) {
  const fs::path dir = temp_dir("cli");
  const fs::path yaml = dir / "type.yaml";
  std::ofstream(yaml) << "servo:\n  gain_linear: fast\n";
  const fs::path garbage = dir / "garbage.avi";
  std::ofstream(garbage) << std::string(5000, 'x');
  struct Case {
    std::string args;
    int code;
    std::string message;
  };
  const std::vector<Case> cases = {
      {"board --dpi 20", 2, "markerservo: error: --dpi = 20: must be a number in [50, 2400]"},
      {"synth --bogus", 2, "markerservo: error: unknown option '--bogus' for synth"},
      {"synth --frames 1 -o '' --truth '' --config " + yaml.string(), 2,
       "markerservo: error: --config = " + yaml.string() +
           ": servo.gain_linear = \"fast\": must be a number in (0, 100]"},
      {"detect --input " + garbage.string() + " --csv ''", 2,
       "markerservo: error: --input = " + garbage.string() + ": cannot open this video"},
      {"synth --scenario spin -o '' --truth ''", 2,
       "markerservo: error: --scenario = \"spin\": unknown scenario; known are axes, combined, "
       "shake, far, tilt, edge, occluded, still, ramp, tour, violent-shake, light, steep"},
      {"eval --input synth:axes:clean --frames 2 --wrong-px 1", 2,
       "markerservo: error: --wrong-px = 1: must be in [--accurate-px = 1.5, 10000) px"},
      {"board --png /nonexistent/dir/b.png", 1,
       "markerservo: failed: --png = /nonexistent/dir/b.png: cannot write this file (No such "
       "file or directory)"},
      {"synth --frames 1 -o '' --truth /nonexistent/dir/t.csv", 1,
       "markerservo: failed: --truth = /nonexistent/dir/t.csv: cannot write this file"},
      {"detect --input synth:axes --frames 1 --csv /nonexistent/dir/d.csv", 1,
       "markerservo: failed: --csv = /nonexistent/dir/d.csv: cannot write this file"},
  };
  for (const Case& c : cases) {
    const Result r = run(c.args);
    EXPECT_EQ(r.code, c.code) << c.args << ": " << r.output;
    EXPECT_NE(r.output.find(c.message + "\n"), std::string::npos) << c.args << ": " << r.output;
  }
  fs::remove_all(dir);
}

TEST(Cli, SynthWritesWhatItSays) {
  const fs::path dir = temp_dir("cli");
  const Result r = run("synth --scenario tilt --lighting morning --frames 5 --size 320x240 -o " +
                       (dir / "t.avi").string() + " --truth " + (dir / "t.csv").string());
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("5 frames"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(dir / "t.avi"));
  EXPECT_TRUE(fs::exists(dir / "t.csv"));
  const Result list = run("synth --list");
  EXPECT_EQ(list.code, 0);
  EXPECT_NE(list.output.find("occluded"), std::string::npos);
  fs::remove_all(dir);
}

// The README's formats: .avi (Motion JPEG), .mkv (FFV1), .mp4, written by synth -o and by
// detect --annotated, and read back with their frame count and size.
TEST(Cli, SynthAndDetectWriteEveryVideoFormat) {
  const fs::path dir = temp_dir("cli") / "formats";
  fs::create_directories(dir);
  const auto expect_video = [](const fs::path& file, int frames) {
    cv::VideoCapture capture(file.string());
    ASSERT_TRUE(capture.isOpened()) << file;
    EXPECT_EQ(capture.get(cv::CAP_PROP_FRAME_WIDTH), 320) << file;
    EXPECT_EQ(capture.get(cv::CAP_PROP_FRAME_HEIGHT), 240) << file;
    int read = 0;
    for (cv::Mat frame; capture.read(frame);) ++read;
    EXPECT_EQ(read, frames) << file;
  };
  for (const std::string ext : {".avi", ".mkv", ".mp4"}) {
    const fs::path video = dir / ("t" + ext), annotated = dir / ("ann" + ext);
    const Result synth = run("synth --scenario still --frames 5 --size 320x240 -o " +
                             video.string() + " --truth ''");
    ASSERT_EQ(synth.code, 0) << ext << ": " << synth.output;
    EXPECT_EQ(synth.output.find("unsupported parameters"), std::string::npos) << synth.output;
    expect_video(video, 5);
    const Result detect =
        run("detect --input " + video.string() + " --csv '' --annotated " + annotated.string());
    ASSERT_EQ(detect.code, 0) << ext << ": " << detect.output;
    EXPECT_NE(detect.output.find("detect: 5 frames"), std::string::npos) << detect.output;
    expect_video(annotated, 5);
  }
  fs::remove_all(dir);
}

// The product's output speaks of its own figures, not of the project's issue tracker.
TEST(Cli, BenchOutputNamesNoIssue) {
  if (run("bench --help").code != 0) GTEST_SKIP() << "built without the benchmarks";
  const Result r = run("bench --frames 5 --repeat 1 --sizes 160x120");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("targets (PRODUCT.md, wall-clock medians)"), std::string::npos)
      << r.output;
  EXPECT_EQ(r.output.find("issue"), std::string::npos) << r.output;
}

// A short latency run at both rates: a table row each, and in the JSON every frame measured
// or superseded, with figures in order and the send no earlier than the command.
TEST(Cli, BenchLatencyMeasuresBothRatesThroughTheLoopToItsSink) {
  if (run("bench --help").code != 0) GTEST_SKIP() << "built without the benchmarks";
  const fs::path dir = temp_dir("cli_bench_latency");
  const fs::path json = dir / "latency.json";
  const Result r =
      run("bench --latency --seconds 1 --frames 6 --sizes 320x240 --json " + json.string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("capture->command ms"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("\n30 fps "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("\n60 fps "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("its sink udp:127.0.0.1:"), std::string::npos) << r.output;
  std::ifstream in(json);
  const nlohmann::json j = nlohmann::json::parse(in);
  ASSERT_EQ(j["rates"].size(), 2u);
  for (const auto& rate : j["rates"]) {
    const double fps = rate["fps"];
    EXPECT_EQ(rate["frames"].get<int>(), static_cast<int>(fps)) << rate.dump();
    const auto& command = rate["capture_to_command"];
    EXPECT_EQ(command["count"].get<int>() + rate["superseded"].get<int>(),
              rate["frames"].get<int>());
    const double median = command["median_ms"], p95 = command["p95_ms"], max = command["max_ms"];
    EXPECT_GE(median, 0.0);
    EXPECT_LE(median, p95);
    EXPECT_LE(p95, max);
    EXPECT_LT(max, 1000.0) << rate.dump();
    EXPECT_GE(rate["capture_to_sent"]["median_ms"].get<double>(), median) << rate.dump();
    EXPECT_GT(rate["received"].get<int>(), 0) << rate.dump();
  }
  const Result bad = run("bench --latency --rates 30,fast");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.output.find("--rates = \"30,fast\": \"fast\" must be a frame rate in (0, 1000]"),
            std::string::npos)
      << bad.output;
  fs::remove_all(dir);
}

TEST(Cli, BoardWritesPngAndPdf) {
  const fs::path dir = temp_dir("cli");
  const Result r =
      run("board --png " + (dir / "b.png").string() + " --pdf " + (dir / "b.pdf").string());
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_GT(fs::file_size(dir / "b.png"), 1000u);
  EXPECT_GT(fs::file_size(dir / "b.pdf"), 500u);
  EXPECT_EQ(run("board --dpi 20").code, 2);
  fs::remove_all(dir);
}

}  // namespace
