// The 1972 report's spiral scan (3.4) and antenna position program (3.2).
#include <gtest/gtest.h>

#include <cmath>

#include "pointing/position_program.hpp"
#include "pointing/spiral_scan.hpp"

namespace mp = meridian::pointing;

TEST(SpiralScan, ConstantsMatchTheReportsRoundedOnes) {
  // a = 0.36 sqrt(v r_max), w = 5.6 sqrt(v / r_max) in the 1972 report; exact: sqrt(2/(5 pi)), sqrt(10 pi).
  const mp::SpiralScan s(1.0, 1.0);
  EXPECT_NEAR(s.a(), 0.36, 0.005);
  EXPECT_NEAR(s.omega(), 5.6, 0.01);
}

TEST(SpiralScan, TwoAndAHalfTurnsOutToRmax) {
  const double v = 1.0 * M_PI / 180, r = 2.0 * M_PI / 180;  // the 1972 report's 1 deg/s, a 2 deg scan
  const mp::SpiralScan s(v, r);
  // Count the turns by unwrapping the angle of (X, Y) from its start along +X (w z -> 0 as t -> 0).
  double turns = 0, prev = 0, x = 0, y = 0;
  for (double t = 0.001; t < s.duration_s(); t += 0.001) {
    s.offset(t, x, y);
    const double ang = std::atan2(y, x);
    turns += std::remainder(ang - prev, 2 * M_PI) / (2 * M_PI);
    prev = ang;
  }
  EXPECT_NEAR(turns, 2.5, 0.01);
  s.offset(s.duration_s() * (1 - 1e-9), x, y);
  EXPECT_NEAR(std::hypot(x, y), r, 1e-6);
  s.offset(s.duration_s() + 1, x, y);
  EXPECT_EQ(std::hypot(x, y), 0.0);  // over: no offset
}

TEST(SpiralScan, TangentialVelocityIsConstant) {
  // v = a zdot sqrt(1 + w^2 z^2): within 2 % of the asked v once w z > 5 (after the first turn), and the
  // rate agrees with the numerical derivative of the offset.
  const double v = 1.0 * M_PI / 180, r = 2.0 * M_PI / 180;
  const mp::SpiralScan s(v, r);
  for (double t = 0.0; t < s.duration_s(); t += 0.05) {
    const double z = std::sqrt(t);
    if (s.omega() * z < 5.0) continue;
    double vx = 0, vy = 0, x1 = 0, y1 = 0, x2 = 0, y2 = 0;
    s.rate(t, vx, vy);
    EXPECT_NEAR(std::hypot(vx, vy), v, 0.02 * v) << t;
    s.offset(t - 1e-4, x1, y1);
    s.offset(t + 1e-4, x2, y2);
    EXPECT_NEAR(vx, (x2 - x1) / 2e-4, 1e-6);
    EXPECT_NEAR(vy, (y2 - y1) / 2e-4, 1e-6);
  }
}

TEST(PositionProgram, LinearInterpolationTimeAndPositionBias) {
  mp::AxisPredict tab;
  tab.t0 = 1'000'000'000'000'000'000LL;
  for (int i = 0; i < 10; ++i) tab.angle_rad.push_back(0.1 * i + 0.01 * i * i);
  mp::ProgramParams p;
  const auto at = [&](double s) { return tab.t0 + meridian::time::nanoseconds(s); };
  // The 1972 report's X_pm = X_pn + (X_p(n+1) - X_pn) m T: at 3.25 s, a quarter of the way from 3 to 4.
  auto s = mp::position_program(tab, p, at(3.25), 0.0);
  ASSERT_TRUE(s.valid);
  EXPECT_NEAR(s.command_rad, tab.angle_rad[3] + 0.25 * (tab.angle_rad[4] - tab.angle_rad[3]), 1e-12);
  // Time bias reads the predict later; position bias and the encoder correction add.
  p.time_bias_s = 1.0;
  p.position_bias_rad = 0.002;
  p.encoder_correction_rad = -0.001;
  s = mp::position_program(tab, p, at(3.25), 0.5);
  EXPECT_NEAR(s.command_rad, tab.angle_rad[4] + 0.25 * (tab.angle_rad[5] - tab.angle_rad[4]) + 0.002, 1e-12);
  EXPECT_NEAR(s.error_rad, s.command_rad - 0.5 - 0.001, 1e-12);
  EXPECT_FALSE(mp::position_program(tab, p, at(8.5), 0.0).valid);  // 9.5 s is past the table
}

TEST(PositionProgram, LimitsAndSmoothInterpolation) {
  mp::AxisPredict tab;
  tab.t0 = 0;
  for (int i = 0; i < 20; ++i) tab.angle_rad.push_back(std::sin(0.1 * i));
  mp::ProgramParams p;
  p.max_rad = 0.5;
  p.error_limit_rad = 0.01;
  auto s = mp::position_program(tab, p, meridian::time::nanoseconds(9.0), 0.0);
  EXPECT_TRUE(s.limited);
  EXPECT_EQ(s.command_rad, 0.5);
  EXPECT_EQ(s.error_rad, 0.01);
  // Cubic: closer to the true sine than linear, velocity continuous across the whole seconds.
  p = mp::ProgramParams{};
  p.interpolation = mp::Interpolation::kCubic;
  double worst_cubic = 0, worst_linear = 0;
  for (double t = 1.0; t < 18.0; t += 0.05) {
    auto c = mp::position_program(tab, p, meridian::time::nanoseconds(t), 0.0);
    auto l = mp::position_program(tab, mp::ProgramParams{}, meridian::time::nanoseconds(t), 0.0);
    worst_cubic = std::max(worst_cubic, std::abs(c.command_rad - std::sin(0.1 * t)));
    worst_linear = std::max(worst_linear, std::abs(l.command_rad - std::sin(0.1 * t)));
  }
  EXPECT_LT(worst_cubic, 0.1 * worst_linear);
  const auto before = mp::position_program(tab, p, meridian::time::nanoseconds(5.0 - 1e-6), 0.0);
  const auto after = mp::position_program(tab, p, meridian::time::nanoseconds(5.0 + 1e-6), 0.0);
  EXPECT_NEAR(before.rate_rad_s, after.rate_rad_s, 1e-5);
  EXPECT_NEAR(after.rate_rad_s, 0.1 * std::cos(0.5), 1e-3);
}
