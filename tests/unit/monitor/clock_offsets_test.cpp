// A host's clock offset from stamps and arrivals: the least latency cancels, a host behind is negative,
// old samples leave the window, and nothing is said before both sides have enough samples.
#include "clock_offsets.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <random>

namespace mm = meridian::monitor;

namespace {
constexpr std::int64_t kMs = 1000000;
constexpr std::int64_t kT0 = std::int64_t{1800000000} * 1000 * kMs;
}  // namespace

TEST(ClockOffsets, TheLeastLatencyOfEachSideCancelsAndTheOffsetRemains) {
  mm::ClockOffsets c(10.0);
  std::mt19937 rng(7);
  std::uniform_int_distribution<std::int64_t> latency(kMs / 2, 100 * kMs);  // 0.5 to 100 ms
  // The hardware's clock is the monitor's; ops' reads 300 ms ahead, tools' 40 ms behind.
  for (int i = 0; i < 200; ++i) {
    const std::int64_t t = kT0 + i * 50 * kMs;
    c.hardware_sample(t, t + latency(rng));
    if (i % 10 == 0) {
      c.host_sample("ops", t + 300 * kMs, t + latency(rng));
      c.host_sample("ops", t + 300 * kMs, t + kMs / 2);  // one of ops' processes, taken at once
      c.host_sample("tools", t - 40 * kMs, t + latency(rng));
    }
  }
  ASSERT_TRUE(c.offset_s("ops"));
  // The hardware's least latency over 200 frames is near 0.5 ms; ops' is 0.5 ms exactly.
  EXPECT_NEAR(*c.offset_s("ops"), 0.300, 0.002);
  // tools' least over 20 random latencies is some ms: the estimate is behind by no more than it.
  EXPECT_LT(*c.offset_s("tools"), -0.040);
  EXPECT_GT(*c.offset_s("tools"), -0.040 - 0.030);
  EXPECT_EQ(c.offsets().size(), 2u);
  EXPECT_FALSE(c.offset_s("antenna"));
}

TEST(ClockOffsets, NothingBeforeEnoughSamplesAndOldSamplesLeaveTheWindow) {
  mm::ClockOffsets c(10.0);
  c.hardware_sample(kT0, kT0 + kMs);
  c.host_sample("ops", kT0 + 500 * kMs, kT0 + kMs);
  EXPECT_FALSE(c.offset_s("ops"));  // one sample each: not enough
  for (int i = 1; i < 4; ++i) {
    c.hardware_sample(kT0 + i * kMs, kT0 + i * kMs + kMs);
    c.host_sample("ops", kT0 + i * kMs + 500 * kMs, kT0 + i * kMs + kMs);
  }
  ASSERT_TRUE(c.offset_s("ops"));
  EXPECT_NEAR(*c.offset_s("ops"), 0.5, 1e-9);
  // ops' clock corrected (chrony stepped it): after the window only the new samples count.
  const std::int64_t later = kT0 + 20000 * kMs;
  for (int i = 0; i < 4; ++i) {
    c.hardware_sample(later + i * kMs, later + i * kMs + kMs);
    c.host_sample("ops", later + i * kMs, later + i * kMs + kMs);
  }
  EXPECT_NEAR(*c.offset_s("ops"), 0.0, 1e-9);
  // A writer that does not stamp its host's clock (0) says nothing.
  c.host_sample("old", 0, later);
  EXPECT_FALSE(c.offset_s("old"));
}
