#include "markerservo/view/overlay.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "markerservo/core/board.hpp"

namespace markerservo {
namespace {

constexpr int kShift = 4;  // fractional bits of the drawing coordinates: sub-pixel squares
constexpr double kScale = 1 << kShift;

cv::Point fixed(double u, double v) {
  return {static_cast<int>(std::lround(u * kScale)), static_cast<int>(std::lround(v * kScale))};
}

}  // namespace

void draw_detection(cv::Mat& frame, const Detection& detection) {
  const cv::Scalar green(0, 220, 0);
  const cv::Scalar yellow(0, 230, 255);
  double size_sum = 0;
  int found = 0;
  for (const MarkerObservation& m : detection.markers) {
    if (m.status == MarkerStatus::found && m.size_px > 0) {
      size_sum += m.size_px;
      ++found;
    }
  }
  const double predicted_side = found > 0 ? size_sum / found : 20.0;
  for (std::size_t k = 0; k < 4; ++k) {
    const MarkerObservation& m = detection.markers[k];
    if (m.status == MarkerStatus::missing) continue;
    const bool is_found = m.status == MarkerStatus::found;
    const cv::Scalar colour = is_found ? green : yellow;
    const double half = 0.5 * (is_found && m.size_px > 0 ? m.size_px : predicted_side);
    const double u = m.uv.x();
    const double v = m.uv.y();
    // A far-off prediction must not overflow the fixed-point coordinates.
    if (!(std::abs(u) < 1e5 && std::abs(v) < 1e5)) continue;
    cv::rectangle(frame, fixed(u - half, v - half), fixed(u + half, v + half), colour, 2,
                  cv::LINE_AA, kShift);
    cv::drawMarker(frame,
                   cv::Point(static_cast<int>(std::lround(u)), static_cast<int>(std::lround(v))),
                   colour, cv::MARKER_CROSS, 7, 1, cv::LINE_AA);
    const std::string label(1, kMarkerNames[k]);
    cv::putText(frame, label,
                cv::Point(static_cast<int>(std::lround(u + half + 3)),
                          static_cast<int>(std::lround(v - half))),
                cv::FONT_HERSHEY_SIMPLEX, 0.6, colour, 2, cv::LINE_AA);
  }
  const int predicted = static_cast<int>(std::count_if(
      detection.markers.begin(), detection.markers.end(),
      [](const MarkerObservation& m) { return m.status == MarkerStatus::predicted; }));
  const std::string line = fmt::format("{}/4 found, {} predicted{}", detection.found(), predicted,
                                       detection.tracked ? ", tracked" : "");
  cv::putText(frame, line, {8, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.55, {0, 0, 0}, 3, cv::LINE_AA);
  cv::putText(frame, line, {8, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.55, {255, 255, 255}, 1,
              cv::LINE_AA);
}

void draw_armed(cv::Mat& frame, const Detection& armed) {
  const cv::Scalar red(40, 40, 230);
  for (const MarkerObservation& m : armed.markers) {
    if (m.status != MarkerStatus::found || !(m.size_px > 0)) continue;
    if (!(std::abs(m.uv.x()) < 1e5 && std::abs(m.uv.y()) < 1e5)) continue;
    const double half = 0.5 * m.size_px;
    cv::rectangle(frame, fixed(m.uv.x() - half, m.uv.y() - half),
                  fixed(m.uv.x() + half, m.uv.y() + half), red, 1, cv::LINE_AA, kShift);
  }
}

void draw_twist_bars(cv::Mat& frame, const Vector6d& twist, double linear_limit,
                     double angular_limit, const std::string& status) {
  static const char* names[6] = {"vx", "vy", "vz", "wx", "wy", "wz"};
  const int bar_half = 60, row = 16;
  const int left = 40, top = frame.rows - 6 * row - 10;
  const cv::Rect panel(0, top - 22, left + 2 * bar_half + 12, 6 * row + 32);
  cv::Mat roi = frame(panel & cv::Rect(0, 0, frame.cols, frame.rows));
  roi *= 0.45;  // darken behind the bars so they read on any background
  cv::putText(frame, status, {6, top - 8}, cv::FONT_HERSHEY_SIMPLEX, 0.42, {255, 255, 255}, 1,
              cv::LINE_AA);
  for (int k = 0; k < 6; ++k) {
    const int y = top + k * row;
    const double limit = k < 3 ? linear_limit : angular_limit;
    const double f =
        std::isfinite(twist[k]) && limit > 0 ? std::clamp(twist[k] / limit, -1.0, 1.0) : 0.0;
    cv::putText(frame, names[k], {6, y + 11}, cv::FONT_HERSHEY_SIMPLEX, 0.4, {255, 255, 255}, 1,
                cv::LINE_AA);
    const int centre = left + bar_half;
    cv::line(frame, {centre, y}, {centre, y + row - 4}, {180, 180, 180}, 1);
    const int end = centre + static_cast<int>(std::lround(f * bar_half));
    const cv::Scalar colour = k < 3 ? cv::Scalar(255, 200, 80) : cv::Scalar(80, 200, 255);
    cv::rectangle(frame, cv::Point(std::min(centre, end), y + 2),
                  cv::Point(std::max(centre, end), y + row - 6), colour, cv::FILLED);
  }
}

}  // namespace markerservo
