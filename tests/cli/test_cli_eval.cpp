// `detect` and `eval` through the real binary: outputs, figures and error messages.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/videoio.hpp>
#include <sstream>
#include <string>

#include "run_cli.hpp"
#include "support/temp_dir.hpp"

namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;

using Result = markerservo::test::CliResult;
using markerservo::test::read_text;
using markerservo::test::temp_dir;

Result run(const std::string& args) { return markerservo::test::run_cli(args); }

// Footage rendered once for all tests: 24 frames of the board held still, 320x240.
class CliEval : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = temp_dir("cli_eval");
    const Result r = run("synth --scenario still --lighting clean --frames 24 --size 320x240 -o " +
                         video().string() + " --truth " + truth().string());
    ASSERT_EQ(r.code, 0) << r.output;
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  static fs::path video() { return dir_ / "still.avi"; }
  static fs::path truth() { return dir_ / "still.csv"; }

  static fs::path dir_;
};

fs::path CliEval::dir_;

TEST_F(CliEval, HelpSucceeds) {
  for (const char* cmd : {"detect", "eval"}) {
    const Result r = run(std::string(cmd) + " --help");
    EXPECT_EQ(r.code, 0) << r.output;
    EXPECT_THAT(r.output, HasSubstr("--input"));
  }
  EXPECT_THAT(run("--help").output, HasSubstr("eval"));
}

TEST_F(CliEval, AConfigsCameraIsScaledToFramesOfItsAspectAndRefusedForAnother) {
  const fs::path same = dir_ / "camera_4x3.yaml";
  std::ofstream(same) << "camera: {width: 640, height: 480, fx: 600, fy: 602, cx: 321.5, "
                         "cy: 239.5}\n";
  Result r = run("detect --config " + same.string() + " --input " + video().string() + " --csv " +
                 (dir_ / "scaled.csv").string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("detect: frames are 320x240: the camera of " + same.string() +
                                  " (640x480) scaled to them (fx 300.0, fy 301.0, cx 160.5, "
                                  "cy 119.5)"));
  const fs::path other = dir_ / "camera_16x9.yaml";
  std::ofstream(other) << "camera: {width: 1280, height: 720, hfov_deg: 70}\n";
  r = run("detect --config " + other.string() + " --input " + video().string() + " --csv " +
          (dir_ / "refused.csv").string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("frames are 320x240, the camera of " + other.string() +
                                  " is 1280x720: another aspect ratio, which no scaling of its "
                                  "intrinsics fits; calibrate the camera at the frames' size"));
}

TEST_F(CliEval, DetectWritesTheCsvAndAnAnnotatedVideo) {
  const fs::path csv = dir_ / "d.csv";
  const fs::path annotated = dir_ / "annotated.avi";
  const Result r = run("detect --input " + video().string() + " --csv " + csv.string() +
                       " --annotated " + annotated.string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("frames are 320x240: the default camera scaled to them"));
  EXPECT_THAT(r.output, HasSubstr("detect: 24 frames, all four markers found in "));
  EXPECT_THAT(r.output, HasSubstr("ms per frame on average (fast detector)"));

  const std::string text = read_text(csv);
  EXPECT_EQ(text.rfind("frame,marker,found,u,v,status,size_px\n0,A,", 0), 0u)
      << text.substr(0, 200);
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 1 + 24 * 4);
  EXPECT_THAT(text, HasSubstr("\n23,D,"));

  cv::VideoCapture capture(annotated.string());
  ASSERT_TRUE(capture.isOpened());
  EXPECT_EQ(capture.get(cv::CAP_PROP_FRAME_COUNT), 24);
  EXPECT_EQ(capture.get(cv::CAP_PROP_FRAME_WIDTH), 320);
}

TEST_F(CliEval, EvalReportsTheFiguresFromVideoOrCsvAlike) {
  const fs::path report = dir_ / "report";
  const fs::path json = dir_ / "eval.json";
  const Result r =
      run("eval --input " + video().string() + " --truth " + truth().string() + " --report " +
          report.string() + " --json " + json.string() + " --detector reference");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("| frames | 24 | 616 | 574 | 750 |"));
  EXPECT_THAT(r.output, HasSubstr("| wrong detection | "));
  EXPECT_THAT(r.output, HasSubstr("eval: report " + (report / "report.md").string()));
  EXPECT_THAT(read_text(report / "report.md"), HasSubstr("reference detector"));
  EXPECT_GT(fs::file_size(report / "error_timeline.png"), 5000u);
  EXPECT_GT(fs::file_size(report / "found_strip.png"), 2000u);
  const nlohmann::json j = nlohmann::json::parse(read_text(json));
  EXPECT_EQ(j.at("frames"), 24);
  EXPECT_EQ(j.at("timeline").size(), 24u);
  EXPECT_TRUE(j.contains("mean_ms"));

  // The CSV of detect, evaluated, gives the same figures.
  const fs::path csv = dir_ / "ref.csv";
  ASSERT_EQ(
      run("detect --detector reference --input " + video().string() + " --csv " + csv.string())
          .code,
      0);
  const fs::path json_csv = dir_ / "eval_csv.json";
  const Result from_csv = run("eval --detections " + csv.string() + " --truth " + truth().string() +
                              " --json " + json_csv.string());
  ASSERT_EQ(from_csv.code, 0) << from_csv.output;
  const nlohmann::json k = nlohmann::json::parse(read_text(json_csv));
  for (const char* key : {"frames", "one_missed", "two_or_more_missed", "wrong", "detected"}) {
    EXPECT_EQ(k.at(key), j.at(key)) << key;
  }
  EXPECT_NEAR(k.at("error_px").at("rms").get<double>(), j.at("error_px").at("rms").get<double>(),
              1e-4);
  EXPECT_FALSE(k.contains("mean_ms"));
}

TEST_F(CliEval, EvalOfASynthInputNeedsNoTruthFile) {
  const Result r = run("eval --input synth:still:clean:3 --frames 4 --no-tracking");
  ASSERT_EQ(r.code, 0) << r.output;
  // The frames evaluated lead the header; the source is named once, not on stderr again.
  EXPECT_THAT(r.output, HasSubstr("eval: 4 frames of synth still under clean light, seed 3"));
  EXPECT_EQ(r.output.find("synth still under clean light"),
            r.output.rfind("synth still under clean light"))
      << r.output;
  EXPECT_THAT(r.output, HasSubstr("| frames | 4 | 616 |"));
  // --frames also cuts a longer truth file.
  const Result cut =
      run("eval --input " + video().string() + " --truth " + truth().string() + " --frames 5");
  ASSERT_EQ(cut.code, 0) << cut.output;
  EXPECT_THAT(cut.output, HasSubstr("| frames | 5 | 616 |"));
}

TEST_F(CliEval, BadUsageExitsWithTwoAndSaysWhy) {
  Result r = run("detect --input /nonexistent/clip.avi");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.output, HasSubstr("--input = /nonexistent/clip.avi: no such file or folder"));

  const fs::path garbage = dir_ / "garbage.avi";
  std::ofstream(garbage) << std::string(5000, 'x');
  r = run("detect --input " + garbage.string() + " --csv ''");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.output, HasSubstr("--input = " + garbage.string() + ": cannot open this video"));

  r = run("detect --input " + video().string() + " --annotated out.gif");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.output, HasSubstr("--annotated = out.gif: unknown video type \".gif\""));

  EXPECT_EQ(run("detect --input " + video().string() + " --detector magic").code, 2);
  EXPECT_EQ(run("detect").code, 2);

  r = run("eval --truth " + truth().string());
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.output, HasSubstr("--input or --detections: give exactly one"));
  EXPECT_EQ(run("eval --input " + video().string() + " --detections x.csv").code, 2);

  r = run("eval --input " + video().string());
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.output, HasSubstr("--truth: required, unless --input is synth:"));

  // A truth of other footage: 24 frames detected, 2 in the truth.
  const fs::path short_truth = dir_ / "short.csv";
  ASSERT_EQ(
      run("synth --scenario still --frames 2 --size 320x240 -o '' --truth " + short_truth.string())
          .code,
      0);
  r = run("eval --input " + video().string() + " --truth " + short_truth.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.output, HasSubstr("detections have 24 frames, the truth 2"));

  const fs::path bad_csv = dir_ / "bad.csv";
  std::ofstream(bad_csv) << "frame,marker,found,u,v\n0,A,1,x,2\n";
  r = run("eval --detections " + bad_csv.string() + " --truth " + truth().string());
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.output, HasSubstr("line 2, column 4 (u) = \"x\": not a finite number"));

  r = run("eval --input " + video().string() + " --truth " + truth().string() +
          " --accurate-px -1");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.output, HasSubstr("--accurate-px = -1: must be in (0, 1000) px"));
}

// What would fail after the last frame fails before the first: no progress line is printed.
TEST_F(CliEval, EvalChecksTruthAndReportBeforeTheFrames) {
  Result r = run("eval --input " + video().string());
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.output,
              HasSubstr("markerservo: error: --truth: required, unless --input is synth:"));
  EXPECT_THAT(r.output, Not(HasSubstr("frames (")));
  const fs::path not_a_folder = dir_ / "plain_file";
  std::ofstream(not_a_folder) << "x";
  r = run("eval --input " + video().string() + " --truth " + truth().string() + " --report " +
          (not_a_folder / "report").string());
  EXPECT_EQ(r.code, 1);  // an output that cannot be written: a run-time failure
  EXPECT_THAT(r.output,
              HasSubstr("markerservo: failed: --report = " + (not_a_folder / "report").string() +
                        ": cannot write into this folder"));
  EXPECT_THAT(r.output, Not(HasSubstr("frames (")));
  r = run("eval --input " + video().string() + " --truth " + truth().string() + " --json " +
          (not_a_folder / "e.json").string());
  EXPECT_EQ(r.code, 1);
  EXPECT_THAT(r.output, HasSubstr("markerservo: failed: --json = " +
                                  (not_a_folder / "e.json").string() + ": cannot write this file"));
  EXPECT_THAT(r.output, Not(HasSubstr("frames (")));
}

// The closed loop on the arm (the default) and free-flying: the summary, the outcomes, the
// per-trial JSON, and bad values named.
TEST(CliClosedLoop, ArmAndFreeCamerasPrintTheirFigures) {
  Result r = run("eval --closed-loop --trials 4");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("camera on the simulated arm (TCP at the armed board centre, "
                                  "axes [z, -x, -y, rz, -rx, -ry] from the camera mount): 4 of "
                                  "4 trials converged (100.00 %)"));
  EXPECT_THAT(r.output, HasSubstr("outcomes: converged 4, lost 0, joint_limit 0, singular 0, "
                                  "timeout 0"));
  EXPECT_THAT(r.output, HasSubstr("largest command 0.250 m/s"));

  r = run("eval --closed-loop --trials 4 --closed-loop-camera free");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("free-flying camera: 4 of 4 trials converged"));
  EXPECT_THAT(r.output, ::testing::Not(HasSubstr("eval: arm:")));

  // The configured identity map drives the camera away: every trial listed with its outcome.
  const fs::path json = markerservo::test::test_dir("cli_eval") / "loop.json";
  r = run("eval --closed-loop --trials 2 --closed-loop-axes config --json " + json.string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("axes [x, y, z, rx, ry, rz] from the config): 0 of 2"));
  EXPECT_THAT(r.output, HasSubstr("eval: trial 0: "));
  EXPECT_THAT(r.output, HasSubstr("eval: trial 1: "));
  const nlohmann::json j = nlohmann::json::parse(read_text(json));
  fs::remove_all(json.parent_path());
  EXPECT_EQ(j["converged"], 0);
  ASSERT_EQ(j["trials"].size(), 2u);
  EXPECT_NE(j["trials"][0]["outcome"], "converged");
  EXPECT_EQ(j["options"]["camera"], "arm");

  r = run("eval --closed-loop --closed-loop-camera moon");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.output, HasSubstr("--closed-loop-camera"));
  EXPECT_EQ(run("eval --closed-loop --closed-loop-tcp wrist").code, 2);
}

// The comparison of board kinds on the tour's first 40 frames (its still board, then the
// start of the move along x): every kind finds the clean board, every figure is in the JSON
// and the report has a plot per phase.
TEST(CliEvalCompare, EveryKindFindsTheBoardAndEveryFigureIsInTheJson) {
  const fs::path dir = markerservo::test::test_dir("cli_eval");
  const fs::path json = dir / "compare.json";
  const fs::path report = dir / "compare";
  const Result r =
      run("eval --compare colour,aruco,apriltag --input synth:tour:clean:2 --frames 40 --json " +
          json.string() + " --report " + report.string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("eval: Board kinds compared on 40 frames of synth tour under "
                                  "clean light, seed 2"));
  EXPECT_THAT(r.output, HasSubstr("| all | colour | 40 | 100.0 % | 0 |"));
  EXPECT_THAT(r.output, HasSubstr("| all | aruco | 40 | 100.0 % | 0 |"));
  EXPECT_THAT(r.output, HasSubstr("| all | apriltag | 40 | 100.0 % | 0 |"));
  EXPECT_THAT(r.output, HasSubstr("eval: apriltag: 40/40 frames"));  // progress, on stderr

  const nlohmann::json j = nlohmann::json::parse(read_text(json));
  ASSERT_EQ(j.at("kinds").size(), 3u);
  EXPECT_EQ(j["kinds"][0]["kind"], "colour");
  EXPECT_EQ(j["kinds"][1]["kind"], "aruco");
  EXPECT_EQ(j["kinds"][1]["dictionary"], "4x4_50");
  EXPECT_EQ(j["kinds"][2]["kind"], "apriltag");
  EXPECT_EQ(j["kinds"][2]["family"], "tag36h11");
  for (const nlohmann::json& k : j["kinds"]) {
    const std::string kind = k["kind"];
    std::vector<nlohmann::json> rows{k.at("all")};
    for (const nlohmann::json& p : k.at("phases")) rows.push_back(p);
    ASSERT_EQ(rows.size(), 3u) << kind;  // all, still, x
    EXPECT_EQ(k["phases"][0]["phase"], "still");
    EXPECT_EQ(k["phases"][1]["phase"], "x");
    for (const nlohmann::json& row : rows) {
      for (const char* key :
           {"frames", "detection_rate", "error_free_rate", "one_missed", "two_or_more_missed",
            "wrong_frames", "centre_error_px", "creep", "feel", "twist", "detect_ms"}) {
        EXPECT_TRUE(row.contains(key)) << kind << " " << key;
      }
      EXPECT_GT(row["detection_rate"].get<double>(), 0.9) << kind;
      EXPECT_EQ(row["wrong_frames"], 0) << kind;
      EXPECT_LT(row["centre_error_px"]["rms"].get<double>(), 0.5) << kind;
      EXPECT_GT(row["centre_error_px"]["p95"].get<double>(), 0) << kind;
      for (const char* key : {"jitter", "lag_frames", "lag_ms", "worst_lag_frames"}) {
        EXPECT_TRUE(row["feel"].contains(key)) << kind << " " << key;
      }
      for (const char* key : {"own", "r_squared", "worst_own", "worst_cross", "summary"}) {
        EXPECT_TRUE(row["twist"].contains(key)) << kind << " " << key;
      }
      EXPECT_GT(row["detect_ms"]["tracking_median"].get<double>(), 0) << kind;
      EXPECT_GT(row["detect_ms"]["full_frame_median"].get<double>(), 0) << kind;
    }
    // Held still after arming: still frames, none of them commanding.
    EXPECT_GT(k["all"]["creep"]["still_frames"].get<int>(), 10) << kind;
    EXPECT_EQ(k["all"]["creep"]["commanding"], 0) << kind;
    EXPECT_EQ(k["all"]["frames"], 40);
  }
  EXPECT_THAT(read_text(report / "report.md"), HasSubstr("| still | aruco | 30 | 100.0 % | 0 |"));
  for (const char* png : {"compare_00_all.png", "compare_01_still.png", "compare_02_x.png"}) {
    EXPECT_GT(fs::file_size(report / png), 5000u) << png;
  }
  fs::remove_all(dir);
}

TEST(CliEvalCompare, BadKindsAndInputsExitWithTwoAndSayWhy) {
  Result r = run("eval --compare colour,arucco --input synth:still:clean --frames 2");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.output, HasSubstr("--compare = colour,arucco: \"arucco\" is not a board kind; "
                                  "must be one of colour, aruco, apriltag"));
  r = run("eval --compare aruco,aruco --input synth:still:clean --frames 2");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.output, HasSubstr("--compare = aruco,aruco: board kind \"aruco\" is named twice"));
  r = run("eval --compare colour --detections some.csv");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.output, HasSubstr("--compare and --detections: the comparison renders and "
                                  "detects each board kind itself"));
  r = run("eval --compare colour --input clip.avi");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.output, HasSubstr("--input = clip.avi: the comparison renders each board kind "
                                  "anew and needs synth:SCENARIO[:LIGHTING[:SEED]]"));
  r = run("eval --compare colour --input synth:still:clean --no-tracking");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.output, HasSubstr("--compare and --no-tracking"));
}

}  // namespace
