// Burst measurements of sections 2.1 and 2.2.
#include "diag/burst_analysis.hpp"

#include <algorithm>
#include <cmath>

namespace meridian::diag {

DcFigures dc_figures(const std::vector<double>& s) {
  DcFigures f;
  if (s.empty()) return f;
  double sum = 0;
  for (double v : s) sum += v;
  f.mean = sum / static_cast<double>(s.size());
  double r2 = 0;
  for (double v : s) r2 += (v - f.mean) * (v - f.mean);
  f.ripple_rms = std::sqrt(r2 / static_cast<double>(s.size()));
  return f;
}

AcFigures ac_figures(const std::vector<double>& s, double rate_hz, std::size_t window) {
  AcFigures f;
  if (s.size() < window + 1 || !(rate_hz > 0)) {
    f.why = "need more than " + std::to_string(window) + " samples";
    return f;
  }
  double peak = 0;
  for (double v : s) peak = std::max(peak, std::abs(v));
  std::size_t first = 0;
  while (first + window <= s.size() && std::abs(s[first]) > 0.1 * peak) ++first;
  if (first + window > s.size()) {
    f.why = "no sample within 10 % of zero leaves a full window";
    return f;
  }
  double sum2 = 0;
  for (std::size_t k = first; k < first + window; ++k) sum2 += s[k] * s[k];
  f.v_rms = std::sqrt(sum2 / static_cast<double>(window));
  f.first = first;
  std::vector<std::size_t> rising, falling;
  for (std::size_t k = 1; k < s.size(); ++k) {
    if (s[k - 1] < 0 && s[k] >= 0) rising.push_back(k);
    if (s[k - 1] >= 0 && s[k] < 0) falling.push_back(k);
  }
  const auto& same = rising.size() >= 2 ? rising : falling;
  if (same.size() < 2) {
    f.why = "fewer than two polarity changes of the same sense";
    return f;
  }
  f.frequency_hz = rate_hz / static_cast<double>(same[1] - same[0]);
  f.valid = true;
  return f;
}

}  // namespace meridian::diag
