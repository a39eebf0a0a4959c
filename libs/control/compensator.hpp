// First-order compensators of the 1972 report (section 3.1) and their W-transform discretisation.
#pragma once
#include <complex>

namespace meridian::control {

/// Continuous first-order section G(s) = gain * (lead_s * s + 1) / (lag_s * s + 1), or, when
/// integrator is set, G(s) = gain * (lead_s * s + 1) / s. Time constants in seconds; 0 means absent.
struct ContinuousSection {
  double gain = 1.0;
  double lead_s = 0.0;
  double lag_s = 0.0;
  bool integrator = false;

  /// Frequency response at s = j*omega_rad_s.
  std::complex<double> response(double omega_rad_s) const;
};

/// Discrete section G(z) = (a0 z + a1) / (z + b1), the 1972 report's general form after (3.5).
struct DiscreteSection {
  double a0 = 0.0;
  double a1 = 0.0;
  double b1 = 0.0;

  /// Frequency response at z = exp(j*omega*T).
  std::complex<double> response(double omega_rad_s, double period_s) const;
};

/// The 1972 report's W-transform (eqs. 3.1, 3.2): w = (z-1)/(z+1); every corner 1/tau of the section is
/// prewarped to v = tan(T/(2 tau)) so that the factor (tau s + 1) becomes (w/v + 1); a pure s (the
/// integrator) maps to (2/T) w. Exact at DC and at every corner frequency. Start-up only.
DiscreteSection discretise_w(const ContinuousSection& section, double period_s);

/// Runs a DiscreteSection as the 1972 report's difference equations:
///   f(n) = in(n) - b1 f(n-1);  out(n) = a0 f(n) + a1 f(n-1).
/// Safe in the periodic path (no allocation).
class SectionFilter {
 public:
  SectionFilter() = default;
  explicit SectionFilter(const DiscreteSection& coefficients) : c_(coefficients) {}

  /// One sample; advances the state.
  double step(double in) {
    const double f = in - c_.b1 * f_prev_;
    const double out = c_.a0 * f + c_.a1 * f_prev_;
    f_prev_ = f;
    return out;
  }
  /// Output the section would give for `in` without advancing (used for anti-windup decisions).
  double peek(double in) const { return c_.a0 * (in - c_.b1 * f_prev_) + c_.a1 * f_prev_; }
  /// Sets the state so that the next step(in) returns `out`: bumpless transfer. Returns false when
  /// the section cannot be placed there (a1 - a0 b1 == 0).
  bool preset(double out, double in);
  void reset() { f_prev_ = 0.0; }
  double state() const { return f_prev_; }
  const DiscreteSection& coefficients() const { return c_; }

 private:
  DiscreteSection c_{};
  double f_prev_ = 0.0;
};

}  // namespace meridian::control
