// The live view's and the calibration window's images (view/live_view.hpp).
#include <gtest/gtest.h>

#include <limits>

#include "markerservo/core/error.hpp"
#include "markerservo/view/live_view.hpp"

namespace {

using namespace markerservo;

Detection one_marker(double u, double v, double size) {
  Detection d;
  d.markers[0].status = MarkerStatus::found;
  d.markers[0].uv = {u, v};
  d.markers[0].size_px = size;
  return d;
}

/// True when a pixel within 1 px of (u, v) has a channel c above 180 and the others below 100.
bool near_colour(const cv::Mat& image, int u, int v, int c) {
  for (int dv = -1; dv <= 1; ++dv) {
    for (int du = -1; du <= 1; ++du) {
      const cv::Vec3b p = image.at<cv::Vec3b>(v + dv, u + du);
      bool ok = p[c] > 180;
      for (int k = 0; k < 3; ++k) ok = ok && (k == c || p[k] < 100);
      if (ok) return true;
    }
  }
  return false;
}

TEST(LiveView, DrawsArmedRedCurrentGreenAndTheDeadManBox) {
  const cv::Mat frame(480, 640, CV_8UC3, cv::Scalar(128, 128, 128));
  LiveStatus status;
  status.armed = true;
  status.found = 1;
  const cv::Mat off = compose_live_view(frame, one_marker(200, 100, 20), one_marker(150, 120, 20),
                                        Vector6d::Zero(), LimitsSettings{}, status);
  status.enabled = true;
  const cv::Mat on = compose_live_view(frame, one_marker(200, 100, 20), one_marker(150, 120, 20),
                                       Vector6d::Zero(), LimitsSettings{}, status);
  ASSERT_EQ(on.size(), frame.size());
  // The armed square's left edge at u = 140 is red, the current one's at u = 190 green; the
  // middle of the edges between them is neither.
  EXPECT_TRUE(near_colour(off, 140, 120, 2));
  EXPECT_TRUE(near_colour(off, 190, 100, 1));
  EXPECT_FALSE(near_colour(off, 140, 120, 1));
  EXPECT_FALSE(near_colour(off, 170, 110, 2));
  // The dead-man box in the top-right corner: grey when disabled, green when enabled.
  const cv::Vec3b box_off = off.at<cv::Vec3b>(10, 632), box_on = on.at<cv::Vec3b>(10, 632);
  EXPECT_EQ(box_off, cv::Vec3b(90, 90, 90));
  EXPECT_EQ(box_on, cv::Vec3b(0, 170, 0));
  EXPECT_EQ(frame.at<cv::Vec3b>(10, 632), cv::Vec3b(128, 128, 128)) << "the frame is not drawn on";
}

TEST(LiveView, StatusNamesTheLatencyToTheCommandOnlyWhenMeasured) {
  LiveStatus status;
  status.found = 4;
  status.fps = 29.96;
  status.latency_ms = 2.14;
  const auto [first, none] = live_status_lines(status);
  EXPECT_EQ(first, "not armed | disabled (hold space) | 4/4 markers | 30.0 fps | 2.1 ms");
  EXPECT_EQ(none, "");
  status.command_latency_ms = 41.26;
  EXPECT_EQ(live_status_lines(status).second,
            "capture->command 41.3 ms, median of the last second");
  // The second line is drawn: bright text pixels below the first line, none without it.
  const cv::Mat frame(480, 640, CV_8UC3, cv::Scalar(128, 128, 128));
  const Detection nothing;
  const auto white_in_second_line = [&](const LiveStatus& s) {
    const cv::Mat image =
        compose_live_view(frame, nothing, std::nullopt, Vector6d::Zero(), LimitsSettings{}, s);
    cv::Mat band;
    cv::inRange(image(cv::Rect(8, 50, 300, 14)), cv::Scalar(180, 180, 180),
                cv::Scalar(255, 255, 255), band);
    return cv::countNonZero(band);
  };
  EXPECT_GT(white_in_second_line(status), 50);
  status.command_latency_ms = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(white_in_second_line(status), 0);
}

TEST(CalibrationView, PutsTheMaskBesideTheFrame) {
  const cv::Mat frame(100, 120, CV_8UC3, cv::Scalar(0, 0, 200));
  cv::Mat mask(100, 120, CV_8UC1, cv::Scalar(0));
  mask(cv::Rect(60, 50, 10, 10)) = 255;
  const cv::Mat image = compose_calibration_view(frame, mask, "red", {170, 10, 100, 255, 50, 255});
  ASSERT_EQ(image.size(), cv::Size(240, 100));
  EXPECT_EQ(image.at<cv::Vec3b>(55, 120 + 65), cv::Vec3b(255, 255, 255));
  EXPECT_EQ(image.at<cv::Vec3b>(55, 120 + 30), cv::Vec3b(0, 0, 0));
  EXPECT_EQ(image.at<cv::Vec3b>(55, 30), cv::Vec3b(0, 0, 200));
}

}  // namespace
