// W-transform discretisation of first-order sections, as in the 1972 report section 3.1.
#include "control/compensator.hpp"

#include <cmath>
#include <stdexcept>

namespace meridian::control {

std::complex<double> ContinuousSection::response(double omega_rad_s) const {
  const std::complex<double> s(0.0, omega_rad_s);
  const std::complex<double> num = gain * (lead_s * s + 1.0);
  const std::complex<double> den = integrator ? s : (lag_s * s + 1.0);
  return num / den;
}

std::complex<double> DiscreteSection::response(double omega_rad_s, double period_s) const {
  const std::complex<double> z = std::exp(std::complex<double>(0.0, omega_rad_s * period_s));
  return (a0 * z + a1) / (z + b1);
}

namespace {
// Coefficient of w in the prewarped factor (tau s + 1) -> (w / tan(T/(2 tau)) + 1).
double warped(double tau_s, double period_s) {
  if (tau_s <= 0.0) return 0.0;
  const double half_angle = period_s / (2.0 * tau_s);
  if (half_angle >= M_PI / 2.0) {
    throw std::invalid_argument("corner frequency at or above the Nyquist frequency of the sample rate");
  }
  return 1.0 / std::tan(half_angle);
}
}  // namespace

DiscreteSection discretise_w(const ContinuousSection& section, double period_s) {
  if (!(period_s > 0.0) || !std::isfinite(period_s)) throw std::invalid_argument("period must be > 0");
  // N(w) = n1 w + n0, D(w) = d1 w + d0.
  const double n1 = section.gain * warped(section.lead_s, period_s);
  const double n0 = section.gain;
  double d1 = 0.0;
  double d0 = 0.0;
  if (section.integrator) {
    d1 = 2.0 / period_s;
    d0 = 0.0;
  } else {
    d1 = warped(section.lag_s, period_s);
    d0 = 1.0;
  }
  // w = (z-1)/(z+1): G(z) = ((n1+n0) z + (n0-n1)) / ((d1+d0) z + (d0-d1)).
  const double norm = d1 + d0;
  return DiscreteSection{(n1 + n0) / norm, (n0 - n1) / norm, (d0 - d1) / norm};
}

bool SectionFilter::preset(double out, double in) {
  const double k = c_.a1 - c_.a0 * c_.b1;
  if (std::abs(k) < 1e-15) return false;
  f_prev_ = (out - c_.a0 * in) / k;
  return true;
}

}  // namespace meridian::control
