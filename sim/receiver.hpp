// The simulated tracking receiver: a Gaussian main beam for the dish and frequency, AGC and lock from the
// beam gain, monopulse X/Y error voltages through the error sensitivity, and the error-channel noise of
// the 1972 report's section 4.3: a spectrum flat to omega_R with a given rms (a first-order Gauss-Markov
// process, phi(w) = K_R w_R^2 / (w_R^2 + w^2), updated exactly for any step). Seeded: deterministic.
// Pure.
#pragma once
#include <array>
#include <cstdint>
#include <random>

#include "config.pb.h"

namespace meridian::sim {

/// The receiver's noise: two independent channels (rad, angle equivalent).
class ReceiverNoise {
 public:
  ReceiverNoise(double rms_rad, double bandwidth_rad_s, std::uint64_t seed);
  /// Advances the process by dt seconds (exact discretisation: a = exp(-w_R dt)).
  void advance(double dt_s);
  const std::array<double, 2>& value() const { return x_; }
  double rms() const { return rms_; }
  double bandwidth() const { return w_; }

 private:
  double rms_, w_;
  std::array<double, 2> x_{0.0, 0.0};
  std::mt19937_64 rng_;
  std::normal_distribution<double> n_{0.0, 1.0};
};

struct ReceiverSample {
  double error_x_v = 0.0, error_y_v = 0.0, agc_v = 0.0;
  bool lock = false;
};

class ReceiverModel {
 public:
  ReceiverModel(const meridian::config::Receiver& config, double noise_rms_rad, std::uint64_t seed);
  /// Half-power beamwidth (rad): 1.2 lambda / D (an edge-tapered circular aperture).
  double beamwidth_rad() const { return hpbw_; }
  /// Sample for the target offset from the RF axis along axis 1 (on the sky) and axis 2, rad. No signal
  /// (target below the horizon, unknown, or blanked): AGC at the floor, no lock, noise on the errors.
  /// `noise_scale` scales the error-channel noise (a stronger source: a collimation tower).
  ReceiverSample sample(double dx_rad, double dy_rad, bool signal, double noise_scale = 1.0) const;
  /// A fault: the true sensitivity over the nominal (receiver.true_sensitivity_factor).
  void set_sensitivity_factor(double f);
  void advance(double dt_s) { noise_.advance(dt_s); }
  const ReceiverNoise& noise() const { return noise_; }

 private:
  meridian::config::Receiver c_;
  double hpbw_ = 0.0;
  double k_v_per_rad_ = 0.0;
  ReceiverNoise noise_;
};

}  // namespace meridian::sim
