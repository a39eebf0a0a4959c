// Measurements on raw sample bursts, as the 1972 report's sections 2.1 and 2.2 make them. Pure.
#pragma once
#include <cstddef>
#include <string>
#include <vector>

namespace meridian::diag {

/// Section 2.2: mean (eq. 2.1) and ripple, the rms about the mean (eq. 2.2), over all samples.
struct DcFigures {
  double mean = 0.0;
  double ripple_rms = 0.0;
};
DcFigures dc_figures(const std::vector<double>& samples);

/// Section 2.1: 200 consecutive samples starting at one within 10 % of the peak magnitude of zero give
/// V_rms; the frequency is rate / N, N the samples between two polarity changes of the same sense.
struct AcFigures {
  bool valid = false;  // false: no 200-sample window starts near zero (the 1972 report resamples)
  double v_rms = 0.0;
  double frequency_hz = 0.0;
  std::size_t first = 0;  // where the 200-sample window starts
  std::string why;        // when not valid
};
AcFigures ac_figures(const std::vector<double>& samples, double rate_hz, std::size_t window = 200);

}  // namespace meridian::diag
