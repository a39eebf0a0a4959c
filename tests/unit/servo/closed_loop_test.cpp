// The position loop closed around the simulated antenna: margins, step, ramp, sample rate.
#include <gtest/gtest.h>

#include <cmath>

#include "closed_loop.hpp"
#include "control/step_metrics.hpp"

namespace ms = meridian::servo;
using meridian::testing::ClosedLoop;

namespace {
constexpr double kDeg = M_PI / 180;

meridian::control::StepMetrics step_of(double rate_hz, double size_rad,
                                       std::vector<double>* trace = nullptr) {
  ClosedLoop loop({}, rate_hz);
  EXPECT_EQ(loop.request(ms::ServoMode::kManualPosition, 0.1745, 0.349), std::nullopt);
  loop.run(4.0);
  EXPECT_EQ(loop.request(ms::ServoMode::kTest, size_rad, size_rad), std::nullopt);
  const double y0 = loop.angle(0);
  std::vector<double> t, y;
  const double t0 = loop.t();
  while (loop.t() < t0 + 8.0) {
    loop.tick();
    t.push_back(loop.t() - t0);
    y.push_back(loop.angle(0));
  }
  if (trace) *trace = y;
  return meridian::control::step_metrics(t, y, y0, 0.1745 + size_rad);
}
}  // namespace

TEST(ClosedLoop, CrossoverAndPhaseMarginAsSection4_2) {
  // Measured by injection at the encoder input: crossover near 6.28 rad/s and phase margin near the
  // report's 0.662 rad. Our loop measures 6.39 rad/s and 0.706 rad (bench/loop_margins,
  // services/servo/README.md).
  ClosedLoop loop;
  ASSERT_EQ(loop.request(ms::ServoMode::kManualPosition, 0.1745, 0.349), std::nullopt);
  double lo = 3.0, hi = 12.0;
  for (int i = 0; i < 7; ++i) {
    const double mid = std::sqrt(lo * hi);
    (std::abs(loop.loop_gain(mid, 0.05 * kDeg)) > 1.0 ? lo : hi) = mid;
  }
  const double wc = std::sqrt(lo * hi);
  const double pm = M_PI + std::arg(loop.loop_gain(wc, 0.05 * kDeg));
  EXPECT_NEAR(wc, 6.28, 0.6);
  EXPECT_NEAR(pm, 0.662, 0.2);
  // Type II: the gain keeps rising toward low frequency as 1/w^2 (at least 1/w^1.5 with the zero at 0.91
  // rad/s).
  const double l1 = std::abs(loop.loop_gain(0.5, 0.05 * kDeg)),
               l2 = std::abs(loop.loop_gain(0.25, 0.05 * kDeg));
  EXPECT_GT(l2 / l1, std::pow(2.0, 1.5));
}

TEST(ClosedLoop, OneDegreeStepAt20HzMatchesTheNearContinuousLoop) {
  // Figure 3.3a: the step with digital compensation at 20 samples/s against the analog amplifier. The
  // analog reference here is the same compensators discretised at 1 kHz (their responses differ from the
  // continuous sections by < 0.1 % below 6.28 rad/s, compensator_test). Figures at 20 Hz: about 41 %
  // overshoot, 1.5 s settling; at 1 kHz about 44 % and 1.5 s: the 1972 report's nominal PPI_2 point.
  std::vector<double> y20, y1k;
  const auto m20 = step_of(20.0, 1.0 * kDeg, &y20);
  const auto m1k = step_of(1000.0, 1.0 * kDeg, &y1k);
  EXPECT_TRUE(m20.settled);
  EXPECT_TRUE(m1k.settled);
  EXPECT_GT(m20.overshoot_pct, 15.0);
  EXPECT_LT(m20.overshoot_pct, 60.0);
  EXPECT_NEAR(m20.overshoot_pct, m1k.overshoot_pct, 15.0);
  EXPECT_LT(m20.settling_s, 3.0);
  EXPECT_NEAR(m20.settling_s, m1k.settling_s, 1.0);
  EXPECT_LT(m20.ppi, 1.5);
  // The two trajectories, compared 20 Hz sample by sample (every 50th of the 1 kHz run).
  double worst = 0;
  for (std::size_t k = 0; k < y20.size() && (k + 1) * 50 - 1 < y1k.size(); ++k)
    worst = std::max(worst, std::abs(y20[k] - y1k[(k + 1) * 50 - 1]));
  EXPECT_LT(worst, 0.35 * kDeg);
}

TEST(ClosedLoop, SampleRatesOfFigure3_3b) {
  // 10, 20, 40 and 100 samples/s: from 20 up the response is satisfactory and approaches the 100 Hz one.
  const auto m10 = step_of(10.0, 0.2 * kDeg);
  const auto m20 = step_of(20.0, 0.2 * kDeg);
  const auto m40 = step_of(40.0, 0.2 * kDeg);
  const auto m100 = step_of(100.0, 0.2 * kDeg);
  EXPECT_TRUE(m20.settled && m40.settled && m100.settled);
  EXPECT_LT(std::abs(m40.overshoot_pct - m100.overshoot_pct), 15.0);
  EXPECT_LT(m20.ppi, 1.6);
  // 10 samples/s is worse than 20 (or unstable): its index is not better.
  EXPECT_GE(m10.ppi + 1e-9, m20.ppi);
}

TEST(ClosedLoop, RampErrorGoesToZeroTypeII) {
  // A 1 deg/s ramp: a type II loop follows it with zero steady-state error. The error is measured
  // against the true axis angle in the sim, not against the servo's own view.
  for (bool feed_forward : {true, false}) {
    ClosedLoop loop({}, 0.0, 0.1745, 0.349, [&](meridian::config::Station& s) {
      s.mutable_servo()->set_rate_feed_forward(feed_forward);
    });
    ASSERT_EQ(loop.request(ms::ServoMode::kManualPosition, 0.1745, 0.349), std::nullopt);
    loop.run(2.0);
    ASSERT_EQ(loop.request(ms::ServoMode::kManualRate, 1.0 * kDeg, -1.0 * kDeg), std::nullopt);
    double early = 0, late = 0, late_mean = 0;
    for (int k = 0; k < 400; ++k) {
      const double true_angle = loop.angle(0);  // at the tick's own time, before the plant advances
      const auto out = loop.tick();
      const double e = out.axis[0].command_rad - true_angle;
      if (k >= 40 && k < 60) early = std::max(early, std::abs(e));
      if (k >= 300) {
        late = std::max(late, std::abs(e));
        late_mean += e / 100;
      }
    }
    // The mean error goes to zero: below 0.01 mrad, under two encoder counts (6 urad each). A type I
    // loop of the same crossover would keep v/K_v, about 3 mrad at 1 deg/s.
    EXPECT_LT(std::abs(late_mean), 0.01e-3) << "feed-forward " << feed_forward;
    EXPECT_LT(late, 0.04e-3) << "feed-forward " << feed_forward;
    if (!feed_forward) {
      EXPECT_GT(early, late);
    }
    EXPECT_NEAR(loop.rate(0), 1.0 * kDeg, 0.02 * kDeg);
  }
}
