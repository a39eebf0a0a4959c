// The predict-error estimator: a Kalman filter whose states are the model of what the predicts get wrong
// over a pass, instead of a low-pass of the receiver's error (the 1972 report's G_f).
//
// States: the time bias tau (s; the target runs tau ahead of its predicts), the RF axis's misalignment mu
// (rad on the sky: across axis 2, along axis 2; the RF axis points mu off the mechanical axis) and a slowly
// varying residual r per axis (rad, axis frame; a random walk). Measured per receiver sample, per axis:
// where the target is, as the receiver sees it from the encoder, less the predicted position,
//   z = encoder + track error - predict = H x + noise,
//   H (axis 1) = [ v1, -g, 0, 1, 0 ],  H (axis 2) = [ v2, 0, -1, 0, 1 ],  g = 1 / |cos(axis 2)|,
// with v the predicted axis rates: the geometry of the pass makes tau and mu separable as the rate
// changes. z does not depend on the correction the servo is following, so the estimate is open-loop: the
// same in PROGRAM, AUTOTRACK and AUGMENT, and its correction H x-hat has no loop dynamics of its own. The
// receiver noise is the station's first-order process of rms sigma and bandwidth w_R, sampled every T:
// its samples are nearly white, with the variance of their mean that of white samples of
// sigma^2 (1 + a) / (1 - a), a = exp(-w_R T). Pure; no allocation after construction.
#pragma once
#include <array>
#include <cstdint>

namespace meridian::augment {

struct EstimatorParams {
  double noise_rms_rad = 2e-3;           // receiver error-channel noise, rms per axis (on the sky)
  double noise_bandwidth_rad_s = 62.8;   // its bandwidth w_R
  double period_s = 0.05;                // sample interval
  double time_bias_prior_s = 0.1;        // 1-sigma before any data
  double misalignment_prior_rad = 5e-3;  // 1-sigma before any data, each axis
  double time_bias_walk_s2_s = 1e-9;     // random-walk intensity of tau (s^2/s)
  double residual_walk_rad2_s = 1e-11;   // random-walk intensity of r (rad^2/s), each axis
  double gate_sigma = 5.0;               // a sample this many sigma off the model is refused
  int refit_after = 40;                  // this many refused samples in a row: the model is started again
};

/// Geometry of one instant: the predicted axis angles, rates and accelerations.
struct Geometry {
  std::array<double, 2> position_rad{0, 0};
  std::array<double, 2> velocity_rad_s{0, 0};
  std::array<double, 2> accel_rad_s2{0, 0};
};

class PredictErrorEstimator {
 public:
  static constexpr int kN = 5;  // tau, mu1, mu2, r1, r2
  using Vec = std::array<double, kN>;
  using Mat = std::array<Vec, kN>;

  PredictErrorEstimator() : PredictErrorEstimator(EstimatorParams{}) {}
  explicit PredictErrorEstimator(const EstimatorParams& p);

  /// Back to the prior (a new target, a new plan).
  void reset();
  /// The demand's time bias changed by -d: the error the predicts leave moves by d (the covariance stays).
  void shift_time_bias(double d_s) { x_[0] += d_s; }
  /// Propagates the model by dt seconds: the random walks' covariance grows, the means stay.
  void predict(double dt_s);
  /// One receiver sample: z per axis (rad, axis frame) at this geometry. Returns the number of axes taken
  /// (a sample off the model by more than gate_sigma is refused and counted). Non-finite input: 0.
  int update(const std::array<double, 2>& z_rad, const Geometry& g);

  /// The modelled predict error at this geometry (rad, axis frame): the correction to add to the predicts.
  std::array<double, 2> correction(const Geometry& g) const;
  /// Its rate (rad/s), from the geometry's rates and accelerations.
  std::array<double, 2> correction_rate(const Geometry& g) const;
  /// 1-sigma of the correction (rad, axis frame), from the covariance.
  std::array<double, 2> correction_sigma(const Geometry& g) const;

  double time_bias_s() const { return x_[0]; }
  double time_bias_sigma_s() const;
  std::array<double, 2> misalignment_rad() const { return {x_[1], x_[2]}; }
  std::array<double, 2> misalignment_sigma_rad() const;
  std::array<double, 2> residual_rad() const { return {x_[3], x_[4]}; }
  std::array<double, 2> residual_sigma_rad() const;
  const Vec& state() const { return x_; }
  const Mat& covariance() const { return P_; }

  std::uint64_t samples() const { return samples_; }  // axis samples taken
  std::uint64_t refused() const { return refused_; }  // axis samples refused by the gate
  std::uint64_t refits() const { return refits_; }    // restarts after refit_after refusals in a row
  /// Measurement variance of one sample of one axis on the sky (rad^2).
  double sample_variance() const { return r_; }
  /// The last update's innovation per axis (rad, axis frame) and whether that axis was taken.
  const std::array<double, 2>& innovation_rad() const { return nu_; }
  const std::array<bool, 2>& innovation_taken() const { return nu_taken_; }

 private:
  EstimatorParams p_;
  double r_ = 0;  // effective white variance per sample, on the sky
  Vec x_{};
  Mat P_{};
  std::uint64_t samples_ = 0, refused_ = 0, refits_ = 0;
  int refused_run_ = 0;
  std::array<double, 2> nu_{0, 0};
  std::array<bool, 2> nu_taken_{false, false};
  static std::array<Vec, 2> rows(const Geometry& g);
};

}  // namespace meridian::augment
