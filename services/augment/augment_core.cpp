// Augmentation filter.
#include "augment_core.hpp"

#include <algorithm>
#include <cmath>

namespace meridian::augment {

AugmentFilter::AugmentFilter(double kf, double T, double limit) : kf_(kf), T_(T), limit_(limit) {}

double AugmentFilter::step(double e, bool integrate) {
  if (!integrate || !std::isfinite(e)) {
    // Frozen: the state stays; the next integration starts from this sample, not from a stale one.
    have_prev_ = false;
    return y_;
  }
  // The first sample after a reset or a freeze starts the trapezoid from zero: integration begins now.
  const double ep = have_prev_ ? e_prev_ : 0.0;
  // Integrator K_f / s: y1_k = y1_{k-1} + K_f T/2 (e_k + e_{k-1}); held within the limit (anti-windup).
  const double y1_prev = y1_;
  y1_ = std::clamp(y1_ + 0.5 * kf_ * T_ * (e + ep), -limit_, limit_);
  // Lag K_f / (s + K_f): y_k = a y_{k-1} + b (y1_k + y1_{k-1}), a = (1 - K_f T/2)/(1 + K_f T/2), b = (K_f
  // T/2)/(1 + K_f T/2).
  const double h = 0.5 * kf_ * T_;
  y_ = ((1 - h) * y_ + h * (y1_ + y1_prev)) / (1 + h);
  e_prev_ = e;
  have_prev_ = true;
  return y_;
}

}  // namespace meridian::augment
