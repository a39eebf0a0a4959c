// Step-response figures and the 1972 report's PPI (section 2.11).
#include "control/step_metrics.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace mc = meridian::control;

TEST(StepMetrics, SecondOrderStepMatchesTheClosedForm) {
  // y = 1 - exp(-z w t) (cos(wd t) + z/sqrt(1-z^2) sin(wd t)), z = 0.3, w = 6: overshoot
  // exp(-pi z / sqrt(1-z^2)) = 37.2 %; 5 % settling about 4.0/(z w) = 2.2 s (first exit of the band).
  const double z = 0.3, w = 6.0, wd = w * std::sqrt(1 - z * z);
  std::vector<double> t, y;
  for (int k = 0; k <= 10000; ++k) {
    const double tt = k * 1e-3;
    t.push_back(tt);
    y.push_back(1 -
                std::exp(-z * w * tt) * (std::cos(wd * tt) + z / std::sqrt(1 - z * z) * std::sin(wd * tt)));
  }
  const auto m = mc::step_metrics(t, y, 0.0, 1.0);
  EXPECT_NEAR(m.overshoot_pct, 100 * std::exp(-M_PI * z / std::sqrt(1 - z * z)), 0.05);
  EXPECT_GT(m.settling_s, 1.3);
  EXPECT_LT(m.settling_s, 2.3);
  EXPECT_TRUE(m.settled);
}

TEST(StepMetrics, PpiFloorsGiveOneAtTheReportsNominal) {
  // PPI_2 = (1/3.5)(3 OS/40 + ST/3): 1.0 at OS = 40 %, ST = 1.5 s; and the floors hold it there.
  EXPECT_DOUBLE_EQ(mc::ppi_type2(40, 1.5), 1.0);
  EXPECT_DOUBLE_EQ(mc::ppi_type2(10, 0.5), 1.0);
  EXPECT_NEAR(mc::ppi_type2(60, 3.0), (3 * 60 / 40.0 + 1.0) / 3.5, 1e-12);
  // PPI_1 = (1/0.75)(OS/8 + ST): 1.0 at OS = 0, ST = 0.75 s.
  EXPECT_DOUBLE_EQ(mc::ppi_type1(0, 0.75), 1.0);
  EXPECT_NEAR(mc::ppi_type1(8, 1.5), 3.333333333, 1e-6);
}

TEST(StepMetrics, NegativeStepsAreMeasuredTheSameWay) {
  std::vector<double> t{0, 1, 2, 3, 4}, y{0, -0.5, -1.2, -1.0, -1.0};
  const auto m = mc::step_metrics(t, y, 0.0, -1.0);
  EXPECT_NEAR(m.overshoot_pct, 20.0, 1e-9);
  EXPECT_DOUBLE_EQ(m.settling_s, 3.0);
}
