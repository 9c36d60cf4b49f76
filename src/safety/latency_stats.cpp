#include "markerservo/safety/latency_stats.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "markerservo/core/error.hpp"

namespace markerservo {
namespace {

// The p-quantile of sorted, non-empty samples, between the two nearest ranks.
double quantile(const std::vector<double>& sorted, double p) {
  const double rank = p * static_cast<double>(sorted.size() - 1);
  const auto below = static_cast<std::size_t>(std::floor(rank));
  const std::size_t above = std::min(below + 1, sorted.size() - 1);
  const double f = rank - static_cast<double>(below);
  return sorted[below] + f * (sorted[above] - sorted[below]);
}

double median_of(std::vector<double> samples) {
  std::sort(samples.begin(), samples.end());
  return quantile(samples, 0.5);
}

}  // namespace

LatencyStats::LatencyStats(std::size_t capacity) : capacity_(capacity) {
  if (capacity == 0) throw Error("LatencyStats capacity = 0: must be >= 1");
  // Reserved at once, so that add() on the control loop's tick never reallocates.
  samples_.reserve(capacity);
  recent_.reserve(kRecent);
}

void LatencyStats::add(double ms) {
  if (!std::isfinite(ms) || ms < 0) {
    throw Error(fmt::format("latency = {} ms: must be finite and >= 0", ms));
  }
  ++count_;
  max_ms_ = std::max(max_ms_, ms);
  min_ms_ = std::min(min_ms_, ms);
  if (samples_.size() < capacity_) {
    samples_.push_back(ms);
  } else {
    // Algorithm R: the count_-th sample replaces a kept one with probability capacity / count.
    std::uniform_int_distribution<std::uint64_t> pick(0, count_ - 1);
    const std::uint64_t k = pick(random_);
    if (k < capacity_) samples_[static_cast<std::size_t>(k)] = ms;
  }
  if (recent_.size() < kRecent) {
    recent_.push_back(ms);
  } else {
    recent_[recent_next_] = ms;
  }
  recent_next_ = (recent_next_ + 1) % kRecent;
}

LatencySummary LatencyStats::summary() const {
  LatencySummary s;
  s.count = count_;
  if (samples_.empty()) return s;
  std::vector<double> sorted = samples_;
  std::sort(sorted.begin(), sorted.end());
  s.median_ms = quantile(sorted, 0.5);
  s.p95_ms = quantile(sorted, 0.95);
  s.max_ms = max_ms_;
  s.min_ms = min_ms_;
  s.sampled = count_ > samples_.size();
  return s;
}

double LatencyStats::recent_median_ms() const {
  if (recent_.empty()) return std::numeric_limits<double>::quiet_NaN();
  return median_of(recent_);
}

}  // namespace markerservo
