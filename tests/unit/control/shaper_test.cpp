// Command shaping: rate, acceleration and position limits with braking distance.
#include "control/shaper.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace mc = meridian::control;

namespace {
const mc::AxisLimitsRad kLimits{-1.0, 1.0, 0.1, 0.05};
constexpr double kDt = 0.05;
}  // namespace

TEST(Shaper, NeverExceedsRateOrAcceleration) {
  mc::AxisShaper s(kLimits);
  s.reset(-0.9);
  double v_prev = 0.0;
  for (int k = 0; k < 2000; ++k) {
    const auto c = s.step_position(0.9, 0.0, kDt);
    EXPECT_LE(std::abs(c.velocity_rad_s), kLimits.max_rate_rad_s + 1e-12);
    EXPECT_LE(std::abs(c.velocity_rad_s - v_prev), kLimits.max_accel_rad_s2 * kDt + 1e-12);
    v_prev = c.velocity_rad_s;
  }
  EXPECT_NEAR(s.last().position_rad, 0.9, 1e-9);
  EXPECT_NEAR(s.last().velocity_rad_s, 0.0, 1e-12);
}

TEST(Shaper, MoveTakesTheTimeOptimalProfile) {
  // 1.8 rad at 0.1 rad/s with 0.05 rad/s^2: 2 s up, 2 s down (0.2 rad), 16 s cruise: 20 s in all.
  mc::AxisShaper s(kLimits);
  s.reset(-0.9);
  int k = 0;
  while (std::abs(s.last().position_rad - 0.9) > 1e-9 || std::abs(s.last().velocity_rad_s) > 1e-12) {
    s.step_position(0.9, 0.0, kDt);
    ASSERT_LT(++k, 100000);
  }
  EXPECT_NEAR(k * kDt, 20.0, 0.5);
}

TEST(Shaper, RateCommandBrakesToStopAtTheSoftwareLimit) {
  // Running at full rate toward +1 rad, the command starts braking v^2/(2a) = 0.1 rad before the limit and
  // stops on it, never past it.
  mc::AxisShaper s(kLimits);
  s.reset(0.0);
  double first_brake = NAN;
  double v_prev = 0.0;
  for (int k = 0; k < 1000; ++k) {
    const auto c = s.step_rate(0.1, kDt);
    EXPECT_LE(c.position_rad, 1.0);
    if (std::isnan(first_brake) && c.velocity_rad_s < v_prev - 1e-12) first_brake = c.position_rad;
    v_prev = c.velocity_rad_s;
  }
  EXPECT_NEAR(s.last().position_rad, 1.0, 1e-9);
  EXPECT_NEAR(s.last().velocity_rad_s, 0.0, 1e-12);
  EXPECT_NEAR(first_brake, 1.0 - 0.1 * 0.1 / (2 * 0.05), 0.01);
}

TEST(Shaper, TargetBeyondLimitIsClampedAndFlagged) {
  mc::AxisShaper s(kLimits);
  s.reset(0.95);
  const auto c = s.step_position(3.0, 0.0, kDt);
  EXPECT_TRUE(c.limited);
  for (int k = 0; k < 400; ++k) s.step_position(3.0, 0.0, kDt);
  EXPECT_NEAR(s.last().position_rad, 1.0, 1e-9);
}

TEST(Shaper, FollowsAMovingTargetWithItsVelocity) {
  mc::AxisShaper s(kLimits);
  s.reset(0.0);
  for (int k = 1; k <= 400; ++k) s.step_position(0.02 * k * kDt, 0.02, kDt);
  EXPECT_NEAR(s.last().velocity_rad_s, 0.02, 1e-9);
  EXPECT_NEAR(s.last().position_rad, 0.02 * 400 * kDt, 1e-9);
}
