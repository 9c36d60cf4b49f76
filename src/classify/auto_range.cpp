#include "markerservo/classify/auto_range.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "markerservo/core/error.hpp"

namespace markerservo {
namespace {

constexpr int kHueCircle = 180;
constexpr int kMinHueSaturation = 16;

/// The q-quantile of `values` (sorted in place), nearest rank.
template <typename T>
T quantile(std::vector<T>& values, double q) {
  std::sort(values.begin(), values.end());
  const double rank = std::clamp(q, 0.0, 1.0) * static_cast<double>(values.size() - 1);
  return values[static_cast<std::size_t>(std::floor(rank))];
}

}  // namespace

HsvRange estimate_hsv_range(const cv::Mat& hsv, const AutoRangeOptions& options) {
  if (hsv.empty() || hsv.type() != CV_8UC3) {
    throw Error(
        fmt::format("auto range: sample = {}x{} of type {}: must be a non-empty CV_8UC3 "
                    "HSV image",
                    hsv.cols, hsv.rows, hsv.type()));
  }
  std::vector<int> hues, sats, vals;
  hues.reserve(hsv.total());
  sats.reserve(hsv.total());
  vals.reserve(hsv.total());
  double sum_cos = 0, sum_sin = 0;
  for (int r = 0; r < hsv.rows; ++r) {
    const cv::Vec3b* row = hsv.ptr<cv::Vec3b>(r);
    for (int c = 0; c < hsv.cols; ++c) {
      sats.push_back(row[c][1]);
      vals.push_back(row[c][2]);
      if (row[c][1] < kMinHueSaturation) continue;
      hues.push_back(row[c][0]);
      const double angle = 2 * std::numbers::pi * row[c][0] / kHueCircle;
      sum_cos += std::cos(angle);
      sum_sin += std::sin(angle);
    }
  }
  HsvRange range;
  range.s_lo = static_cast<int>(std::floor(options.sv_factor * quantile(sats, options.sv_tail)));
  range.v_lo = static_cast<int>(std::floor(options.sv_factor * quantile(vals, options.sv_tail)));
  if (hues.empty()) return range;  // a grey sample: every hue

  double mean = std::atan2(sum_sin, sum_cos) * kHueCircle / (2 * std::numbers::pi);
  if (mean < 0) mean += kHueCircle;
  // Signed distance of each hue to the mean on the circle, in (-90, 90].
  std::vector<double> offsets;
  offsets.reserve(hues.size());
  for (const int h : hues) {
    double d = std::fmod(h - mean + 1.5 * kHueCircle, kHueCircle) - 0.5 * kHueCircle;
    offsets.push_back(d);
  }
  const double lo_off = quantile(offsets, options.hue_tail) - options.hue_margin;
  const double hi_off = quantile(offsets, 1 - options.hue_tail) + options.hue_margin;
  if (hi_off - lo_off >= kHueCircle) return range;
  const auto wrap = [](double h) {
    const long n = std::lround(h);
    return static_cast<int>(((n % kHueCircle) + kHueCircle) % kHueCircle);
  };
  const double lo = mean + lo_off, hi = mean + hi_off;
  if (lo < 0 || hi >= kHueCircle) {
    range.h_lo = wrap(std::floor(lo));
    range.h_hi = wrap(std::ceil(hi));
  } else {
    range.h_lo = static_cast<int>(std::floor(lo));
    range.h_hi = static_cast<int>(std::ceil(hi));
  }
  return range;
}

double fraction_inside(const cv::Mat& hsv, const HsvRange& range) {
  if (hsv.empty() || hsv.type() != CV_8UC3) return 0;
  std::size_t inside = 0;
  for (int r = 0; r < hsv.rows; ++r) {
    const cv::Vec3b* row = hsv.ptr<cv::Vec3b>(r);
    for (int c = 0; c < hsv.cols; ++c) {
      inside += range.contains(row[c][0], row[c][1], row[c][2]) ? 1 : 0;
    }
  }
  return static_cast<double>(inside) / static_cast<double>(hsv.total());
}

cv::Vec3b rgb_to_hsv(const Rgb& rgb) {
  cv::Mat3b pixel(1, 1, cv::Vec3b(rgb.b, rgb.g, rgb.r)), hsv;
  cv::cvtColor(pixel, hsv, cv::COLOR_BGR2HSV);
  return hsv(0, 0);
}

RangeCheck check_auto_range(const cv::Mat& frame_hsv, const cv::Rect& roi, const HsvRange& range,
                            const Colour& colour, const std::vector<Colour>& colours,
                            const RangeCheckOptions& options) {
  RangeCheck check;
  const cv::Mat sample = frame_hsv(roi);
  double sum_cos = 0, sum_sin = 0, sum_s = 0, sum_v = 0;
  std::size_t grey = 0;
  for (int r = 0; r < sample.rows; ++r) {
    const cv::Vec3b* row = sample.ptr<cv::Vec3b>(r);
    for (int c = 0; c < sample.cols; ++c) {
      sum_s += row[c][1];
      sum_v += row[c][2];
      // A grey pixel's hue is noise: the mean hue is of the coloured pixels.
      if (row[c][1] < options.grey_saturation) {
        ++grey;
        continue;
      }
      const double angle = 2 * std::numbers::pi * row[c][0] / kHueCircle;
      sum_cos += std::cos(angle);
      sum_sin += std::sin(angle);
    }
  }
  const double n = static_cast<double>(sample.total());
  double mean_h = std::atan2(sum_sin, sum_cos) * kHueCircle / (2 * std::numbers::pi);
  if (mean_h < 0) mean_h += kHueCircle;
  check.grey_share = static_cast<double>(grey) / n;
  check.mean_hsv = {grey < sample.total() ? mean_h : std::numeric_limits<double>::quiet_NaN(),
                    sum_s / n, sum_v / n};

  const double outside_total = static_cast<double>(frame_hsv.total()) - n;
  const double inside_frame =
      fraction_inside(frame_hsv, range) * static_cast<double>(frame_hsv.total());
  const double inside_roi = fraction_inside(sample, range) * n;
  check.frame_share = outside_total > 0 ? (inside_frame - inside_roi) / outside_total : 0.0;

  const bool chromatic = !(colour.hsv.h_lo == 0 && colour.hsv.h_hi >= kHueCircle);
  if (chromatic && check.grey_share > options.max_grey_share) {
    check.problems.push_back(fmt::format(
        "the rectangle is mostly grey ({:.0f} % of its pixels below saturation {}), not the "
        "colour of a marker",
        100 * check.grey_share, options.grey_saturation));
  }
  for (const Colour& other : colours) {
    if (other.name == colour.name) continue;
    const cv::Vec3b print = rgb_to_hsv(other.print);
    if (range.contains(print[0], print[1], print[2])) {
      check.problems.push_back(
          fmt::format("the range holds {}'s printed colour (h {}, s {}, v {}): it overlaps {}",
                      other.name, print[0], print[1], print[2], other.name));
      continue;
    }
    const double share = fraction_inside(sample, other.hsv);
    if (share > options.max_other_share) {
      check.problems.push_back(
          fmt::format("{:.0f} % of the rectangle lies in {}'s range: it holds {}", 100 * share,
                      other.name, other.name));
    }
  }
  if (check.frame_share > options.max_frame_share) {
    check.problems.push_back(fmt::format(
        "the range takes {:.1f} % of the frame outside the rectangle for {} (at most {:.0f} %)",
        100 * check.frame_share, colour.name, 100 * options.max_frame_share));
  }
  return check;
}

}  // namespace markerservo
