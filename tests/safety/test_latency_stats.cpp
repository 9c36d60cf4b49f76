#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <vector>

#include "markerservo/safety/latency_stats.hpp"
#include "support/error_of.hpp"

namespace markerservo {
namespace {

using test::error_of;

TEST(LatencyStats, MedianP95MaxAndMinOfKnownSamplesAreExact) {
  std::vector<double> ms(100);
  std::iota(ms.begin(), ms.end(), 1.0);  // 1 .. 100
  std::shuffle(ms.begin(), ms.end(), std::mt19937(7));
  LatencyStats stats;
  for (const double m : ms) stats.add(m);
  const LatencySummary s = stats.summary();
  EXPECT_EQ(s.count, 100u);
  EXPECT_DOUBLE_EQ(s.median_ms, 50.5);  // between ranks 49 and 50
  EXPECT_DOUBLE_EQ(s.p95_ms, 95.05);    // rank 94.05
  EXPECT_DOUBLE_EQ(s.max_ms, 100.0);
  EXPECT_DOUBLE_EQ(s.min_ms, 1.0);
  EXPECT_FALSE(s.sampled);
}

TEST(LatencyStats, OneSampleIsEveryFigureAndNoneIsNaN) {
  LatencyStats stats;
  const LatencySummary none = stats.summary();
  EXPECT_EQ(none.count, 0u);
  EXPECT_TRUE(std::isnan(none.median_ms));
  EXPECT_TRUE(std::isnan(none.p95_ms));
  EXPECT_TRUE(std::isnan(none.max_ms));
  EXPECT_TRUE(std::isnan(stats.recent_median_ms()));
  stats.add(12.5);
  const LatencySummary one = stats.summary();
  EXPECT_EQ(one.count, 1u);
  EXPECT_DOUBLE_EQ(one.median_ms, 12.5);
  EXPECT_DOUBLE_EQ(one.p95_ms, 12.5);
  EXPECT_DOUBLE_EQ(one.max_ms, 12.5);
  EXPECT_DOUBLE_EQ(stats.recent_median_ms(), 12.5);
}

TEST(LatencyStats, RejectsNegativeAndNonFiniteLatenciesByName) {
  LatencyStats stats;
  EXPECT_EQ(error_of([&] { stats.add(-1); }), "latency = -1 ms: must be finite and >= 0");
  EXPECT_EQ(error_of([&] { stats.add(std::nan("")); }),
            "latency = nan ms: must be finite and >= 0");
  EXPECT_EQ(error_of([] { LatencyStats bad(0); }), "LatencyStats capacity = 0: must be >= 1");
  EXPECT_EQ(stats.count(), 0u);
}

TEST(LatencyStats, PastItsCapacityKeepsAUniformSampleAndTheExactMaximum) {
  // 10000 latencies 0 .. 9999 ms in random order into 200 kept samples.
  std::vector<double> ms(10000);
  std::iota(ms.begin(), ms.end(), 0.0);
  std::shuffle(ms.begin(), ms.end(), std::mt19937(3));
  LatencyStats stats(200);
  for (const double m : ms) stats.add(m);
  const LatencySummary s = stats.summary();
  EXPECT_EQ(s.count, 10000u);
  EXPECT_TRUE(s.sampled);
  EXPECT_DOUBLE_EQ(s.max_ms, 9999.0);
  EXPECT_DOUBLE_EQ(s.min_ms, 0.0);
  // The median of 200 uniform samples has a standard deviation of about 350 ms here; a
  // reservoir that kept only the first or the last ones would be off by thousands.
  EXPECT_NEAR(s.median_ms, 4999.5, 1100);
  EXPECT_NEAR(s.p95_ms, 9499.0, 500);
}

TEST(LatencyStats, RecentMedianFollowsTheLastSecondOfFrames) {
  LatencyStats stats;
  for (int i = 0; i < 100; ++i) stats.add(80);
  EXPECT_DOUBLE_EQ(stats.recent_median_ms(), 80);
  for (std::size_t i = 0; i < LatencyStats::kRecent / 2 + 1; ++i) stats.add(20);
  EXPECT_DOUBLE_EQ(stats.recent_median_ms(), 20);   // most of the last kRecent
  EXPECT_DOUBLE_EQ(stats.summary().median_ms, 80);  // the whole run's
}

}  // namespace
}  // namespace markerservo
