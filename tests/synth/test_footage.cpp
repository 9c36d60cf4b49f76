#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <opencv2/videoio.hpp>

#include "markerservo/config/config.hpp"
#include "markerservo/core/error.hpp"
#include "markerservo/synth/footage.hpp"

namespace markerservo {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir(const std::string& name) {
  const fs::path p =
      fs::temp_directory_path() / ("markerservo_test_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

std::string bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

FootageOptions small(const fs::path& dir, int threads) {
  FootageOptions o;
  o.scenario = "shake";
  o.lighting = "evening";
  o.seed = 9;
  o.max_frames = 12;
  o.threads = threads;
  o.video = dir / "v.avi";
  o.images = dir / "frames";
  o.truth = dir / "truth.csv";
  return o;
}

TEST(Footage, WritesAVideoImagesAndTruthThatReadBack) {
  const fs::path dir = temp_dir("footage");
  int calls = 0;
  const FootageSummary s =
      render_footage(default_config(), small(dir, 2), [&](int done, int total) {
        EXPECT_LE(done, total);
        ++calls;
      });
  EXPECT_EQ(s.frames, 12);
  EXPECT_GT(calls, 0);
  cv::VideoCapture cap((dir / "v.avi").string());
  ASSERT_TRUE(cap.isOpened());
  int n = 0;
  cv::Mat f;
  while (cap.read(f)) {
    EXPECT_EQ(f.cols, 640);
    EXPECT_EQ(f.rows, 480);
    ++n;
  }
  EXPECT_EQ(n, 12);
  EXPECT_EQ(std::distance(fs::directory_iterator(dir / "frames"), fs::directory_iterator{}), 12);
  const auto truth = read_truth_csv(dir / "truth.csv");
  ASSERT_EQ(truth.size(), 12u);
  EXPECT_EQ(truth[0].displacement.norm(), 0.0);
  EXPECT_NEAR(truth[11].time, 11 / 30.0, 1e-6);
  fs::remove_all(dir);
}

TEST(Footage, SameSeedSameBytesWhateverTheThreadCount) {
  const fs::path a = temp_dir("det_a");
  const fs::path b = temp_dir("det_b");
  static_cast<void>(render_footage(default_config(), small(a, 1)));
  static_cast<void>(render_footage(default_config(), small(b, 2)));
  EXPECT_EQ(bytes(a / "v.avi"), bytes(b / "v.avi"));
  EXPECT_EQ(bytes(a / "truth.csv"), bytes(b / "truth.csv"));
  EXPECT_EQ(bytes(a / "frames/frame_000007.png"), bytes(b / "frames/frame_000007.png"));
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST(Footage, BadOptionsAreErrorsThatNameTheOption) {
  FootageOptions o;
  o.video = "out.webm";
  try {
    static_cast<void>(render_footage(default_config(), o));
    FAIL();
  } catch (const Error& e) {
    const std::string prefix = "out.webm: unknown video type \".webm\"; use .avi (";
    EXPECT_EQ(std::string(e.what()).substr(0, prefix.size()), prefix);
  }
  o.video = "";
  o.fps = 0;
  EXPECT_THROW(static_cast<void>(render_footage(default_config(), o)), Error);
  o.fps = 30;
  o.lighting = "midnight";
  EXPECT_THROW(static_cast<void>(render_footage(default_config(), o)), Error);
}

}  // namespace
}  // namespace markerservo
