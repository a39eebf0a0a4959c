// Antenna position program.
#include "pointing/position_program.hpp"

#include <algorithm>
#include <cmath>

namespace meridian::pointing {

ProgramSample position_program(const AxisPredict& tab, const ProgramParams& p, meridian::time::TaiNs t,
                               double enc) {
  ProgramSample s;
  const auto& x = tab.angle_rad;
  if (x.size() < 2) return s;
  // Time bias: X'_pn = X_p(n + T_bias).
  const auto last = static_cast<double>(x.size() - 1);
  double ts = meridian::time::seconds(t - tab.t0) + p.time_bias_s;
  // The table's own end points belong to it: ns -> s rounding must not push them out.
  if (!(ts >= -1e-9) || ts > last + 1e-9) return s;
  ts = std::clamp(ts, 0.0, last);
  const auto n = static_cast<std::size_t>(std::min(std::floor(ts), last - 1));
  const double f = ts - static_cast<double>(n);  // the 1972 report's m T within the second
  double value = 0, rate = 0, accel = 0;
  if (p.interpolation == Interpolation::kLinear || x.size() < 4) {
    // X_pm = X'_pn + (X'_p(n+1) - X'_pn) m T / 1 s.
    value = x[n] + (x[n + 1] - x[n]) * f;
    rate = x[n + 1] - x[n];
  } else {
    // Cubic Hermite with central-difference slopes: continuous position and velocity across seconds.
    const std::size_t i0 = n == 0 ? 0 : n - 1, i3 = std::min(n + 2, x.size() - 1);
    const double m1 = (x[n + 1] - x[i0]) / static_cast<double>(n + 1 - i0);
    const double m2 = (x[i3] - x[n]) / static_cast<double>(i3 - n);
    const double f2 = f * f, f3 = f2 * f;
    value = (2 * f3 - 3 * f2 + 1) * x[n] + (f3 - 2 * f2 + f) * m1 + (-2 * f3 + 3 * f2) * x[n + 1] +
            (f3 - f2) * m2;
    rate = (6 * f2 - 6 * f) * x[n] + (3 * f2 - 4 * f + 1) * m1 + (-6 * f2 + 6 * f) * x[n + 1] +
           (3 * f2 - 2 * f) * m2;
    accel = (12 * f - 6) * x[n] + (6 * f - 4) * m1 + (-12 * f + 6) * x[n + 1] + (6 * f - 2) * m2;
  }
  // Position bias, then the mount's limits.
  double cmd = value + p.position_bias_rad;
  if (cmd > p.max_rad || cmd < p.min_rad) {
    cmd = std::clamp(cmd, p.min_rad, p.max_rad);
    rate = accel = 0.0;
    s.limited = true;
  }
  // Servo error with the encoder correction constant, checked against its limit.
  double err = cmd - enc + p.encoder_correction_rad;
  if (std::abs(err) > p.error_limit_rad) {
    err = std::copysign(p.error_limit_rad, err);
    s.limited = true;
  }
  s.valid = true;
  s.command_rad = cmd;
  s.rate_rad_s = rate;
  s.accel_rad_s2 = accel;
  s.error_rad = err;
  return s;
}

}  // namespace meridian::pointing
