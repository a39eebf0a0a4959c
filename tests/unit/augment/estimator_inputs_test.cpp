// The estimator's inputs: a receiver sample matched with the encoder of its own frame and the predict's
// geometry at its instant; the entry blend's weight, its rate and its limit.
#include "estimator_inputs.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace mg = meridian::augment;

namespace {

constexpr std::int64_t kMs = 1'000'000;

mg::DemandSample demand(std::int64_t tai_ns, double pos, double vel, double acc, bool usable = true) {
  mg::DemandSample d;
  d.tai_ns = tai_ns;
  d.usable = usable;
  d.time_bias_s = 0.02;
  for (std::size_t k = 0; k < 2; ++k) {
    d.g.position_rad[k] = pos * (k + 1);
    d.g.velocity_rad_s[k] = vel * (k + 1);
    d.g.accel_rad_s2[k] = acc * (k + 1);
  }
  return d;
}

}  // namespace

TEST(SampleMatcher, AReceiverSampleTakesTheEncoderOfItsOwnFrameOnly) {
  mg::SampleMatcher m(0.05);
  for (std::uint64_t k = 1; k <= 10; ++k)
    m.add(mg::EncoderSample{k, static_cast<std::int64_t>(k) * 50 * kMs, {0.001 * k, 0.002 * k}});
  const auto* e = m.encoder_of(7, 350 * kMs + 3 * kMs);  // the receiver's stamp a little after the frame
  ASSERT_NE(e, nullptr);
  EXPECT_EQ(e->tick, 7u);
  EXPECT_DOUBLE_EQ(e->angle_rad[1], 0.014);
  EXPECT_EQ(m.encoder_of(11, 550 * kMs), nullptr) << "a frame not come yet";
  EXPECT_EQ(m.encoder_of(7, 400 * kMs), nullptr) << "the right tick, a stamp a period off: another count";
  // A restarted gateway counts from 1 again: its tick 3 at a new time is not the old tick 3.
  m.add(mg::EncoderSample{3, 600 * kMs, {9, 9}});
  EXPECT_DOUBLE_EQ(m.encoder_of(3, 150 * kMs)->angle_rad[0], 0.003);
  EXPECT_DOUBLE_EQ(m.encoder_of(3, 600 * kMs)->angle_rad[0], 9);
}

TEST(SampleMatcher, OnlyTheNewestFramesAreKept) {
  mg::SampleMatcher m(0.05);
  const std::uint64_t n = mg::SampleMatcher::kKept + 10;
  for (std::uint64_t k = 1; k <= n; ++k)
    m.add(mg::EncoderSample{k, static_cast<std::int64_t>(k) * 50 * kMs, {}});
  EXPECT_EQ(m.encoder_of(10, 500 * kMs), nullptr);
  EXPECT_NE(m.encoder_of(11, 550 * kMs), nullptr);
  EXPECT_NE(m.encoder_of(n, static_cast<std::int64_t>(n) * 50 * kMs), nullptr);
}

TEST(SampleMatcher, TheGeometryIsTheNewestDemandCarriedAlongItsRateAndAcceleration) {
  mg::SampleMatcher m(0.05);
  mg::DemandAt at;
  EXPECT_FALSE(m.geometry_at(100 * kMs, at)) << "no demand yet";
  m.add(demand(100 * kMs, 0.5, 0.01, 0.002));
  m.add(demand(150 * kMs, 0.6, 0.02, 0.004, false));
  m.add(demand(50 * kMs, 9, 9, 9));  // late and older: never the newest
  // At a demand's stamp: that demand, not carried.
  ASSERT_TRUE(m.geometry_at(100 * kMs, at));
  EXPECT_DOUBLE_EQ(at.g.position_rad[0], 0.5);
  EXPECT_TRUE(at.usable);
  EXPECT_DOUBLE_EQ(at.carried_s, 0);
  // Between demands, more than half a period before the next: the earlier one carried 24 ms,
  // p + v t + a t^2 / 2.
  ASSERT_TRUE(m.geometry_at(124 * kMs, at));
  const double t = 0.024;
  EXPECT_NEAR(at.g.position_rad[1], 1.0 + 0.02 * t + 0.5 * 0.004 * t * t, 1e-15);
  EXPECT_NEAR(at.g.velocity_rad_s[1], 0.02 + 0.004 * t, 1e-15);
  EXPECT_DOUBLE_EQ(at.g.accel_rad_s2[1], 0.004);
  EXPECT_DOUBLE_EQ(at.time_bias_s, 0.02);
  // A stamp jittered up to half a period early still takes the demand of its tick (carried back).
  ASSERT_TRUE(m.geometry_at(140 * kMs, at));
  EXPECT_FALSE(at.usable) << "the demand stamped 150 ms, 10 ms after the sample";
  EXPECT_NEAR(at.carried_s, -0.01, 1e-12);
  // Two periods on is the most it is carried.
  EXPECT_TRUE(m.geometry_at(240 * kMs, at));
  EXPECT_FALSE(m.geometry_at(260 * kMs, at));
}

TEST(EntryBlend, TheCorrectionGoesFromWhatWasFollowedToTheModelSmoothly) {
  const double entry = 1.0, limit = 0.01;
  mg::EntryBlend b(entry, limit);
  const std::array<double, 2> model{0.004, -0.002}, rate{1e-4, 0};
  // Augmenting from rest: the first sample sends what was followed (nothing), the last the model.
  b.start(0);
  EXPECT_DOUBLE_EQ(b.step(0, model, rate, true).correction_rad[0], 0.0);
  double prev = 0, worst_rate = 0;
  for (int k = 1; k <= 20; ++k) {
    const std::int64_t t = k * 50 * kMs;
    const auto s = b.step(t, model, rate, true);
    EXPECT_GE(s.correction_rad[0], prev) << "monotone towards the model";
    // The rate sent is the blend's derivative (the model's own rate is w times its rate).
    const double u = t * 1e-9, du = 1e-6;
    const auto w = [](double x) { return x * x * (3 - 2 * x); };
    const double numeric = model[1] * (w(std::min(u + du, 1.0)) - w(std::max(u - du, 0.0))) /
                           (std::min(u + du, 1.0) - std::max(u - du, 0.0));
    if (k < 20) worst_rate = std::max(worst_rate, std::abs(s.rate_rad_s[1] - numeric));
    prev = s.correction_rad[0];
  }
  EXPECT_LT(worst_rate, 1e-9);
  const auto end = b.step(static_cast<std::int64_t>(entry * 1e9) + 1, model, rate, true);
  EXPECT_DOUBLE_EQ(end.correction_rad[0], model[0]);
  EXPECT_DOUBLE_EQ(end.rate_rad_s[0], rate[0]) << "after the entry: the model's rate alone";
  // A fresh estimate mid-track: the blend starts from what is sent now, not from zero.
  b.start(2'000 * kMs);
  const std::array<double, 2> fresh{-0.003, 0.001};
  EXPECT_DOUBLE_EQ(b.step(2'000 * kMs, fresh, rate, true).correction_rad[0], model[0]);
  EXPECT_NEAR(b.step(2'500 * kMs, fresh, rate, true).correction_rad[0], 0.5 * (model[0] + fresh[0]), 1e-15);
}

TEST(EntryBlend, OutOfAugmentNothingIsSentAndTheLimitHolds) {
  mg::EntryBlend b(1.0, 0.01);
  b.start(0);
  b.step(2'000 * kMs, {0.004, 0.004}, {0, 0}, true);
  const auto off = b.step(2'050 * kMs, {0.004, 0.004}, {1e-3, 1e-3}, false);
  EXPECT_EQ(off.correction_rad[0], 0.0);
  EXPECT_EQ(off.rate_rad_s[1], 0.0);
  EXPECT_EQ(b.sent()[0], 0.0) << "the next entry blends from nothing";
  b.start(3'000 * kMs);
  const auto big = b.step(5'000 * kMs, {0.5, -0.5}, {0, 0}, true);
  EXPECT_DOUBLE_EQ(big.correction_rad[0], 0.01);
  EXPECT_DOUBLE_EQ(big.correction_rad[1], -0.01);
  // No entry time: the model at once.
  mg::EntryBlend now(0.0, 0.01);
  now.start(0);
  EXPECT_DOUBLE_EQ(now.step(0, {0.002, 0}, {0, 0}, true).correction_rad[0], 0.002);
}
