#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

namespace markerservo {

/// The median, 95th percentile and maximum of a set of latencies. The percentiles interpolate
/// linearly between the two nearest ranks of the sorted samples (the p-quantile of n samples
/// sits at rank p (n - 1), counting from 0), so the median of {1, 2, 3, 4} is 2.5.
struct LatencySummary {
  std::uint64_t count = 0;                                      ///< latencies recorded
  double median_ms = std::numeric_limits<double>::quiet_NaN();  ///< median [ms]; NaN: none
  double p95_ms = std::numeric_limits<double>::quiet_NaN();     ///< 95th percentile [ms]
  double max_ms = std::numeric_limits<double>::quiet_NaN();     ///< the largest [ms], exact
  double min_ms = std::numeric_limits<double>::quiet_NaN();     ///< the smallest [ms], exact
  bool sampled = false;  ///< more than the capacity: median and p95 are of a uniform sample
};

/// Latencies of a run, in bounded memory: up to `capacity` samples are kept exactly; past it
/// a reservoir (Vitter's algorithm R, fixed seed) keeps a uniform sample of all of them, so a
/// run of hours costs no more than one of minutes. The maximum and the count are always
/// exact, and so is the minimum. The last kRecent samples are kept apart for a running median. Not
/// thread-safe.
class LatencyStats {
 public:
  /// Samples kept exactly: 65536, over 36 minutes at 30 frames per second.
  static constexpr std::size_t kCapacity = std::size_t{1} << 16;
  /// Samples of the running median: about one second of frames.
  static constexpr std::size_t kRecent = 30;

  /// Keeps up to `capacity` (>= 1) samples; throws Error for 0.
  explicit LatencyStats(std::size_t capacity = kCapacity);

  /// Records one latency [ms]; precondition finite and >= 0, else throws Error naming it.
  void add(double ms);

  /// Latencies recorded.
  [[nodiscard]] std::uint64_t count() const { return count_; }

  /// Median, 95th percentile, maximum and minimum of everything recorded (NaN when nothing was).
  [[nodiscard]] LatencySummary summary() const;

  /// Median of the last kRecent latencies (or of all, when fewer) [ms]; NaN when none.
  [[nodiscard]] double recent_median_ms() const;

 private:
  std::size_t capacity_;
  std::vector<double> samples_;
  std::uint64_t count_ = 0;
  double max_ms_ = 0;
  double min_ms_ = std::numeric_limits<double>::infinity();
  std::vector<double> recent_;  // a ring of the last kRecent samples
  std::size_t recent_next_ = 0;
  std::minstd_rand random_{42};
};

}  // namespace markerservo
