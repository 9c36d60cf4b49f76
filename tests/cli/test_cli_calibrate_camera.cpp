// `markerservo calibrate-camera` on a folder of views rendered by `synth --calibration-views`:
// the camera lines it writes, the comments it keeps, the views and results it refuses.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "markerservo/config/config.hpp"
#include "markerservo/config/config_edit.hpp"
#include "run_cli.hpp"
#include "support/temp_dir.hpp"

namespace {

namespace fs = std::filesystem;
using markerservo::test::have_xvfb;
using markerservo::test::read_text;
using markerservo::test::run_cli;
using markerservo::test::run_in_xvfb;
using markerservo::test::test_dir;

/// The camera the views are rendered with: k1 = -0.2, not the config's 60 degree guess.
constexpr const char* kTruth =
    "camera:\n"
    "  width: 640\n"
    "  height: 480\n"
    "  fx: 600\n"
    "  fy: 606\n"
    "  cx: 324.5\n"
    "  cy: 236\n"
    "  distortion: [-0.2, 0, 0, 0, 0]\n";

void write_file(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

/// Every comment of `text` (from its '#' on), but the one of hfov_deg, which the camera's
/// intrinsics replace.
std::vector<std::string> comments(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  for (std::string line; std::getline(ss, line);) {
    const std::size_t hash = line.find('#');
    if (hash != std::string::npos && line.find("hfov_deg") == std::string::npos) {
      out.push_back(line.substr(hash));
    }
  }
  return out;
}

/// Renders `views` views of the chessboard 9 x 6 into dir/name with `extra` synth options.
fs::path render_views(const fs::path& dir, const std::string& name, int views,
                      const std::string& extra = "") {
  const fs::path truth = dir / "truth.yaml";
  write_file(truth, kTruth);
  const fs::path folder = dir / name;
  const auto r =
      run_cli("synth --config " + truth.string() + " --calibration-views " + folder.string() +
              " --views " + std::to_string(views) + " --supersample 2 " + extra);
  EXPECT_EQ(r.code, 0) << r.output;
  return folder;
}

TEST(CliCalibrateCamera, WritesTheCameraLinesAndKeepsTheComments) {
  const fs::path dir = test_dir("cli_calibrate_camera");
  const fs::path views = render_views(dir, "views", 8);
  const fs::path config = dir / "my.yaml";
  const std::string before =
      std::string(markerservo::default_config_text()) + "# my own note at the end, kept\n";
  write_file(config, before);
  const fs::path coverage = dir / "coverage.png";
  const auto r = run_cli("calibrate-camera --config " + config.string() + " --input " +
                         views.string() + " --write --coverage " + coverage.string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("8 views: 8 taken"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("frame 7: reprojection RMS"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("only its lines changed, comments kept"), std::string::npos) << r.output;

  const std::string after = read_text(config);
  EXPECT_EQ(comments(after), comments(before)) << after;
  EXPECT_EQ(after.find("hfov_deg"), std::string::npos) << after;
  for (const char* key : {"\n  fx: ", "\n  fy: ", "\n  cx: ", "\n  cy: "}) {
    EXPECT_NE(after.find(key), std::string::npos) << key << "\n" << after;
  }
  // Everything after the camera section is as it was.
  EXPECT_EQ(after.substr(after.find("\ncolours:")), before.substr(before.find("\ncolours:")));
  const markerservo::CameraModel c = markerservo::load_config(config).camera;
  EXPECT_NEAR(c.fx, 600, 3.0);
  EXPECT_NEAR(c.fy, 606, 3.03);
  EXPECT_NEAR(c.cx, 324.5, 2.0);
  EXPECT_NEAR(c.cy, 236, 2.0);
  EXPECT_NEAR(c.distortion[0], -0.2, 0.02);

  const cv::Mat picture = cv::imread(coverage.string());
  ASSERT_FALSE(picture.empty());
  EXPECT_EQ(picture.cols, 640);
  EXPECT_EQ(picture.rows, 480);
}

TEST(CliCalibrateCamera, FewerThanThreeUsableViewsAreRefusedWithExitOne) {
  const fs::path dir = test_dir("cli_calibrate_camera");
  const fs::path views = render_views(dir, "views", 2);
  // A third image that shows no target, and a copy of the first view.
  cv::imwrite((views / "view_002.png").string(),
              cv::Mat(480, 640, CV_8UC3, cv::Scalar(120, 120, 120)));
  fs::copy_file(views / "view_000.png", views / "view_003.png");
  const fs::path config = dir / "my.yaml";
  write_file(config, markerservo::default_config_text());
  const auto r = run_cli("calibrate-camera --config " + config.string() + " --input " +
                         views.string() + " --write --coverage \"\"");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("frame 2: skipped: the whole target is not found"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("frame 3: rejected: a duplicate of frame 0 (moved 0.0 px"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("2 views taken, at least 3 needed"), std::string::npos) << r.output;
  EXPECT_EQ(read_text(config), markerservo::default_config_text());
}

TEST(CliCalibrateCamera, BlurredViewsAreRejected) {
  const fs::path dir = test_dir("cli_calibrate_camera");
  const fs::path views = render_views(dir, "blurred", 3, "--blur-px 2");
  const auto r = run_cli("calibrate-camera --input " + views.string() + " --coverage \"\"");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("frame 0: rejected: blurred (edges"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("3 views: 0 taken, 0 without the whole target, 3 blurred"),
            std::string::npos)
      << r.output;
}

TEST(CliCalibrateCamera, ACharucoBoardCalibratesTheCamera) {
  const fs::path dir = test_dir("cli_calibrate_camera");
  const std::string board = " --pattern charuco --rows 4 --columns 6 --square-mm 30";
  const fs::path views = render_views(dir, "charuco", 6, board);
  const auto r = run_cli("calibrate-camera --input " + views.string() + board +
                         " --coverage \"\" --output " + (dir / "charuco.yaml").string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("a ChArUco board of 6 x 4 inner corners, 30 mm squares, 4x4_50 codes "
                          "of 21 mm"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("6 views: 6 taken"), std::string::npos) << r.output;
  const markerservo::CameraModel c = markerservo::load_config(dir / "charuco.yaml").camera;
  EXPECT_NEAR(c.fx, 600, 6.0);
  EXPECT_NEAR(c.fy, 606, 6.06);
  EXPECT_NEAR(c.distortion[0], -0.2, 0.03);
  // A board OpenCV 4.6 lays out unlike other tools, and an unknown dictionary, are refused.
  auto bad = run_cli("calibrate-camera --input " + views.string() +
                     " --pattern charuco --rows 5 --columns 6");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.output.find("--rows = 5: must be even for a ChArUco target"), std::string::npos)
      << bad.output;
  bad =
      run_cli("calibrate-camera --input " + views.string() + " --pattern charuco --dictionary 9x9");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.output.find("9x9"), std::string::npos) << bad.output;
}

TEST(CliCalibrateCamera, TheWindowTakesViewsOnSpaceOrAutomaticallyAndRefusesADuplicate) {
  if (!have_xvfb()) GTEST_SKIP() << "xvfb-run is not installed (Debian packages xvfb, xauth)";
  const fs::path dir = test_dir("cli_calibrate_camera");
  const fs::path views = render_views(dir, "window", 5);
  // Frame 3 is frame 2 again (names sort view_002.png, view_002_again.png, view_003.png).
  fs::copy_file(views / "view_002.png", views / "view_002_again.png",
                fs::copy_options::overwrite_existing);
  const fs::path shot = dir / "window.png";
  const fs::path out = dir / "window.yaml";
  fs::remove(out);
  // Automatic off at once; space takes frames 1 and 2 and is refused on the duplicate; a
  // turns automatic on again, which takes frames 4 and 5; q ends.
  const auto r = run_in_xvfb("calibrate-camera --input " + views.string() +
                             " --window --keys 'a@0,space@1,space@2,space@3,a@4,q@5' "
                             "--screenshot " +
                             shot.string() + "@3 --coverage \"\" --output " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* line : {"frame 0: automatic taking off", "frame 1: taken", "frame 2: taken",
                           "frame 3: not taken: as frame 2 (moved 0 px)",
                           "frame 4: automatic taking on", "frame 4: taken", "frame 5: taken",
                           "frame 5: taking ended, 4 views taken", "4 views: 4 taken"}) {
    EXPECT_NE(r.output.find(line), std::string::npos) << line << "\n" << r.output;
  }
  EXPECT_EQ(r.output.find("frame 0: taken"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("reprojection RMS"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(out)) << r.output;
  // The screenshot of frame 3: the frame's size, the duplicate's corners in orange, the two
  // taken views' points as coloured dots.
  const cv::Mat image = cv::imread(shot.string());
  ASSERT_FALSE(image.empty()) << r.output;
  EXPECT_EQ(image.size(), cv::Size(640, 480));
  cv::Mat orange;
  cv::inRange(image, cv::Scalar(0, 120, 230), cv::Scalar(40, 160, 255), orange);
  EXPECT_GT(cv::countNonZero(orange), 54 * 10) << "the 54 corners' circles";

  // Esc abandons: nothing written, no calibration.
  fs::remove(out);
  const auto esc =
      run_in_xvfb("calibrate-camera --input " + views.string() +
                      " --window --keys 'esc@2' --coverage \"\" --output " + out.string(),
                  1000);
  EXPECT_EQ(esc.code, 0) << esc.output;
  EXPECT_NE(esc.output.find("frame 2: abandoned (Esc), nothing written"), std::string::npos)
      << esc.output;
  EXPECT_EQ(esc.output.find("reprojection RMS"), std::string::npos) << esc.output;
  EXPECT_FALSE(fs::exists(out));
}

TEST(CliCalibrateCamera, BadInputsNameWhatWasWrong) {
  const fs::path dir = test_dir("cli_calibrate_camera");
  auto r = run_cli("calibrate-camera --input " + (dir / "missing").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("--input = " + (dir / "missing").string() + ": no such file or folder"),
            std::string::npos)
      << r.output;
  r = run_cli("calibrate-camera --input " + dir.string() + " --pattern hexagons");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("hexagons"), std::string::npos) << r.output;
  r = run_cli("calibrate-camera --input " + dir.string() + " --rows 1");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("--rows = 1: must be an integer in [2, 50]"), std::string::npos)
      << r.output;
  // A 1x1 image: no target in it, refused as too few views, no crash.
  fs::create_directories(dir / "tiny");
  cv::imwrite((dir / "tiny" / "one.png").string(), cv::Mat(1, 1, CV_8UC3, cv::Scalar(0, 0, 0)));
  r = run_cli("calibrate-camera --input " + (dir / "tiny").string() + " --coverage \"\"");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("0 views taken, at least 3 needed"), std::string::npos) << r.output;
}

}  // namespace
