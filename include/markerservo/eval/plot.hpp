#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace markerservo {

/// A colour of a plot, each channel in [0, 1].
struct PlotColour {
  double r = 0;
  double g = 0;
  double b = 0;
};

/// A vertical band of the x axis with a name, e.g. a scenario phase.
struct PlotSection {
  double x_begin = 0;
  double x_end = 0;
  std::string label;
};

/// A polyline through (x[i], y[i]); a NaN in y breaks the line. No legend entry without a label.
struct LineSeries {
  std::string label;
  PlotColour colour;
  std::vector<double> x;
  std::vector<double> y;
  double width = 1.2;  ///< line width [px]
};

/// Events drawn as short vertical ticks in a row above the plot area, e.g. missed frames.
struct EventRow {
  std::string label;
  PlotColour colour;
  std::vector<double> x;  ///< where each event starts [x units]
  /// Where each event ends [x units], as many as x; empty: each is one x unit wide (a frame
  /// on a frame axis).
  std::vector<double> x_end = {};
};

/// A line plot with axes, ticks, labels, a legend, shaded sections and event rows.
struct LinePlot {
  std::string title;
  std::string x_label;
  std::string y_label;
  double x_min = 0;
  double x_max = 1;
  double y_min = 0;  ///< values below are drawn at y_min; must be > 0 on a log axis
  double y_max = 1;  ///< values above are drawn at y_max
  bool y_log = false;
  std::vector<double> y_reference;  ///< dashed horizontal lines, e.g. a threshold
  std::vector<LineSeries> series;
  std::vector<EventRow> events;
  std::vector<PlotSection> sections;
  int width = 1200;  ///< image width [px]
  int height = 460;  ///< image height [px]
};

/// One state of a strip chart and how it is drawn.
struct StripState {
  std::string label;
  PlotColour colour;
};

/// Rows of coloured cells, one cell per x step: row r, cell i has state rows[r].states[i].
struct StripChart {
  std::string title;
  std::string x_label;
  double x_first = 0;  ///< x of the first cell; cells are one unit wide
  std::vector<StripState> legend;
  std::vector<std::string> row_labels;
  std::vector<std::vector<std::uint8_t>> rows;  ///< per row, a state index per cell
  std::vector<PlotSection> sections;
  int width = 1200;  ///< image width [px]
  int height = 250;  ///< image height [px]
};

/// One panel of a grouped bar chart: its own y axis from 0 and a group of bars per label,
/// one bar per series of the chart.
struct BarPanel {
  std::string y_label;
  double y_max = 1;                         ///< top of the axis; bars above are cut there
  std::vector<std::string> groups;          ///< a group label each, e.g. "RMS", "p95"
  std::vector<std::vector<double>> values;  ///< per group, a value per series; NaN: no bar
  std::string value_format = "{:.2f}";      ///< fmt format of the value above each bar
};

/// Panels side by side, each a grouped bar chart, with one legend of the series.
struct BarChart {
  std::string title;
  std::vector<std::string> series;  ///< e.g. the board kinds, one colour each
  std::vector<PlotColour> colours;  ///< as many as series
  std::vector<BarPanel> panels;
  int width = 1200;  ///< image width [px]
  int height = 380;  ///< image height [px]
};

/// Draws a line plot into a PNG; throws Error when the file cannot be written or the axis
/// range is empty (or not positive on a log axis).
void write_line_plot(const LinePlot& plot, const std::filesystem::path& png);

/// Draws a strip chart into a PNG; throws Error when the file cannot be written, the rows
/// differ in length from each other or from row_labels, or a state is not in the legend.
void write_strip_chart(const StripChart& chart, const std::filesystem::path& png);

/// Draws a grouped bar chart into a PNG; throws Error when the file cannot be written, there
/// is no panel or series, the colours differ in number from the series, a group has not a
/// value per series or a panel's y_max is not positive.
void write_bar_chart(const BarChart& chart, const std::filesystem::path& png);

/// Tick positions for [lo, hi]: round steps (1, 2, 5 x 10^k) giving about `target` ticks.
[[nodiscard]] std::vector<double> nice_ticks(double lo, double hi, int target = 8);

}  // namespace markerservo
