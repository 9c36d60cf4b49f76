#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <thread>

#include "markerservo/core/error.hpp"
#include "markerservo/source/frame_source.hpp"
#include "markerservo/synth/footage.hpp"
#include "markerservo/synth/synth_source.hpp"
#include "support/temp_dir.hpp"

namespace markerservo {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

class FrameSourceTest : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = test::test_dir("source"); }
  void TearDown() override { fs::remove_all(dir_); }

  // A frame whose colour encodes its index, so the order can be checked after decoding.
  static cv::Mat numbered_frame(int i, cv::Size size = {64, 48}) {
    return cv::Mat(size, CV_8UC3, cv::Scalar(20 * i, 255 - 20 * i, 100));
  }

  fs::path dir_;
};

std::string error_of(const std::string& spec, const Config& config = default_config()) {
  try {
    (void)open_input(spec, config);
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

TEST_F(FrameSourceTest, ReadsBackAMotionJpegVideo) {
  const fs::path path = dir_ / "clip.avi";
  {
    cv::VideoWriter writer(path.string(), cv::CAP_OPENCV_MJPEG,
                           cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25.0, {64, 48});
    ASSERT_TRUE(writer.isOpened());
    for (int i = 0; i < 10; ++i) writer.write(numbered_frame(i));
  }
  const std::unique_ptr<FrameSource> source = open_source(path.string());
  EXPECT_EQ(source->size(), cv::Size(64, 48));
  EXPECT_NEAR(source->fps(), 25.0, 1e-6);
  ASSERT_TRUE(source->frame_count().has_value());
  EXPECT_EQ(*source->frame_count(), 10);
  EXPECT_THAT(source->description(), HasSubstr("clip.avi (64x48, 25 fps)"));
  int n = 0;
  while (std::optional<cv::Mat> frame = source->next()) {
    ASSERT_EQ(frame->type(), CV_8UC3);
    ASSERT_EQ(frame->size(), cv::Size(64, 48));
    // JPEG changes pixels a little; the index survives in the mean colour.
    const cv::Scalar mean = cv::mean(*frame);
    EXPECT_NEAR(mean[0], 20 * n, 4) << "frame " << n;
    EXPECT_NEAR(mean[1], 255 - 20 * n, 4) << "frame " << n;
    ++n;
  }
  EXPECT_EQ(n, 10);
  EXPECT_FALSE(source->next().has_value());
  EXPECT_EQ(source->skipped(), 0);
  EXPECT_FALSE(source->truth().has_value());
}

TEST_F(FrameSourceTest, ReadsALosslessVideoExactly) {
  const fs::path path = dir_ / "clip.mkv";
  {
    cv::VideoWriter writer(path.string(), cv::CAP_FFMPEG,
                           cv::VideoWriter::fourcc('F', 'F', 'V', '1'), 30.0, {64, 48});
    ASSERT_TRUE(writer.isOpened()) << "OpenCV without FFmpeg cannot write FFV1";
    for (int i = 0; i < 5; ++i) writer.write(numbered_frame(i));
  }
  const std::unique_ptr<FrameSource> source = open_source(path.string());
  for (int i = 0; i < 5; ++i) {
    const std::optional<cv::Mat> frame = source->next();
    ASSERT_TRUE(frame.has_value()) << i;
    EXPECT_EQ(cv::norm(*frame, numbered_frame(i), cv::NORM_INF), 0.0) << i;
  }
  EXPECT_FALSE(source->next().has_value());
}

TEST_F(FrameSourceTest, MissingFileNamesTheSpec) {
  const std::string spec = (dir_ / "nothing.avi").string();
  EXPECT_EQ(error_of(spec), spec + ": no such file or folder");
  EXPECT_EQ(error_of(""), "\"\": names no video, folder, image pattern or synth:");
}

TEST_F(FrameSourceTest, GarbageVideoIsAnErrorNamingTheSpec) {
  const fs::path path = dir_ / "garbage.avi";
  {
    std::ofstream out(path, std::ios::binary);
    for (int i = 0; i < 20000; ++i) out.put(static_cast<char>((i * 7919 + 13) % 251));
  }
  EXPECT_EQ(error_of(path.string()), path.string() + ": cannot open this video");
  // An empty file too.
  const fs::path empty = dir_ / "empty.mp4";
  std::ofstream(empty).flush();
  EXPECT_EQ(error_of(empty.string()), empty.string() + ": cannot open this video");
  // A real video cut short after its header: opens, but no frame decodes.
  const fs::path cut = dir_ / "cut.avi";
  {
    cv::VideoWriter writer(cut.string(), cv::CAP_OPENCV_MJPEG,
                           cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25.0, {64, 48});
    ASSERT_TRUE(writer.isOpened());
    for (int i = 0; i < 3; ++i) writer.write(numbered_frame(i));
  }
  fs::resize_file(cut, 400);
  const std::string message = error_of(cut.string());
  EXPECT_THAT(message, ::testing::AnyOf(cut.string() + ": cannot open this video",
                                        cut.string() + ": no frame of this video can be decoded"));
}

TEST_F(FrameSourceTest, FolderIsReadInNameOrderAndOddImagesAreConvertedOrSkipped) {
  // Written out of order; read as 0.png, 1.png, ... by name.
  for (int i : {3, 0, 2, 1})
    ASSERT_TRUE(cv::imwrite((dir_ / fmt::format("{}.png", i)).string(), numbered_frame(i)));
  cv::Mat grey(48, 64, CV_8UC1, cv::Scalar(77));
  ASSERT_TRUE(cv::imwrite((dir_ / "4_grey.png").string(), grey));
  cv::Mat deep(48, 64, CV_16UC3, cv::Scalar(257 * 10, 257 * 20, 257 * 30));
  ASSERT_TRUE(cv::imwrite((dir_ / "5_deep.png").string(), deep));
  cv::Mat alpha(48, 64, CV_8UC4, cv::Scalar(1, 2, 3, 128));
  ASSERT_TRUE(cv::imwrite((dir_ / "6_alpha.png").string(), alpha));
  std::ofstream(dir_ / "7_broken.png") << "not a png at all";
  std::ofstream(dir_ / "notes.txt") << "ignored: not an image";

  const std::unique_ptr<FrameSource> source = open_source(dir_.string());
  EXPECT_EQ(source->frame_count(), 8);
  EXPECT_EQ(source->size(), cv::Size(64, 48));
  EXPECT_NEAR(source->fps(), 30.0, 1e-9);
  std::vector<cv::Mat> frames;
  while (std::optional<cv::Mat> f = source->next()) frames.push_back(*f);
  ASSERT_EQ(frames.size(), 7u);
  for (const cv::Mat& f : frames) EXPECT_EQ(f.type(), CV_8UC3);
  for (int i = 0; i < 4; ++i)
    EXPECT_EQ(cv::norm(frames[i], numbered_frame(i), cv::NORM_INF), 0.0) << i;
  EXPECT_EQ(frames[4].at<cv::Vec3b>(0, 0), cv::Vec3b(77, 77, 77));
  EXPECT_EQ(frames[5].at<cv::Vec3b>(0, 0), cv::Vec3b(10, 20, 30));
  EXPECT_EQ(frames[6].at<cv::Vec3b>(0, 0), cv::Vec3b(1, 2, 3));
  EXPECT_EQ(source->skipped(), 1);
}

TEST_F(FrameSourceTest, EmptyFolderIsAnError) {
  std::ofstream(dir_ / "readme.txt") << "no images here";
  EXPECT_THAT(error_of(dir_.string()),
              HasSubstr(dir_.string() + ": no images in this folder (.png, .jpg"));
  std::ofstream(dir_ / "a.png") << "broken";
  EXPECT_EQ(error_of(dir_.string()), dir_.string() + ": none of its 1 images can be decoded");
}

TEST_F(FrameSourceTest, PrintfPatternCountsUntilTheFirstGap) {
  // No frame 0: the sequence starts at 1 and stops before the gap at 4.
  for (int i : {1, 2, 3, 5}) {
    ASSERT_TRUE(
        cv::imwrite((dir_ / fmt::format("frame_{:03d}.png", i)).string(), numbered_frame(i)));
  }
  const std::unique_ptr<FrameSource> source = open_source((dir_ / "frame_%03d.png").string());
  EXPECT_EQ(source->frame_count(), 3);
  for (int i = 1; i <= 3; ++i) {
    const std::optional<cv::Mat> f = source->next();
    ASSERT_TRUE(f.has_value());
    EXPECT_EQ(cv::norm(*f, numbered_frame(i), cv::NORM_INF), 0.0) << i;
  }
  EXPECT_FALSE(source->next().has_value());

  // Without a width, numbers are not padded: plain0 .. plain10.
  for (int i = 0; i <= 10; ++i) {
    ASSERT_TRUE(cv::imwrite((dir_ / fmt::format("plain{}.png", i)).string(), numbered_frame(i)));
  }
  EXPECT_EQ(open_source((dir_ / "plain%d.png").string())->frame_count(), 11);
}

TEST_F(FrameSourceTest, PatternErrorsNameTheSpec) {
  const std::string none = (dir_ / "f_%04d.png").string();
  EXPECT_EQ(error_of(none),
            fmt::format("{}: neither {} nor {} exists", none, (dir_ / "f_0000.png").string(),
                        (dir_ / "f_0001.png").string()));
  EXPECT_THAT(error_of((dir_ / "f_%s.png").string()),
              HasSubstr("an image pattern needs exactly one %d, %Nd or %0Nd"));
  EXPECT_THAT(error_of((dir_ / "f_%d_%d.png").string()), HasSubstr("exactly one %d"));
}

TEST_F(FrameSourceTest, SingleImageIsASequenceOfOne) {
  const fs::path path = dir_ / "one.jpg";
  ASSERT_TRUE(cv::imwrite(path.string(), numbered_frame(2)));
  const std::unique_ptr<FrameSource> source = open_source(path.string());
  EXPECT_EQ(source->frame_count(), 1);
  EXPECT_TRUE(source->next().has_value());
  EXPECT_FALSE(source->next().has_value());
}

Config small_config() {
  Config c = default_config();
  c.camera = CameraModel::from_fov(160, 120, c.camera.hfov_deg());
  return c;
}

TEST_F(FrameSourceTest, SynthRendersTheFramesAndTruthOfSynth) {
  const Config config = small_config();
  FootageOptions o;
  o.scenario = "shake";
  o.lighting = "evening";
  o.seed = 7;
  o.max_frames = 3;
  o.images = dir_ / "png";
  o.truth = dir_ / "truth.csv";
  o.render.supersample = 4;
  (void)render_footage(config, o);
  const std::vector<FrameTruth> truth = read_truth_csv(o.truth);

  const std::unique_ptr<FrameSource> source = open_input("synth:shake:evening:7", config);
  EXPECT_EQ(source->size(), cv::Size(160, 120));
  EXPECT_NEAR(source->fps(), 30.0, 1e-9);
  EXPECT_EQ(source->frame_count(), footage_frames(Scenario("shake", 7), 30.0, 0));
  EXPECT_EQ(source->description(), "synth shake under evening light, seed 7 (160x120, 331 frames)");
  EXPECT_FALSE(source->truth().has_value());
  for (int i = 0; i < 3; ++i) {
    const std::optional<cv::Mat> frame = source->next();
    ASSERT_TRUE(frame.has_value());
    const cv::Mat written = cv::imread((o.images / fmt::format("frame_{:06d}.png", i)).string());
    EXPECT_EQ(cv::norm(*frame, written, cv::NORM_INF), 0.0) << "frame " << i;
    const std::optional<FrameTruth> t = source->truth();
    ASSERT_TRUE(t.has_value());
    EXPECT_EQ(t->frame, i);
    EXPECT_EQ(t->phase, truth[static_cast<std::size_t>(i)].phase);
    for (std::size_t k = 0; k < 4; ++k) {
      EXPECT_NEAR((t->markers[k].uv - truth[static_cast<std::size_t>(i)].markers[k].uv).norm(), 0,
                  1e-4);
    }
  }
}

TEST_F(FrameSourceTest, SynthDefaultsToAfternoonAndSeedOne) {
  const std::unique_ptr<FrameSource> source = open_input("synth:still", small_config());
  EXPECT_THAT(source->description(), HasSubstr("synth still under afternoon light, seed 1"));
}

TEST_F(FrameSourceTest, TheCoreSourcesLeaveSynthToTheSimulationLayer) {
  try {
    (void)open_source("synth:still");
    FAIL() << "open_source opened a synth: spec";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("synth:still: synthetic footage is opened by open_input"));
  }
}

TEST_F(FrameSourceTest, SynthErrorsNameTheSpec) {
  EXPECT_THAT(error_of("synth:spin"),
              HasSubstr("synth:spin: unknown scenario \"spin\"; known are axes, "));
  EXPECT_THAT(error_of("synth:axes:noon"),
              HasSubstr("synth:axes:noon: unknown lighting \"noon\"; known are morning"));
  EXPECT_EQ(error_of("synth:axes:clean:-3"),
            "synth:axes:clean:-3: seed \"-3\" must be a non-negative integer");
  EXPECT_EQ(error_of("synth:"), "synth:: must be synth:SCENARIO[:LIGHTING[:SEED]]");
  EXPECT_EQ(error_of("synth:axes:clean:1:2"),
            "synth:axes:clean:1:2: must be synth:SCENARIO[:LIGHTING[:SEED]]");
}

using Clock = std::chrono::steady_clock;

double seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

/// Reads a recorded source the way a pipeline that falls behind does: the first frame, then
/// 300 ms of nothing, then the rest. Frame i is due at start + i / fps, so frame 1 is handed
/// out about 267 ms after it was due and must look that old to the watchdog, as a camera's
/// frame buffered for that long does. Frames read faster than real time are never in the
/// future.
void expect_playback_capture_times(FrameSource& source) {
  const double period = 1.0 / source.fps();
  ASSERT_TRUE(source.next().has_value());
  const Clock::time_point t0 = source.capture_time();
  EXPECT_LE(seconds(Clock::now() - t0), 0.05);  // the first frame is fresh
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ASSERT_TRUE(source.next().has_value());
  const Clock::time_point handed = Clock::now();
  EXPECT_NEAR(seconds(source.capture_time() - t0), period, 1e-6);
  EXPECT_GE(seconds(handed - source.capture_time()), 0.3 - period - 1e-3);
  // Frame 2, read at once, is as late: its due time, never one in the future.
  ASSERT_TRUE(source.next().has_value());
  const Clock::time_point after = Clock::now();
  EXPECT_LE(source.capture_time(), after);
  EXPECT_NEAR(seconds(source.capture_time() - t0), 2 * period, 1e-6);
}

TEST_F(FrameSourceTest, AVideoReadLateHasTheCaptureTimeItWasDueAt) {
  const fs::path path = dir_ / "clip.avi";
  {
    cv::VideoWriter writer(path.string(), cv::CAP_OPENCV_MJPEG,
                           cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25.0, {64, 48});
    ASSERT_TRUE(writer.isOpened());
    for (int i = 0; i < 5; ++i) writer.write(numbered_frame(i));
  }
  const std::unique_ptr<FrameSource> source = open_source(path.string());
  expect_playback_capture_times(*source);
}

TEST_F(FrameSourceTest, AnImageSequenceReadLateHasTheCaptureTimeItWasDueAt) {
  for (int i = 0; i < 5; ++i) {
    ASSERT_TRUE(cv::imwrite((dir_ / fmt::format("f_{}.png", i)).string(), numbered_frame(i)));
  }
  const std::unique_ptr<FrameSource> source = open_source(dir_.string());
  expect_playback_capture_times(*source);
}

TEST_F(FrameSourceTest, SynthReadLateHasTheCaptureTimeItWasDueAt) {
  const std::unique_ptr<FrameSource> source = open_input("synth:still", small_config());
  expect_playback_capture_times(*source);
}

TEST_F(FrameSourceTest, AReaderFasterThanRealTimeSeesFreshFrames) {
  for (int i = 0; i < 20; ++i) {
    ASSERT_TRUE(cv::imwrite((dir_ / fmt::format("f_{:02d}.png", i)).string(), numbered_frame(i)));
  }
  const std::unique_ptr<FrameSource> source = open_source(dir_.string());
  Clock::time_point previous{};
  while (source->next()) {
    const Clock::time_point now = Clock::now();
    EXPECT_LE(source->capture_time(), now);
    EXPECT_LE(seconds(now - source->capture_time()), 0.05);
    EXPECT_GE(source->capture_time(), previous);
    previous = source->capture_time();
  }
}

// OpenCV's V4L2 backend reports the buffer's CLOCK_MONOTONIC timestamp in milliseconds; it
// is steady_clock's time on Linux. Anything that cannot be such a time is refused.
TEST(V4l2Timestamp, MapsMonotonicMillisecondsOntoTheSteadyClock) {
  const Clock::time_point now = Clock::now();
  const double now_ms = std::chrono::duration<double, std::milli>(now.time_since_epoch()).count();
  const std::optional<Clock::time_point> t = steady_time_from_v4l2_ms(now_ms - 300, now);
  ASSERT_TRUE(t.has_value());
  EXPECT_NEAR(seconds(now - *t), 0.3, 1e-5);
  // The same clock as clock_gettime(CLOCK_MONOTONIC), which drivers stamp buffers with.
  timespec ts{};
  ASSERT_EQ(::clock_gettime(CLOCK_MONOTONIC, &ts), 0);
  const double mono_ms =
      1000.0 * static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) / 1e6;
  const std::optional<Clock::time_point> m = steady_time_from_v4l2_ms(mono_ms, Clock::now());
  ASSERT_TRUE(m.has_value());
  EXPECT_LE(seconds(Clock::now() - *m), 0.05);
  EXPECT_FALSE(steady_time_from_v4l2_ms(0, now).has_value());  // before the first frame
  EXPECT_FALSE(steady_time_from_v4l2_ms(-5, now).has_value());
  EXPECT_FALSE(steady_time_from_v4l2_ms(std::nan(""), now).has_value());
  EXPECT_FALSE(steady_time_from_v4l2_ms(now_ms + 1, now).has_value());  // the future
  // A driver on CLOCK_REALTIME (milliseconds since 1970) is not mistaken for a fresh frame.
  const double realtime_ms =
      std::chrono::duration<double, std::milli>(std::chrono::system_clock::now().time_since_epoch())
          .count();
  EXPECT_FALSE(steady_time_from_v4l2_ms(realtime_ms, now).has_value());
  EXPECT_FALSE(steady_time_from_v4l2_ms(1e300, now).has_value());
}

TEST(ToBgr8, ConvertsWhatItCanAndRefusesTheRest) {
  EXPECT_FALSE(to_bgr8(cv::Mat()).has_value());
  EXPECT_FALSE(to_bgr8(cv::Mat(4, 4, CV_8UC2, cv::Scalar(1, 2))).has_value());
  EXPECT_FALSE(to_bgr8(cv::Mat(4, 4, CV_16SC3, cv::Scalar(1, 2, 3))).has_value());
  const int dims[] = {2, 2, 2};
  EXPECT_FALSE(to_bgr8(cv::Mat(3, dims, CV_8UC1, cv::Scalar(0))).has_value());

  const std::optional<cv::Mat> same = to_bgr8(cv::Mat(4, 4, CV_8UC3, cv::Scalar(1, 2, 3)));
  ASSERT_TRUE(same.has_value());
  EXPECT_EQ(same->at<cv::Vec3b>(3, 3), cv::Vec3b(1, 2, 3));
  const std::optional<cv::Mat> grey = to_bgr8(cv::Mat(4, 4, CV_8UC1, cv::Scalar(9)));
  ASSERT_TRUE(grey.has_value());
  EXPECT_EQ(grey->at<cv::Vec3b>(0, 0), cv::Vec3b(9, 9, 9));
  const std::optional<cv::Mat> deep = to_bgr8(cv::Mat(4, 4, CV_16UC1, cv::Scalar(65535)));
  ASSERT_TRUE(deep.has_value());
  EXPECT_EQ(deep->at<cv::Vec3b>(0, 0), cv::Vec3b(255, 255, 255));
  const std::optional<cv::Mat> real = to_bgr8(cv::Mat(4, 4, CV_32FC3, cv::Scalar(0.0, 0.5, 2.0)));
  ASSERT_TRUE(real.has_value());
  EXPECT_EQ(real->type(), CV_8UC3);
  EXPECT_EQ(real->at<cv::Vec3b>(0, 0), cv::Vec3b(0, 128, 255));
  const std::optional<cv::Mat> bgra = to_bgr8(cv::Mat(4, 4, CV_8UC4, cv::Scalar(4, 5, 6, 0)));
  ASSERT_TRUE(bgra.has_value());
  EXPECT_EQ(bgra->at<cv::Vec3b>(1, 1), cv::Vec3b(4, 5, 6));
}

}  // namespace
}  // namespace markerservo
