// The augmentation filter's discrete response against the continuous G_f(s) = K_f^2 / (s (s + K_f)).
#include "augment_core.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>

namespace mg = meridian::augment;

TEST(AugmentFilter, StepResponseMatchesTheContinuousFilter) {
  // Unit step: y(t) = K_f t - 1 + exp(-K_f t). K_f = w_c / 10 = 0.628 rad/s at 20 Hz.
  const double kf = 0.628, T = 0.05;
  mg::AugmentFilter f(kf, T, 1e9);
  double worst = 0;
  for (int k = 0; k <= 400; ++k) {
    const double y = f.step(1.0, true);
    // The trapezoid integrates a sampled step as if it rose over the half sample before t = 0: the
    // discrete integrator equals the continuous one half a sample later (K_f (t_k + T/2)).
    const double t = k * T + 0.5 * T;
    worst = std::max(worst, std::abs(y - (kf * t - 1 + std::exp(-kf * t))));
  }
  // What remains is Tustin's error in the lag, second order in K_f T (0.03): under 1e-3 of the 12.6
  // reached at 20 s.
  EXPECT_LT(worst, 1e-3);
}

TEST(AugmentFilter, FrequencyResponseMatchesBelowTheServoBandwidth) {
  const double kf = 0.628, T = 0.05;
  for (double w : {0.1, 0.3, 0.628, 1.5}) {
    mg::AugmentFilter f(kf, T, 1e9);
    // Drive with a sine and fit the steady-state amplitude over whole periods.
    const int n = static_cast<int>(std::round(2 * M_PI / w / T));
    std::complex<double> acc = 0;
    for (int k = 0; k < 40 * n; ++k) {
      const double t = k * T;
      const double y = f.step(std::cos(w * t), true);
      if (k >= 30 * n) acc += y * std::exp(std::complex<double>(0, -w * t));
    }
    const std::complex<double> measured = acc * (2.0 / (10.0 * n));
    const std::complex<double> s(0, w);
    const std::complex<double> g = kf * kf / (s * (s + kf));
    EXPECT_NEAR(std::abs(measured) / std::abs(g), 1.0, 0.02) << w;
    EXPECT_NEAR(std::arg(measured / g), 0.0, 0.03) << w;
  }
}

TEST(AugmentFilter, FreezesInsteadOfWindingUp) {
  mg::AugmentFilter f(0.628, 0.05, 1e9);
  for (int k = 0; k < 40; ++k) f.step(1e-3, true);
  const double held = f.output();
  for (int k = 0; k < 400; ++k) EXPECT_EQ(f.step(5e-3, false), held);  // invalid error or not in AUGMENT
  EXPECT_EQ(f.step(NAN, true), held);
  // Resumes from the held state: the first integrating step moves by a step's worth only.
  EXPECT_LT(std::abs(f.step(1e-3, true) - held), 1e-4);
}

TEST(AugmentFilter, CorrectionIsHeldWithinItsLimit) {
  mg::AugmentFilter f(0.628, 0.05, 2e-3);
  for (int k = 0; k < 4000; ++k) f.step(1.0, true);
  EXPECT_LE(f.output(), 2e-3 + 1e-12);
}
