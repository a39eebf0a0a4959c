// The 1972 report's W-transform discretisation (section 3.1, eqs. 3.1-3.5).
#include "control/compensator.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace mc = meridian::control;

namespace {
const mc::ContinuousSection kA{1.96, 0.0, 0.47, false};
const mc::ContinuousSection kB{0.75, 0.0864, 0.47, false};
const mc::ContinuousSection kC{12.1, 1.1, 0.0, true};
}  // namespace

TEST(Compensator, PrewarpedCornerOfAMatchesTheReport) {
  // Report: v = tan((1/0.47)(1/20)/2) = 0.0532 rad/s.
  EXPECT_NEAR(std::tan((1.0 / 0.47) * (1.0 / 20.0) / 2.0), 0.0532, 5e-5);
}

TEST(Compensator, ATwentyHertzMatchesEquation3_3) {
  // A(z) = (0.099 z + 0.099) / (z - 0.899), printed to three decimals.
  const auto d = mc::discretise_w(kA, 0.05);
  EXPECT_NEAR(d.a0, 0.099, 5e-4);
  EXPECT_NEAR(d.a1, 0.099, 5e-4);
  EXPECT_NEAR(d.b1, -0.899, 5e-4);
}

TEST(Compensator, BTwentyHertzMatchesEquation3_4) {
  // B(z) = (0.165 z - 0.089) / (z - 0.899).
  const auto d = mc::discretise_w(kB, 0.05);
  EXPECT_NEAR(d.a0, 0.165, 5e-4);
  EXPECT_NEAR(d.a1, -0.089, 5e-4);
  EXPECT_NEAR(d.b1, -0.899, 5e-4);
}

TEST(Compensator, CTwentyHertzMatchesEquation3_5) {
  // C(z) = (13.62 z - 13.0) / (z - 1). Recomputed by hand from the 1972 report's own rules:
  // v = tan(0.909 * 0.025) = 0.022730, 1/v = 43.995, integrator s -> (2/T) w = 40 w, so
  // a0 = 12.1 (43.995 + 1) / 40 = 13.611 and a1 = 12.1 (1 - 43.995) / 40 = -13.006. The 1972 report's 13.62
  // is 0.07 % off: its rounding of 1/v (an unprewarped 1.1*40+1 = 45 gives 13.6125 too). The test holds
  // the recomputed value and the 1972 report's to 0.01.
  const auto d = mc::discretise_w(kC, 0.05);
  EXPECT_NEAR(d.a0, 13.611, 1e-3);
  EXPECT_NEAR(d.a0, 13.62, 1e-2);
  EXPECT_NEAR(d.a1, -13.0, 1e-2);
  EXPECT_DOUBLE_EQ(d.b1, -1.0);
}

TEST(Compensator, DcGainIsPreserved) {
  for (double rate : {10.0, 20.0, 40.0, 100.0}) {
    const auto a = mc::discretise_w(kA, 1.0 / rate);
    const auto b = mc::discretise_w(kB, 1.0 / rate);
    EXPECT_NEAR((a.a0 + a.a1) / (1.0 + a.b1), 1.96, 1e-9) << rate;
    EXPECT_NEAR((b.a0 + b.a1) / (1.0 + b.b1), 0.75, 1e-9) << rate;
  }
}

TEST(Compensator, PrewarpingMakesTheCornerExact) {
  // At the prewarped corner 1/0.47 rad/s the discrete |A| equals the continuous |A| = 1.96/sqrt(2).
  for (double rate : {10.0, 20.0, 40.0, 100.0}) {
    const double T = 1.0 / rate;
    const auto a = mc::discretise_w(kA, T);
    EXPECT_NEAR(std::abs(a.response(1.0 / 0.47, T)), 1.96 / std::sqrt(2.0), 1e-9) << rate;
  }
}

TEST(Compensator, FrequencyResponseApproachesContinuousAsRateRises) {
  // Below the loop's bandwidth the discrete sections converge on the continuous ones with the rate.
  double prev = 1e9;
  for (double rate : {10.0, 20.0, 40.0, 100.0, 1000.0}) {
    const double T = 1.0 / rate;
    double worst = 0.0;
    for (double w : {0.3, 1.0, 3.0, 6.28}) {
      for (const auto& s : {kA, kB, kC}) {
        const auto d = mc::discretise_w(s, T);
        worst = std::max(worst, std::abs(d.response(w, T) / s.response(w) - 1.0));
      }
    }
    EXPECT_LT(worst, prev) << rate;
    prev = worst;
  }
  EXPECT_LT(prev, 1e-3);
}

TEST(Compensator, DifferenceEquationsGiveTheStepResponseOfTheContinuousLag) {
  // A's step response 1.96 (1 - exp(-t/0.47)) against the discrete section run as the 1972 report's
  // difference equations. The bilinear transform treats the input as trapezoidal between samples, so a
  // sampled step acts as a step half a period later: sample n matches the continuous response at
  // (n + 1/2) T, here within 0.5 % of the final value.
  mc::SectionFilter f(mc::discretise_w(kA, 0.05));
  for (int n = 0; n <= 100; ++n) {
    const double out = f.step(1.0);
    const double t = (n + 0.5) * 0.05;
    EXPECT_NEAR(out, 1.96 * (1.0 - std::exp(-t / 0.47)), 0.005 * 1.96) << t;
  }
}

TEST(Compensator, IntegratorRampsAtItsGain) {
  // C's step response is 12.1 (1.1 + t): the lead gives the jump, the integrator the ramp (again at
  // t = (n + 1/2) T). Its slope per sample is a0 + a1 = 12.1 T.
  mc::SectionFilter f(mc::discretise_w(kC, 0.05));
  double out = 0;
  for (int n = 0; n <= 200; ++n) out = f.step(1.0);
  EXPECT_NEAR(out, 12.1 * (1.1 + 200.5 * 0.05), 0.02);
}

TEST(Compensator, PresetMakesTheNextOutputWhatWasAsked) {
  mc::SectionFilter f(mc::discretise_w(kC, 0.05));
  ASSERT_TRUE(f.preset(3.5, 0.2));
  EXPECT_NEAR(f.step(0.2), 3.5, 1e-12);
}

TEST(Compensator, CornerAboveNyquistIsRefused) {
  EXPECT_THROW(mc::discretise_w(mc::ContinuousSection{1.0, 0.0, 0.005, false}, 0.05), std::invalid_argument);
}
