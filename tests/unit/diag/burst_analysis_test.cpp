// The 1972 report's burst measurements (sections 2.1, 2.2) on signals whose answers are known.
#include "diag/burst_analysis.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace md = meridian::diag;

TEST(BurstAnalysis, AcRmsAndFrequencyOfASine) {
  // 120 V rms at 60 Hz sampled 300 times at 12 kHz from phase 1 rad: a 200-sample window is exactly one
  // period, so V_rms is exact; N = 200 samples between rising crossings gives 12000/200 = 60 Hz.
  std::vector<double> s;
  for (int k = 0; k < 300; ++k)
    s.push_back(120 * std::sqrt(2.0) * std::sin(2 * M_PI * 60 * k / 12000.0 + 1.0));
  const auto f = md::ac_figures(s, 12000);
  ASSERT_TRUE(f.valid) << f.why;
  EXPECT_NEAR(f.v_rms, 120.0, 0.12);       // the 1972 report's 0.1 %
  EXPECT_NEAR(f.frequency_hz, 60.0, 0.3);  // its 0.5 %
  EXPECT_LE(std::abs(s[f.first]), 0.1 * 120 * std::sqrt(2.0));
}

TEST(BurstAnalysis, DcMeanAndRipple) {
  // 28 V with 0.05 V rms of 360 Hz ripple over a whole number of ripple periods (200 samples at 12 kHz
  // hold six): mean 28 exactly, ripple 0.05.
  std::vector<double> s;
  for (int k = 0; k < 200; ++k)
    s.push_back(28.0 + 0.05 * std::sqrt(2.0) * std::sin(2 * M_PI * 360 * k / 12000.0));
  const auto f = md::dc_figures(s);
  EXPECT_NEAR(f.mean, 28.0, 1e-9);
  EXPECT_NEAR(f.ripple_rms, 0.05, 1e-6);
}

TEST(BurstAnalysis, TooShortOrFlatIsNotValid) {
  EXPECT_FALSE(md::ac_figures(std::vector<double>(100, 1.0), 12000).valid);
  const auto f = md::ac_figures(std::vector<double>(300, 5.0), 12000);
  EXPECT_FALSE(f.valid);
  EXPECT_FALSE(f.why.empty());
}
