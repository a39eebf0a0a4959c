// The simulated receiver: the error-channel noise of section 4.3 (rms and bandwidth as configured), the
// monopulse error voltages and the AGC/lock from the beam.
#include "receiver.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace ms = meridian::sim;

TEST(ReceiverNoise, RmsAndBandwidthMatchTheConfiguration) {
  // 2 mrad rms, flat to 62.8 rad/s: a first-order spectrum K_R w_R^2/(w_R^2 + w^2), whose
  // autocorrelation is sigma^2 exp(-w_R |tau|). Sampled at 1 kHz for 400 s: the rms from the samples, the
  // bandwidth from the lag-1 correlation (w_R = -ln(rho_1) / dt) and from the lag where it falls to 1/e.
  const double sigma = 2e-3, w = 62.8, dt = 1e-3;
  ms::ReceiverNoise n(sigma, w, 42);
  std::vector<double> x;
  for (int k = 0; k < 400000; ++k) {
    n.advance(dt);
    x.push_back(n.value()[0]);
  }
  double s2 = 0, c1 = 0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    s2 += x[k] * x[k];
    if (k) c1 += x[k] * x[k - 1];
  }
  const double var = s2 / static_cast<double>(x.size());
  EXPECT_NEAR(std::sqrt(var), sigma, 0.02 * sigma);
  const double rho1 = c1 / static_cast<double>(x.size() - 1) / var;
  EXPECT_NEAR(-std::log(rho1) / dt, w, 0.03 * w);
  // Half-power point of the spectrum: the mean power in a band around w_R is half that at low frequency.
  // (Checked through the correlation time 1/w_R: the lag where the correlation falls to 1/e.)
  std::size_t lag = 1;
  for (; lag < 100; ++lag) {
    double c = 0;
    for (std::size_t k = lag; k < x.size(); ++k) c += x[k] * x[k - lag];
    if (c / static_cast<double>(x.size() - lag) / var < std::exp(-1.0)) break;
  }
  EXPECT_NEAR(static_cast<double>(lag) * dt, 1.0 / w, 0.1 / w + dt);
  // The two channels are independent and the run is repeatable from its seed.
  ms::ReceiverNoise a(sigma, w, 7), b(sigma, w, 7);
  for (int k = 0; k < 100; ++k) {
    a.advance(0.05);
    b.advance(0.05);
  }
  EXPECT_EQ(a.value()[0], b.value()[0]);
  EXPECT_NE(a.value()[0], a.value()[1]);
}

TEST(ReceiverModel, ErrorVoltsAgcAndLockFromTheBeam) {
  meridian::config::Receiver c;
  c.set_noise_rms_mrad(0.0);
  const ms::ReceiverModel r(c, 0.0, 1);
  const double bw = r.beamwidth_rad();
  EXPECT_NEAR(bw, 1.2 * 299792458.0 / 2.2875e9 / 12.2, 1e-12);  // 0.74 deg for a 40 ft dish at S band
  // Near boresight the error is linear: 0.5 V per mrad.
  const auto s = r.sample(0.1e-3, -0.2e-3, true);
  EXPECT_NEAR(s.error_x_v, 0.05, 1e-4);
  EXPECT_NEAR(s.error_y_v, -0.1, 2e-4);
  EXPECT_TRUE(s.lock);
  EXPECT_NEAR(s.agc_v, 8.0, 1e-3);
  // At the half-power radius the AGC is 3 dB down (0.3 V); beyond ~1.1 beamwidths (-15 dB) no lock.
  EXPECT_NEAR(r.sample(bw / 2, 0.0, true).agc_v, 8.0 - 0.1 * 3.0103, 0.01);
  EXPECT_FALSE(r.sample(1.2 * bw, 0.0, true).lock);
  EXPECT_FALSE(r.sample(0.0, 0.0, false).lock);
  // The error channel saturates at its limit.
  EXPECT_LE(std::abs(r.sample(0.5 * bw, 0.0, true).error_x_v), c.error_limit_v());
}

TEST(ReceiverModel, ASensitivityFaultScalesTheErrorVoltsAndANoiseScaleTheNoise) {
  meridian::config::Receiver c;
  ms::ReceiverModel r(c, 2e-3, 5);
  r.advance(0.05);
  const double n = r.sample(0.0, 0.0, true).error_x_v;  // noise only, on boresight
  EXPECT_NEAR(r.sample(0.0, 0.0, true, 0.1).error_x_v, 0.1 * n, 1e-12);
  const double before = r.sample(1e-3, 0.0, true, 0.0).error_x_v;
  r.set_sensitivity_factor(0.7);
  EXPECT_NEAR(r.sample(1e-3, 0.0, true, 0.0).error_x_v, 0.7 * before, 1e-12);
}
