// Loop statistics: the percentiles of the samples kept, and a summary that allocates nothing.
#include "time/loop_stats.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>
#include <vector>

namespace mt = meridian::time;

TEST(DurationSamples, PercentilesAreTheOrderStatisticsOfTheSamplesKept) {
  std::vector<double> v(1000);
  std::iota(v.begin(), v.end(), 1.0);
  std::shuffle(v.begin(), v.end(), std::mt19937(7));
  mt::DurationSamples s(1000);
  for (double x : v) s.add(x);
  const auto p = s.summary();
  EXPECT_EQ(p.count, 1000u);
  // Rank round(q (n - 1)) of 1..1000: the 500th and the 989th from 0.
  EXPECT_EQ(p.p50, 501.0);
  EXPECT_EQ(p.p99, 990.0);
  EXPECT_EQ(p.max, 1000.0);
  EXPECT_DOUBLE_EQ(p.mean, 500.5);
}

TEST(DurationSamples, ABufferFullOverwritesItsOldestSamples) {
  mt::DurationSamples s(100);
  for (int i = 1; i <= 150; ++i) s.add(i);
  const auto p = s.summary();
  EXPECT_EQ(p.count, 100u);  // 51..150 kept
  EXPECT_EQ(p.max, 150.0);
  EXPECT_EQ(p.p50, 101.0);
  EXPECT_DOUBLE_EQ(p.mean, 100.5);
  EXPECT_EQ(mt::DurationSamples(0).summary().count, 0u);
}

TEST(DurationSamples, ASummaryInAKeptScratchAllocatesNothingAndLeavesTheSamplesAsTheyWere) {
  mt::DurationSamples s(5000);
  std::mt19937 rng(3);
  std::exponential_distribution<double> d(1e3);
  std::vector<double> added;
  for (int i = 0; i < 5000; ++i) {
    added.push_back(d(rng));
    s.add(added.back());
  }
  std::vector<double> scratch(s.capacity());
  const double* before = scratch.data();
  const auto p = s.summary(scratch);
  EXPECT_EQ(scratch.data(), before);  // the scratch was big enough: no reallocation
  std::sort(added.begin(), added.end());
  EXPECT_EQ(p.p50, added[2500]);  // round(0.5 * 4999)
  EXPECT_EQ(p.p99, added[4949]);  // round(0.99 * 4999)
  EXPECT_EQ(p.max, added.back());
  // Selection reorders the scratch, never the samples: a second summary is the same.
  const auto q = s.summary(scratch);
  EXPECT_EQ(q.p50, p.p50);
  EXPECT_EQ(q.p99, p.p99);
  EXPECT_EQ(scratch.data(), before);
}
