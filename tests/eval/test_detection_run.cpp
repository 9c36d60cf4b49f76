#include <gtest/gtest.h>

#include "markerservo/eval/detection_run.hpp"
#include "markerservo/synth/synth_source.hpp"
#include "markerservo/view/overlay.hpp"

namespace markerservo {
namespace {

// Reports marker A found at the frame's brightest pixel, B predicted, C and D missing.
class BrightestPixel final : public Detector {
 public:
  Detection detect(const cv::Mat& frame) override {
    ++calls;
    cv::Mat grey;
    cv::extractChannel(frame, grey, 1);
    cv::Point at;
    cv::minMaxLoc(grey, nullptr, nullptr, nullptr, &at);
    Detection d;
    d.markers[0] = {MarkerStatus::found, {at.x, at.y}, 12.0};
    d.markers[1] = {MarkerStatus::predicted, {5, 5}, 0};
    return d;
  }
  void reset() override {}
  int calls = 0;
};

Config small_config() {
  Config c = default_config();
  c.camera = CameraModel::from_fov(96, 72, c.camera.hfov_deg());
  return c;
}

TEST(RunDetector, RunsOnEveryFrameAndKeepsTheSourceTruth) {
  const std::unique_ptr<FrameSource> source = open_input("synth:still:clean:2", small_config());
  BrightestPixel detector;
  std::vector<int> seen;
  const DetectionRun run =
      run_detector(*source, detector, 4, [&](int i, const cv::Mat& frame, const Detection& d) {
        seen.push_back(i);
        EXPECT_EQ(frame.size(), cv::Size(96, 72));
        EXPECT_EQ(d.markers[0].status, MarkerStatus::found);
      });
  EXPECT_EQ(detector.calls, 4);
  EXPECT_EQ(seen, (std::vector<int>{0, 1, 2, 3}));
  ASSERT_EQ(run.detections.size(), 4u);
  ASSERT_EQ(run.detect_ms.size(), 4u);
  for (const double ms : run.detect_ms) EXPECT_GE(ms, 0.0);
  EXPECT_GE(run.mean_ms(), 0.0);
  EXPECT_EQ(run.frames_all_found(), 0);
  ASSERT_EQ(run.truth.size(), 4u);
  EXPECT_EQ(run.truth[3].frame, 3);
  EXPECT_EQ(run.skipped, 0);
}

TEST(RunDetector, EmptyRunHasZeroMean) {
  const DetectionRun run;
  EXPECT_EQ(run.mean_ms(), 0.0);
  EXPECT_EQ(run.frames_all_found(), 0);
}

TEST(Overlay, FoundIsGreenAndPredictedYellow) {
  cv::Mat frame(200, 300, CV_8UC3, cv::Scalar(40, 40, 40));
  Detection d;
  d.markers[0] = {MarkerStatus::found, {80.3, 90.7}, 30.0};
  d.markers[2] = {MarkerStatus::predicted, {220, 120}, 0};
  d.markers[3] = {MarkerStatus::predicted, {1e12, -1e12}, 0};  // far off: not drawn, no crash
  draw_detection(frame, d);
  // Green square edges at u = 80.3 +- 15; yellow square of the found side around C.
  EXPECT_GT(frame.at<cv::Vec3b>(90, 65)[1], 150);
  EXPECT_LT(frame.at<cv::Vec3b>(90, 65)[2], 100);
  EXPECT_GT(frame.at<cv::Vec3b>(120, 205)[2], 150);
  EXPECT_GT(frame.at<cv::Vec3b>(120, 205)[1], 150);
  EXPECT_LT(frame.at<cv::Vec3b>(120, 205)[0], 100);
  // Nothing drawn in the middle of a square.
  EXPECT_EQ(frame.at<cv::Vec3b>(130, 212), cv::Vec3b(40, 40, 40));
}

}  // namespace
}  // namespace markerservo
