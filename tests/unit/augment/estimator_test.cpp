// The predict-error estimator against what it must be: on a synthetic pass (rate peaking at culmination, a
// first-order receiver noise like the sim's) its covariance is the batch least-squares one (the prior plus
// the Fisher information of the samples, inverted independently here), its errors are consistent with
// that covariance over many noise draws, and holding, gating, restarting and bad input do what they say.
#include "estimator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace mg = meridian::augment;

namespace {

constexpr double kT = 0.05;

/// An overhead pass on an X-Y mount: X sweeps through culmination at t = 0 with the rate v0 / (1 + u^2),
/// u = t / t0 (a circular orbit seen from below), Y a slow drift off zero.
mg::Geometry pass_geometry(double t) {
  const double v0 = 0.0485, t0 = 20.0;
  const double u = t / t0;
  mg::Geometry g;
  g.position_rad = {v0 * t0 * std::atan(u), 0.2 + 0.001 * t};
  g.velocity_rad_s = {v0 / (1 + u * u), 0.001};
  g.accel_rad_s2 = {-2 * v0 * u / (t0 * (1 + u * u) * (1 + u * u)), 0.0};
  return g;
}

struct Truth {
  double tau = 0.02;
  std::array<double, 2> mu{-1.2e-3, 0.4e-3};
};

/// The predict error a receiver sample shows at this geometry (what z measures without noise).
std::array<double, 2> predict_error(const Truth& tr, const mg::Geometry& g) {
  const double s = 1.0 / std::abs(std::cos(g.position_rad[1]));
  return {g.velocity_rad_s[0] * tr.tau - s * tr.mu[0], g.velocity_rad_s[1] * tr.tau - tr.mu[1]};
}

/// The sim's receiver noise: first order, rms sigma, bandwidth w, advanced exactly by T.
struct Noise {
  double a, b;
  std::mt19937_64 rng;
  std::normal_distribution<double> n{0, 1};
  std::array<double, 2> x{0, 0};
  Noise(double sigma, double w, std::uint64_t seed)
      : a(std::exp(-w * kT)), b(sigma * std::sqrt(1 - a * a)), rng(seed) {
    for (auto& v : x) v = sigma * n(rng);
  }
  std::array<double, 2> next() {
    for (auto& v : x) v = a * v + b * n(rng);
    return x;
  }
};

mg::EstimatorParams constants_only(double sigma) {
  mg::EstimatorParams p;
  p.noise_rms_rad = sigma;
  p.time_bias_walk_s2_s = 0;
  p.residual_walk_rad2_s = 0;
  return p;
}

/// Runs the estimator over [t0, t1) of the pass; returns it.
mg::PredictErrorEstimator run_pass(const mg::EstimatorParams& p, const Truth& tr, double t0, double t1,
                                   std::uint64_t seed) {
  mg::PredictErrorEstimator e(p);
  Noise noise(p.noise_rms_rad, p.noise_bandwidth_rad_s, seed);
  for (double t = t0; t < t1; t += kT) {
    const auto g = pass_geometry(t);
    const auto d = predict_error(tr, g);
    const auto n = noise.next();
    const double s = 1.0 / std::abs(std::cos(g.position_rad[1]));
    e.predict(kT);
    e.update({d[0] + s * n[0], d[1] + n[1]}, g);
  }
  return e;
}

/// 3x3 inverse (Cramer).
using M3 = std::array<std::array<double, 3>, 3>;
M3 inverse(const M3& m) {
  M3 r{};
  const double det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
                     m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
                     m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const int a = (j + 1) % 3, b = (j + 2) % 3, c = (i + 1) % 3, d = (i + 2) % 3;
      r[i][j] = (m[a][c] * m[b][d] - m[a][d] * m[b][c]) / det;
    }
  return r;
}

}  // namespace

TEST(Estimator, CovarianceIsTheBatchLeastSquaresBound) {
  // With constant states only, the Kalman filter is recursive least squares: its covariance after the pass
  // is (P0^-1 + sum H' R^-1 H)^-1 over the samples, the Cramer-Rao bound of tau, mu1, mu2 for this geometry.
  const auto p = constants_only(2e-3);
  // The error-budget pass's span: signal from 150 s before culmination to 80 s after it.
  const double t0 = -150, t1 = 80;
  const auto e = run_pass(p, Truth{}, t0, t1, 1);
  const double a = std::exp(-p.noise_bandwidth_rad_s * kT);
  const double r = p.noise_rms_rad * p.noise_rms_rad * (1 + a) / (1 - a);
  M3 info{};
  info[0][0] = 1 / (p.time_bias_prior_s * p.time_bias_prior_s);
  info[1][1] = info[2][2] = 1 / (p.misalignment_prior_rad * p.misalignment_prior_rad);
  for (double t = t0; t < t1; t += kT) {
    const auto g = pass_geometry(t);
    const double s = 1.0 / std::abs(std::cos(g.position_rad[1]));
    const std::array<std::array<double, 3>, 2> h{
        {{g.velocity_rad_s[0], -s, 0}, {g.velocity_rad_s[1], 0, -1}}};
    const std::array<double, 2> rv{r * s * s, r};
    for (int k = 0; k < 2; ++k)
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) info[i][j] += h[k][i] * h[k][j] / rv[k];
  }
  const M3 crb = inverse(info);
  const auto& P = e.covariance();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      EXPECT_NEAR(P[i][j], crb[i][j], 1e-6 * std::sqrt(crb[i][i] * crb[j][j])) << i << j;
  // The figures the pass allows: tau to a couple of milliseconds (only the rate's change near culmination
  // separates it from mu1), mu to a few hundredths of a mrad.
  std::printf("bound over the pass at 2 mrad: tau %.3f ms, mu %.4f / %.4f mrad\n", std::sqrt(crb[0][0]) * 1e3,
              std::sqrt(crb[1][1]) * 1e3, std::sqrt(crb[2][2]) * 1e3);
  // What it leaves in the correction (on the sky, both axes), the floor of the tracking error it can reach.
  for (double t : {-50.0, 0.0, 50.0}) {
    const auto g = pass_geometry(t);
    const auto sg = e.correction_sigma(g);
    std::printf("  correction 1-sigma at %+5.0f s: %.4f mrad on the sky\n", t,
                std::hypot(sg[0] * std::cos(g.position_rad[1]), sg[1]) * 1e3);
  }
  EXPECT_LT(std::sqrt(crb[0][0]), 3e-3);
  EXPECT_LT(std::sqrt(crb[1][1]), 0.1e-3);
}

TEST(Estimator, ErrorsAreConsistentWithTheCovarianceOverManyNoiseDraws) {
  // Normalised estimation error squared over 200 draws: its mean is 3 (three states) for an honest
  // covariance; 200 draws put the mean within +-0.6 of it at about 5 sigma. Each state's own normalised
  // error has variance 1 and mean 0.
  const auto p = constants_only(2e-3);
  const Truth tr;
  const int draws = 200;
  double nees = 0, z_tau = 0, z2_tau = 0;
  for (int d = 0; d < draws; ++d) {
    const auto e = run_pass(p, tr, -30, 30, 100 + d);
    const std::array<double, 3> err{e.state()[0] - tr.tau, e.state()[1] - tr.mu[0], e.state()[2] - tr.mu[1]};
    M3 P{};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) P[i][j] = e.covariance()[i][j];
    const M3 Pi = inverse(P);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) nees += err[i] * Pi[i][j] * err[j] / draws;
    const double z = err[0] / e.time_bias_sigma_s();
    z_tau += z / draws;
    z2_tau += z * z / draws;
  }
  std::printf("NEES mean %.3f (3 expected); tau: mean z %.3f, mean z^2 %.3f\n", nees, z_tau, z2_tau);
  EXPECT_NEAR(nees, 3.0, 0.6);
  EXPECT_NEAR(z_tau, 0.0, 0.35);
  EXPECT_NEAR(z2_tau, 1.0, 0.35);
}

TEST(Estimator, ConvergesOnThePassAndItsCorrectionIsTheModel) {
  const mg::EstimatorParams p;  // the defaults: the residual and the time bias walk a little
  const Truth tr;
  const auto e = run_pass(p, tr, -150, 80, 7);
  EXPECT_NEAR(e.time_bias_s(), tr.tau, 3 * e.time_bias_sigma_s());
  for (std::size_t i = 0; i < 2; ++i)
    EXPECT_NEAR(e.misalignment_rad()[i], tr.mu[i],
                4 * e.misalignment_sigma_rad()[i] + 2 * e.residual_sigma_rad()[i]);
  // The correction is H x: at any geometry it is the predict error the model says, within its sigma.
  for (double t : {-40.0, 0.0, 30.0}) {
    const auto g = pass_geometry(t);
    const auto c = e.correction(g);
    const auto d = predict_error(tr, g);
    const auto sg = e.correction_sigma(g);
    for (std::size_t i = 0; i < 2; ++i) {
      EXPECT_NEAR(c[i], d[i], 4 * sg[i] + 1e-9) << "t " << t << " axis " << i;
      EXPECT_LT(sg[i], 0.15e-3);
    }
    // The rate is the correction's derivative along the pass.
    const double h = 1e-3;
    const auto cp = e.correction(pass_geometry(t + h)), cm = e.correction(pass_geometry(t - h));
    const auto cr = e.correction_rate(g);
    for (std::size_t i = 0; i < 2; ++i) EXPECT_NEAR(cr[i], (cp[i] - cm[i]) / (2 * h), 1e-9);
  }
}

TEST(Estimator, HoldingKeepsTheModelAndGrowsItsUncertainty) {
  mg::EstimatorParams p;
  p.time_bias_walk_s2_s = 1e-8;
  p.residual_walk_rad2_s = 1e-10;
  auto e = run_pass(p, Truth{}, -30, 0, 3);
  const auto x = e.state();
  const auto P = e.covariance();
  e.predict(10.0);  // 10 s without a valid track error
  EXPECT_EQ(e.state(), x);
  EXPECT_NEAR(e.covariance()[0][0], P[0][0] + 1e-7, 1e-15);
  EXPECT_NEAR(e.covariance()[3][3], P[3][3] + 1e-9, 1e-17);
  EXPECT_NEAR(e.covariance()[1][1], P[1][1], 1e-18);  // a misalignment does not wander
  e.predict(-1.0);
  e.predict(NAN);
  EXPECT_NEAR(e.covariance()[0][0], P[0][0] + 1e-7, 1e-15);
}

TEST(Estimator, RefusesOutliersAndBadInputAndStartsAgainWhenTheModelNoLongerFits) {
  mg::EstimatorParams p;
  p.refit_after = 10;
  auto e = run_pass(p, Truth{}, -30, 0, 5);
  const auto x = e.state();
  const auto n = e.samples();
  const auto g = pass_geometry(0);
  // A 50 mrad jump on axis 2: refused, counted, the model unchanged; axis 1 is taken.
  auto d = predict_error(Truth{}, g);
  EXPECT_EQ(e.update({d[0], d[1] + 50e-3}, g), 1);
  EXPECT_EQ(e.refused(), 1u);
  EXPECT_EQ(e.samples(), n + 1);
  EXPECT_NEAR(e.state()[2], x[2], 1e-6);
  // Non-finite input of any kind is taken nowhere.
  EXPECT_EQ(e.update({NAN, 0}, g), 0);
  auto bad = g;
  bad.velocity_rad_s[0] = INFINITY;
  EXPECT_EQ(e.update({0, 0}, bad), 0);
  // A sample on the model ends a run of refusals; ten in a row off it: estimated afresh from the prior.
  EXPECT_EQ(e.update(d, g), 2);
  for (int k = 0; k < 9; ++k) e.update({d[0] + 50e-3, d[1] + 50e-3}, g);
  EXPECT_EQ(e.refits(), 0u);
  e.update({d[0] + 50e-3, d[1]}, g);  // one axis off is a refusal too
  EXPECT_EQ(e.refits(), 1u);
  EXPECT_EQ(e.time_bias_s(), 0.0);
  EXPECT_NEAR(e.time_bias_sigma_s(), p.time_bias_prior_s, 1e-12);
}
