// Step-response figures and the 1972 report's position loop performance index (section 2.11).
#pragma once
#include <vector>

namespace meridian::control {

struct StepMetrics {
  double overshoot_pct = 0.0;  // peak beyond the final value, percent of the step
  double rise_s = 0.0;         // 10 % to 90 % of the step
  double settling_s = 0.0;     // from the step until the response stays within 5 % of the step
  double ppi = 0.0;            // PPI_2 (type II) with the 1972 report's floors OS >= 40, ST >= 1.5
  double ppi_type1 = 0.0;      // PPI_1 with its floor ST >= 0.75
  bool settled = false;        // the response entered the 5 % band and stayed there
};

/// Figures of a step from y0 to y1 starting at t[0]. t in seconds, y in any unit. Not for the periodic path.
StepMetrics step_metrics(const std::vector<double>& t, const std::vector<double>& y, double y0, double y1);

/// PPI_2 = (1/3.5) (3 OS/40 + ST/3), OS in percent floored at 40, ST in seconds floored at 1.5.
double ppi_type2(double overshoot_pct, double settling_s);
/// PPI_1 = (1/0.75) (OS/8 + ST), ST floored at 0.75.
double ppi_type1(double overshoot_pct, double settling_s);

}  // namespace meridian::control
