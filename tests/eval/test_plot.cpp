#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "markerservo/core/error.hpp"
#include "markerservo/eval/plot.hpp"
#include "support/error_of.hpp"
#include "support/temp_dir.hpp"

namespace markerservo {
namespace {

namespace fs = std::filesystem;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

fs::path temp_png(const std::string& name) { return test::temp_dir("plot") / (name + ".png"); }

using markerservo::test::error_of;

TEST(NiceTicks, RoundStepsCoverTheRange) {
  EXPECT_THAT(nice_ticks(0, 100, 5), ElementsAre(0, 20, 40, 60, 80, 100));
  EXPECT_THAT(nice_ticks(0, 1, 4), ElementsAre(0, 0.5, 1));
  EXPECT_THAT(nice_ticks(3, 617, 10), ElementsAre(100, 200, 300, 400, 500, 600));
  EXPECT_THAT(nice_ticks(-0.3, 0.3, 3), ElementsAre(-0.2, 0, 0.2));
  EXPECT_THAT(nice_ticks(5, 5), ElementsAre(5));
}

// Counts pixels of one colour (BGR, within a tolerance) in an image.
int count_colour(const cv::Mat& image, cv::Vec3b bgr, int tolerance = 30) {
  cv::Mat mask;
  const cv::Scalar c(bgr[0], bgr[1], bgr[2]);
  cv::inRange(image, c - cv::Scalar::all(tolerance), c + cv::Scalar::all(tolerance), mask);
  return cv::countNonZero(mask);
}

TEST(LinePlot, DrawsSeriesEventsAndSectionsAtTheGivenSize) {
  LinePlot p;
  p.title = "test";
  p.x_label = "frame";
  p.y_label = "error [px]";
  p.x_min = 0;
  p.x_max = 100;
  p.y_min = 0.01;
  p.y_max = 100;
  p.y_log = true;
  p.y_reference = {1.5};
  p.width = 640;
  p.height = 300;
  LineSeries blue{"blue", {0, 0, 1}, {}, {}, 2.0};
  LineSeries red{"red", {1, 0, 0}, {}, {}, 2.0};
  for (int i = 0; i < 100; ++i) {
    blue.x.push_back(i);
    blue.y.push_back(i == 50 ? std::nan("") : 0.1 + 0.01 * i);
    red.x.push_back(i);
    red.y.push_back(i % 10 == 0 ? 5.0 : std::nan(""));  // isolated points: drawn as dots
  }
  p.series = {blue, red};
  p.events = {{"missed", {0, 0.8, 0}, {10, 11, 12, 60}}};
  p.sections = {{0, 40, "first"}, {40, 100, "second"}};
  const fs::path png = temp_png("line");
  write_line_plot(p, png);
  const cv::Mat image = cv::imread(png.string());
  ASSERT_FALSE(image.empty());
  EXPECT_EQ(image.size(), cv::Size(640, 300));
  EXPECT_GT(count_colour(image, {255, 0, 0}), 500);  // the blue line
  EXPECT_GT(count_colour(image, {0, 0, 255}), 30);   // red dots
  EXPECT_GT(count_colour(image, {0, 204, 0}), 20);   // green event ticks
  fs::remove(png);
}

TEST(LinePlot, BadRangeOrFileIsAnError) {
  LinePlot p;
  p.x_min = 1;
  p.x_max = 1;
  const fs::path png = temp_png("bad");
  EXPECT_THAT(error_of([&] { write_line_plot(p, png); }),
              HasSubstr("plot range x [1, 1], y [0, 1] is empty"));
  p.x_max = 2;
  p.y_log = true;
  EXPECT_THAT(error_of([&] { write_line_plot(p, png); }), HasSubstr("not positive on a log axis"));
  p.y_log = false;
  EXPECT_THAT(error_of([&] { write_line_plot(p, "/nonexistent/dir/p.png"); }),
              HasSubstr("/nonexistent/dir/p.png: cannot write this PNG"));
  p.width = 10;
  EXPECT_THAT(error_of([&] { write_line_plot(p, png); }), HasSubstr("plot size 10x460"));
}

TEST(StripChart, DrawsEachStateInItsColour) {
  StripChart s;
  s.title = "strip";
  s.x_label = "frame";
  s.width = 500;
  s.height = 200;
  s.legend = {{"ok", {0, 1, 0}}, {"bad", {1, 0, 0}}};
  s.row_labels = {"A", "B"};
  s.rows = {std::vector<std::uint8_t>(50, 0), std::vector<std::uint8_t>(50, 0)};
  for (int i = 20; i < 30; ++i) s.rows[1][static_cast<std::size_t>(i)] = 1;
  const fs::path png = temp_png("strip");
  write_strip_chart(s, png);
  const cv::Mat image = cv::imread(png.string());
  EXPECT_EQ(image.size(), cv::Size(500, 200));
  const int green = count_colour(image, {0, 255, 0}, 10);
  const int red = count_colour(image, {0, 0, 255}, 10);
  EXPECT_GT(red, 500);
  // 90 of 100 cells are green, 10 red: about nine times the area (legend swatches aside).
  EXPECT_NEAR(static_cast<double>(green) / red, 9.0, 1.5);
  fs::remove(png);

  s.rows[1].push_back(0);
  EXPECT_THAT(error_of([&] { write_strip_chart(s, png); }),
              HasSubstr("rows differ in length (50 and 51 cells)"));
  s.rows[1].pop_back();
  s.rows[0][3] = 2;
  EXPECT_THAT(error_of([&] { write_strip_chart(s, png); }),
              HasSubstr("strip state 2 is not in the legend of 2 states"));
  s.row_labels.pop_back();
  EXPECT_THAT(error_of([&] { write_strip_chart(s, png); }), HasSubstr("2 rows and 1 row labels"));
}

TEST(BarChart, DrawsEachBarInItsSeriesColourAtItsHeight) {
  BarChart b;
  b.title = "bars";
  b.width = 600;
  b.height = 300;
  b.series = {"one", "two"};
  b.colours = {{0, 1, 0}, {1, 0, 0}};
  // Green bars twice as tall as the red ones, in both groups of the one panel.
  b.panels = {{"share [%]", 100, {"a", "b"}, {{80, 40}, {80, 40}}, "{:.0f}"}};
  const fs::path png = temp_png("bars");
  write_bar_chart(b, png);
  const cv::Mat image = cv::imread(png.string());
  EXPECT_EQ(image.size(), cv::Size(600, 300));
  const int green = count_colour(image, {0, 255, 0}, 10);
  const int red = count_colour(image, {0, 0, 255}, 10);
  EXPECT_GT(red, 2000);
  EXPECT_NEAR(static_cast<double>(green) / red, 2.0, 0.2);  // legend swatches aside
  // A NaN draws no bar.
  b.panels[0].values = {{80, std::nan("")}, {80, std::nan("")}};
  write_bar_chart(b, png);
  EXPECT_LT(count_colour(cv::imread(png.string()), {0, 0, 255}, 10), 200);
  fs::remove(png);

  b.panels[0].values[1].pop_back();
  EXPECT_THAT(error_of([&] { write_bar_chart(b, png); }),
              HasSubstr("bar panel \"share [%]\" has a group of 1 values for 2 series"));
  b.panels[0].values.pop_back();
  EXPECT_THAT(error_of([&] { write_bar_chart(b, png); }),
              HasSubstr("has y_max 100 and 1 values for 2 groups"));
  b.colours.pop_back();
  EXPECT_THAT(error_of([&] { write_bar_chart(b, png); }),
              HasSubstr("bar chart has 1 panels, 2 series and 1 colours"));
}

}  // namespace
}  // namespace markerservo
