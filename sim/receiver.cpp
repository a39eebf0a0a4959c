// The simulated tracking receiver.
#include "receiver.hpp"

#include <algorithm>
#include <cmath>

#include "config/station.hpp"

namespace meridian::sim {

ReceiverNoise::ReceiverNoise(double rms, double w, std::uint64_t seed) : rms_(rms), w_(w), rng_(seed) {
  // Start in the stationary distribution, so the rms holds from the first sample.
  for (auto& x : x_) x = rms_ * n_(rng_);
}

void ReceiverNoise::advance(double dt) {
  if (!(dt > 0)) return;
  const double a = std::exp(-w_ * dt);
  const double b = rms_ * std::sqrt(std::max(0.0, 1.0 - a * a));
  for (auto& x : x_) x = a * x + b * n_(rng_);
}

ReceiverModel::ReceiverModel(const meridian::config::Receiver& c, double noise_rms_rad, std::uint64_t seed)
    : c_(c),
      hpbw_(meridian::config::beamwidth_rad(c)),
      k_v_per_rad_(c.error_sensitivity_v_per_mrad() * 1e3 * c.true_sensitivity_factor()),
      noise_(noise_rms_rad, c.noise_bandwidth_rad_s(), seed) {}

void ReceiverModel::set_sensitivity_factor(double f) {
  c_.set_true_sensitivity_factor(f);
  k_v_per_rad_ = c_.error_sensitivity_v_per_mrad() * 1e3 * f;
}

ReceiverSample ReceiverModel::sample(double dx, double dy, bool signal, double noise_scale) const {
  ReceiverSample s;
  const auto& n = noise_.value();
  const double floor_db = -40.0;
  double gain_db = floor_db;
  double ex = noise_scale * n[0], ey = noise_scale * n[1];
  if (signal) {
    const double th2 = dx * dx + dy * dy;
    gain_db =
        std::max(floor_db, -10.0 * std::log10(std::exp(1.0)) * 4.0 * std::log(2.0) * th2 / (hpbw_ * hpbw_));
    // Monopulse difference over sum: linear near boresight, falling off beyond the main beam.
    const double roll = 1.0 / (1.0 + th2 / (hpbw_ * hpbw_));
    ex += dx * roll;
    ey += dy * roll;
  }
  s.lock = signal && gain_db >= c_.lock_threshold_db();
  s.agc_v = c_.agc_peak_v() + c_.agc_v_per_db() * gain_db;
  s.error_x_v = std::clamp(k_v_per_rad_ * ex, -c_.error_limit_v(), c_.error_limit_v());
  s.error_y_v = std::clamp(k_v_per_rad_ * ey, -c_.error_limit_v(), c_.error_limit_v());
  return s;
}

}  // namespace meridian::sim
