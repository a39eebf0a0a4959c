// Step-response metrics.
#include "control/step_metrics.hpp"

#include <algorithm>
#include <cmath>

namespace meridian::control {

double ppi_type2(double overshoot_pct, double settling_s) {
  return (3.0 * std::max(overshoot_pct, 40.0) / 40.0 + std::max(settling_s, 1.5) / 3.0) / 3.5;
}

double ppi_type1(double overshoot_pct, double settling_s) {
  return (overshoot_pct / 8.0 + std::max(settling_s, 0.75)) / 0.75;
}

StepMetrics step_metrics(const std::vector<double>& t, const std::vector<double>& y, double y0, double y1) {
  StepMetrics m;
  const std::size_t n = std::min(t.size(), y.size());
  const double step = y1 - y0;
  if (n < 2 || step == 0.0) return m;
  double peak = 0.0;
  double t10 = -1.0;
  double t90 = -1.0;
  std::size_t last_out = 0;
  bool ever_out = false;
  for (std::size_t i = 0; i < n; ++i) {
    const double frac = (y[i] - y0) / step;  // 0 at start, 1 at the final value
    peak = std::max(peak, frac);
    if (t10 < 0.0 && frac >= 0.1) t10 = t[i];
    if (t90 < 0.0 && frac >= 0.9) t90 = t[i];
    if (std::abs(frac - 1.0) > 0.05) {
      last_out = i;
      ever_out = true;
    }
  }
  m.overshoot_pct = std::max(0.0, (peak - 1.0) * 100.0);
  m.rise_s = (t10 >= 0.0 && t90 >= 0.0) ? t90 - t10 : t[n - 1] - t[0];
  m.settled = !ever_out || last_out + 1 < n;
  m.settling_s = (ever_out ? (last_out + 1 < n ? t[last_out + 1] : t[n - 1]) : t[0]) - t[0];
  m.ppi = ppi_type2(m.overshoot_pct, m.settling_s);
  m.ppi_type1 = ppi_type1(m.overshoot_pct, m.settling_s);
  return m;
}

}  // namespace meridian::control
