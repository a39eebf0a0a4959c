// The estimator's sample matching and its entry blend.
#include "estimator_inputs.hpp"

#include <algorithm>
#include <cmath>

namespace meridian::augment {

SampleMatcher::SampleMatcher(double period_s)
    : period_s_(period_s), half_ns_(static_cast<std::int64_t>(std::llround(period_s * 0.5e9))) {}

const EncoderSample* SampleMatcher::encoder_of(std::uint64_t tick, std::int64_t tai_ns) const {
  for (std::size_t i = 0; i < encoders_.size(); ++i) {
    const auto& e = encoders_.at(i);
    if (e.tick == tick && e.tai_ns > tai_ns - half_ns_ && e.tai_ns < tai_ns + half_ns_) return &e;
  }
  return nullptr;
}

bool SampleMatcher::geometry_at(std::int64_t tai_ns, DemandAt& out) const {
  const DemandSample* best = nullptr;
  for (std::size_t i = 0; i < demands_.size(); ++i) {
    const auto& d = demands_.at(i);
    if (d.tai_ns <= tai_ns + half_ns_ && (!best || d.tai_ns > best->tai_ns)) best = &d;
  }
  if (!best) return false;
  const double dt = static_cast<double>(tai_ns - best->tai_ns) * 1e-9;
  if (dt > 2.0 * period_s_) return false;
  for (std::size_t k = 0; k < 2; ++k) {
    const auto& g = best->g;
    out.g.position_rad[k] = g.position_rad[k] + g.velocity_rad_s[k] * dt + 0.5 * g.accel_rad_s2[k] * dt * dt;
    out.g.velocity_rad_s[k] = g.velocity_rad_s[k] + g.accel_rad_s2[k] * dt;
    out.g.accel_rad_s2[k] = g.accel_rad_s2[k];
  }
  out.usable = best->usable;
  out.time_bias_s = best->time_bias_s;
  out.carried_s = dt;
  return true;
}

Blended EntryBlend::step(std::int64_t tai_ns, const std::array<double, 2>& model,
                         const std::array<double, 2>& model_rate, bool augmenting) {
  Blended b;
  const double u = entry_s_ > 0 ? static_cast<double>(tai_ns - from_tai_) * 1e-9 / entry_s_ : 1.0;
  const double uc = std::clamp(u, 0.0, 1.0);
  const double w = augmenting ? uc * uc * (3 - 2 * uc) : 0.0;
  const double dw = augmenting && entry_s_ > 0 && u > 0 && u < 1 ? 6 * u * (1 - u) / entry_s_ : 0.0;
  for (std::size_t i = 0; i < 2; ++i) {
    const double v = std::clamp(w * model[i] + (1 - w) * from_[i], -limit_, limit_);
    b.correction_rad[i] = augmenting ? v : 0.0;
    b.rate_rad_s[i] = augmenting ? w * model_rate[i] + dw * (model[i] - from_[i]) : 0.0;
    sent_[i] = b.correction_rad[i];
  }
  return b;
}

}  // namespace meridian::augment
