#include "markerservo/servo/centre_noise.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "markerservo/core/error.hpp"

namespace markerservo {

CentreNoise::CentreNoise(int window, int min_frames) : window_(window), min_frames_(min_frames) {
  if (!(min_frames >= 1 && min_frames <= window)) {
    throw Error(
        fmt::format("CentreNoise: window = {}, min_frames = {}: must be 1 <= min_frames <= window",
                    window, min_frames));
  }
}

void CentreNoise::add(double residual_ss_px2) {
  if (!std::isfinite(residual_ss_px2) || residual_ss_px2 < 0) return;
  s2_.push_back(residual_ss_px2 / 2);  // 2N - 6 = 2 degrees of freedom
  if (static_cast<int>(s2_.size()) > window_) s2_.pop_front();
}

std::optional<double> CentreNoise::sigma() const {
  if (static_cast<int>(s2_.size()) < min_frames_) return std::nullopt;
  std::vector<double> v(s2_.begin(), s2_.end());
  const std::size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(m), v.end());
  double median = v[m];
  if (v.size() % 2 == 0) {
    median =
        0.5 * (median + *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(m)));
  }
  // s^2 / sigma^2 is exponential with mean 1: its median is ln 2.
  return std::sqrt(median / std::numbers::ln2);
}

}  // namespace markerservo
