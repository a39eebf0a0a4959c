// Predict-error estimator.
#include "estimator.hpp"

#include <algorithm>
#include <cmath>

namespace meridian::augment {

namespace {
double axis1_scale(double axis2_rad) { return 1.0 / std::max(0.05, std::abs(std::cos(axis2_rad))); }
}  // namespace

PredictErrorEstimator::PredictErrorEstimator(const EstimatorParams& p) : p_(p) {
  // The sampled first-order noise: lag-one correlation a; the variance of a long mean of its samples is
  // that of white samples of sigma^2 (1 + a) / (1 - a). A floor keeps a noiseless station well posed.
  const double a = std::exp(-p_.noise_bandwidth_rad_s * p_.period_s);
  const double sigma = std::max(p_.noise_rms_rad, 1e-6);
  r_ = sigma * sigma * (1.0 + a) / (1.0 - a);
  reset();
}

void PredictErrorEstimator::reset() {
  x_ = {};
  P_ = {};
  P_[0][0] = p_.time_bias_prior_s * p_.time_bias_prior_s;
  P_[1][1] = P_[2][2] = p_.misalignment_prior_rad * p_.misalignment_prior_rad;
  refused_run_ = 0;
}

void PredictErrorEstimator::predict(double dt) {
  if (!(dt > 0) || !std::isfinite(dt)) return;
  P_[0][0] += p_.time_bias_walk_s2_s * dt;
  P_[3][3] += p_.residual_walk_rad2_s * dt;
  P_[4][4] += p_.residual_walk_rad2_s * dt;
}

std::array<PredictErrorEstimator::Vec, 2> PredictErrorEstimator::rows(const Geometry& g) {
  const double s = axis1_scale(g.position_rad[1]);
  return {Vec{g.velocity_rad_s[0], -s, 0.0, 1.0, 0.0}, Vec{g.velocity_rad_s[1], 0.0, -1.0, 0.0, 1.0}};
}

int PredictErrorEstimator::update(const std::array<double, 2>& z, const Geometry& g) {
  for (double v :
       {z[0], z[1], g.position_rad[0], g.position_rad[1], g.velocity_rad_s[0], g.velocity_rad_s[1]})
    if (!std::isfinite(v)) return 0;
  const auto h = rows(g);
  const double s1 = axis1_scale(g.position_rad[1]);
  int taken = 0;
  bool refused_any = false;
  nu_taken_ = {false, false};
  for (std::size_t i = 0; i < 2; ++i) {
    const Vec& H = h[i];
    // The axis-frame noise of axis 1 is the sky's times 1/cos(axis 2).
    const double R = r_ * (i == 0 ? s1 * s1 : 1.0);
    Vec PH{};  // P H'
    for (int a = 0; a < kN; ++a)
      for (int b = 0; b < kN; ++b) PH[a] += P_[a][b] * H[b];
    double S = R, hx = 0;
    for (int a = 0; a < kN; ++a) {
      S += H[a] * PH[a];
      hx += H[a] * x_[a];
    }
    const double nu = z[i] - hx;
    nu_[i] = nu;
    if (nu * nu > p_.gate_sigma * p_.gate_sigma * S) {
      ++refused_;
      refused_any = true;
      continue;
    }
    Vec K{};
    for (int a = 0; a < kN; ++a) K[a] = PH[a] / S;
    for (int a = 0; a < kN; ++a) x_[a] += K[a] * nu;
    // Joseph form, P = (I - K H) P (I - K H)' + K R K', which stays symmetric and positive.
    Mat A{};  // I - K H
    for (int a = 0; a < kN; ++a)
      for (int b = 0; b < kN; ++b) A[a][b] = (a == b ? 1.0 : 0.0) - K[a] * H[b];
    Mat AP{};
    for (int a = 0; a < kN; ++a)
      for (int b = 0; b < kN; ++b)
        for (int c = 0; c < kN; ++c) AP[a][b] += A[a][c] * P_[c][b];
    for (int a = 0; a < kN; ++a)
      for (int b = 0; b <= a; ++b) {
        double v = K[a] * R * K[b];
        for (int c = 0; c < kN; ++c) v += AP[a][c] * A[b][c];
        P_[a][b] = P_[b][a] = v;
      }
    ++samples_;
    ++taken;
    nu_taken_[i] = true;
  }
  if (refused_any) {
    if (++refused_run_ >= p_.refit_after) {
      // The model no longer explains the samples (a target changed under the same name, a jump in the
      // predicts): start again from the prior rather than refuse for ever.
      ++refits_;
      reset();
    }
  } else {
    refused_run_ = 0;
  }
  return taken;
}

std::array<double, 2> PredictErrorEstimator::correction(const Geometry& g) const {
  const auto h = rows(g);
  std::array<double, 2> c{0, 0};
  for (std::size_t i = 0; i < 2; ++i)
    for (int a = 0; a < kN; ++a) c[i] += h[i][a] * x_[a];
  return c;
}

std::array<double, 2> PredictErrorEstimator::correction_rate(const Geometry& g) const {
  // d/dt (1 / |cos y|) = tan y / |cos y| * dy/dt (within the scale's floor; beyond it the scale is fixed).
  const double y = g.position_rad[1];
  const double cy = std::abs(std::cos(y));
  const double ds = cy > 0.05 ? std::tan(y) / cy * g.velocity_rad_s[1] : 0.0;
  return {g.accel_rad_s2[0] * x_[0] - ds * x_[1], g.accel_rad_s2[1] * x_[0]};
}

std::array<double, 2> PredictErrorEstimator::correction_sigma(const Geometry& g) const {
  const auto h = rows(g);
  std::array<double, 2> s{0, 0};
  for (std::size_t i = 0; i < 2; ++i) {
    double v = 0;
    for (int a = 0; a < kN; ++a)
      for (int b = 0; b < kN; ++b) v += h[i][a] * P_[a][b] * h[i][b];
    s[i] = std::sqrt(std::max(0.0, v));
  }
  return s;
}

double PredictErrorEstimator::time_bias_sigma_s() const { return std::sqrt(std::max(0.0, P_[0][0])); }

std::array<double, 2> PredictErrorEstimator::misalignment_sigma_rad() const {
  return {std::sqrt(std::max(0.0, P_[1][1])), std::sqrt(std::max(0.0, P_[2][2]))};
}

std::array<double, 2> PredictErrorEstimator::residual_sigma_rad() const {
  return {std::sqrt(std::max(0.0, P_[3][3])), std::sqrt(std::max(0.0, P_[4][4]))};
}

}  // namespace meridian::augment
