// Every safety rule of docs/architecture.md "Modes and safety", driven through the pure servo core.
#include "servo_core.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "closed_loop.hpp"

namespace ms = meridian::servo;
using meridian::testing::ClosedLoop;

namespace {
constexpr double kDeg = M_PI / 180;
}

TEST(ServoSafety, StandbyHoldsBrakesAndDrivesNothing) {
  ClosedLoop loop;
  const auto out = loop.tick();
  EXPECT_EQ(out.mode, ms::ServoMode::kStandby);
  for (const auto& a : out.axis) {
    EXPECT_FALSE(a.brake_release);
    EXPECT_EQ(a.valve_ma, 0.0);
  }
}

TEST(ServoSafety, SoftwareLimitWithBrakingDistance) {
  // Driving at the manual rate limit toward +85 deg, the command brakes to stop on the software limit;
  // the axis follows with the loop's small overshoot (well inside the switch 1 deg beyond) and never
  // reaches the limit switch.
  ClosedLoop loop({}, 0.0, 80 * kDeg, 0.0);
  ASSERT_EQ(loop.request(ms::ServoMode::kManualRate, 2.0 * kDeg, 0.0), std::nullopt);
  double max_angle = -1;
  for (int k = 0; k < 400; ++k) {
    const auto out = loop.tick();
    EXPECT_LE(out.axis[0].command_rad, 85 * kDeg + 1e-12);
    max_angle = std::max(max_angle, loop.angle(0));
  }
  EXPECT_LT(max_angle, 85.3 * kDeg);
  EXPECT_GT(max_angle, 84.9 * kDeg);
  EXPECT_NEAR(loop.angle(0), 85 * kDeg, 0.02 * kDeg);
  EXPECT_FALSE(loop.hw().frame(true).axis(0).limit_pos());
  EXPECT_NEAR(loop.rate(0), 0.0, 0.01 * kDeg);
}

TEST(ServoSafety, RateAndAccelerationLimitsOnASlew) {
  // A 60 deg slew: the measured rate stays within the 5 deg/s limit (plus the loop's small overshoot) and
  // the commanded acceleration within 10 deg/s^2.
  ClosedLoop loop({}, 0.0, -30 * kDeg, 0.0);
  ASSERT_EQ(loop.request(ms::ServoMode::kManualPosition, 30 * kDeg, 0.0), std::nullopt);
  double vmax = 0, v_prev = 0;
  for (int k = 0; k < 600; ++k) {
    const auto out = loop.tick();
    vmax = std::max(vmax, std::abs(loop.rate(0)));
    EXPECT_LE(std::abs(out.axis[0].velocity_rad_s - v_prev), 10 * kDeg * 0.05 + 1e-12);
    v_prev = out.axis[0].velocity_rad_s;
  }
  EXPECT_LT(vmax, 5.0 * kDeg * 1.1);
  EXPECT_NEAR(loop.angle(0), 30 * kDeg, 0.01 * kDeg);
}

TEST(ServoSafety, AntiWindupKeepsTheIntegratorStillWhileSaturated) {
  // Axis blocked (hydraulics cut at the hardware, drive saturates): the integrator of C must not run
  // away; once released the axis reaches the target without a large overshoot.
  ClosedLoop loop;
  ASSERT_EQ(loop.request(ms::ServoMode::kManualPosition, 0.1745, 0.349), std::nullopt);
  loop.run(2.0);
  ASSERT_EQ(loop.request(ms::ServoMode::kTest, 2.0 * kDeg, 0.0), std::nullopt);
  loop.cut_drive(true);  // the last drive stands until the hardware watchdog ... so keep it short
  int saturated = 0;
  for (int k = 0; k < 3; ++k) saturated += loop.tick().axis[0].saturated;
  loop.cut_drive(false);
  double peak = 0;
  for (int k = 0; k < 200; ++k) {
    loop.tick();
    peak = std::max(peak, loop.angle(0));
  }
  EXPECT_GT(saturated, 0);
  EXPECT_LT(peak - (0.1745 + 2 * kDeg), 0.7 * 2 * kDeg);  // overshoot below 70 % of the step
  EXPECT_NEAR(loop.angle(0), 0.1745 + 2 * kDeg, 0.01 * kDeg);
}

TEST(ServoSafety, AntiWindupFreezesTheIntegratorState) {
  ms::ServoParams p;
  p.position_gain = 186;
  p.rate_feedback_gain = 8;
  ms::AxisLoop loop(p);
  bool sat = false;
  loop.step(0.1, 0.0, 0.0, 0.0, -10, 10, sat);  // 0.1 rad: far beyond what 10 mA answers
  ASSERT_TRUE(sat);
  const double c_state = loop.c().state();
  for (int k = 0; k < 100; ++k) loop.step(0.1, 0.0, 0.0, 0.0, -10, 10, sat);
  EXPECT_DOUBLE_EQ(loop.c().state(), c_state);
  // The moment the error reverses, the drive reverses.
  EXPECT_LT(loop.step(-0.1, 0.0, 0.0, 0.0, -10, 10, sat), 0.0);
}

TEST(ServoSafety, StaleInputHoldsThenBrakes) {
  ClosedLoop loop;
  ASSERT_EQ(loop.request(ms::ServoMode::kManualPosition, 0.1745, 0.349), std::nullopt);
  loop.run(2.0);
  meridian::time::TaiNs frozen = 0;
  auto stale = [&](ms::ServoInput& in) {
    if (frozen == 0) frozen = in.encoder_tai;
    in.encoder_tai = frozen;
  };
  std::vector<ms::ServoOutput> outs;
  for (int k = 0; k < 14; ++k) outs.push_back(loop.tick(0.0, stale));
  // 0.15 s stale: hold (valve centred, brakes still released); beyond 0.5 s: brakes and STANDBY.
  EXPECT_EQ(outs[2].health, ms::Health::kOk);
  EXPECT_EQ(outs[4].health, ms::Health::kHolding);
  EXPECT_EQ(outs[4].axis[0].valve_ma, 0.0);
  EXPECT_TRUE(outs[4].axis[0].brake_release);
  EXPECT_EQ(outs[11].mode, ms::ServoMode::kStandby);
  EXPECT_FALSE(outs[11].axis[0].brake_release);
  EXPECT_EQ(outs[11].health, ms::Health::kBraked);
}

TEST(ServoSafety, NonFiniteInputIsRejectedAndNeverReachesTheDrive) {
  ClosedLoop loop;
  ASSERT_EQ(loop.request(ms::ServoMode::kManualPosition, 0.1745, 0.349), std::nullopt);
  loop.run(2.0);
  for (int k = 0; k < 5; ++k) {
    const auto out = loop.tick(0.0, [](ms::ServoInput& in) { in.axis[1].tach_v = NAN; });
    for (const auto& a : out.axis) EXPECT_TRUE(std::isfinite(a.valve_ma));
    EXPECT_EQ(out.axis[0].valve_ma, 0.0);
    EXPECT_EQ(out.health, ms::Health::kHolding);
  }
  // Fresh, finite inputs again for stale_hold_s: control resumes where the axes are, without a jump.
  auto out = loop.tick();
  EXPECT_EQ(out.health, ms::Health::kHolding);
  for (int k = 0; k < 3; ++k) out = loop.tick();
  EXPECT_EQ(out.health, ms::Health::kOk);
  EXPECT_LT(std::abs(out.axis[0].error_rad), 0.01 * kDeg);
}

TEST(ServoSafety, BadModeRequestsAreRefusedWithTheReason) {
  ClosedLoop loop;
  EXPECT_EQ(loop.request(ms::ServoMode::kManualPosition, NAN, 0.0), ms::Cause::kNonFiniteValue);
  EXPECT_EQ(loop.request(ms::ServoMode::kManualPosition, 90 * kDeg, 0.0), ms::Cause::kOutsideLimits);
  EXPECT_EQ(loop.request(ms::ServoMode::kManualRate, 3 * kDeg, 0.0), ms::Cause::kRateAboveLimit);
  EXPECT_STREQ(ms::cause_text(ms::Cause::kOutsideLimits), "position outside the software limits");
  EXPECT_NE(loop.request(ms::ServoMode::kTest, 0.5 * kDeg, 0.0), std::nullopt);  // not from STANDBY
  EXPECT_NE(loop.request(ms::ServoMode::kFault), std::nullopt);
}

TEST(ServoSafety, LimitSwitchBlocksDriveIntoIt) {
  ClosedLoop loop;
  ASSERT_EQ(loop.request(ms::ServoMode::kManualPosition, 0.1745, 0.349), std::nullopt);
  loop.run(1.0);
  ASSERT_EQ(loop.request(ms::ServoMode::kTest, 1.0 * kDeg, 0.0), std::nullopt);
  for (int k = 0; k < 10; ++k) {
    const auto out = loop.tick(0.0, [](ms::ServoInput& in) { in.axis[0].limit_pos = true; });
    EXPECT_LE(out.axis[0].valve_ma, 0.0);
  }
}

TEST(ServoModes, ChangesAreBumpless) {
  // MANUAL_RATE -> MANUAL_POSITION -> MANUAL_RATE: the command never steps by more than one period's
  // motion at the rate limit.
  ClosedLoop loop;
  ASSERT_EQ(loop.request(ms::ServoMode::kManualRate, 1.0 * kDeg, 0.5 * kDeg), std::nullopt);
  double prev = NAN;
  const double max_step = 5.0 * kDeg * 0.05;
  for (int k = 0; k < 300; ++k) {
    if (k == 100) {
      ASSERT_EQ(loop.request(ms::ServoMode::kManualPosition, 0.3, 0.4), std::nullopt);
    }
    if (k == 200) {
      ASSERT_EQ(loop.request(ms::ServoMode::kManualRate, -1.0 * kDeg, 0.0), std::nullopt);
    }
    const auto out = loop.tick();
    if (!std::isnan(prev)) {
      EXPECT_LE(std::abs(out.axis[0].command_rad - prev), max_step) << k;
    }
    prev = out.axis[0].command_rad;
  }
}

TEST(ServoModes, StowArrivesAndSetsTheBrakes) {
  ClosedLoop loop({}, 0.0, 5 * kDeg, -3 * kDeg);
  ASSERT_EQ(loop.request(ms::ServoMode::kStow), std::nullopt);
  ms::ServoOutput out;
  for (int k = 0; k < 400; ++k) out = loop.tick();
  EXPECT_EQ(out.mode, ms::ServoMode::kStow);
  EXPECT_EQ(out.cause, ms::Cause::kStowed);
  EXPECT_FALSE(out.axis[0].brake_release);
  EXPECT_NEAR(loop.angle(0), 0.0, 0.02 * kDeg);
  EXPECT_NEAR(loop.angle(1), 0.0, 0.02 * kDeg);
}

TEST(ServoModes, ScheduledRequestTakesEffectAtItsTime) {
  ClosedLoop loop;
  const auto at = ClosedLoop::kEpoch + meridian::time::nanoseconds(1.0);
  ASSERT_EQ(loop.core().request(ms::ModeRequest{ms::ServoMode::kManualPosition, {0.1745, 0.349}}, at, 42),
            std::nullopt);
  ms::ServoOutput out;
  int k = 0;
  do {
    out = loop.tick();
    ++k;
  } while (out.mode == ms::ServoMode::kStandby && k < 100);
  EXPECT_EQ(k, 21);  // tick 20 is t = 1.0 s
  ASSERT_EQ(out.outcome_count, 1u);
  EXPECT_EQ(out.outcomes[0].id, 42u);
  EXPECT_EQ(out.outcomes[0].kind, ms::ServoOutput::Outcome::kDone);
}

TEST(ServoModes, ActiveModeIsNotEnteredOnStaleInputs) {
  // A scheduled command that comes due while the encoder is stale is refused (with its id), not entered
  // and dropped a tick later.
  ClosedLoop loop;
  const auto at = ClosedLoop::kEpoch + meridian::time::nanoseconds(1.0);
  ASSERT_EQ(loop.core().request(ms::ModeRequest{ms::ServoMode::kManualPosition, {0.1745, 0.349}}, at, 7),
            std::nullopt);
  ms::ServoOutput out;
  for (int k = 0; k < 25; ++k) {
    out = loop.tick(0.0, [](ms::ServoInput& in) { in.encoder_tai -= meridian::time::nanoseconds(0.3); });
    if (out.outcome_count) break;
  }
  ASSERT_EQ(out.outcome_count, 1u);
  EXPECT_EQ(out.outcomes[0].id, 7u);
  EXPECT_EQ(out.outcomes[0].kind, ms::ServoOutput::Outcome::kRefused);
  EXPECT_EQ(out.mode, ms::ServoMode::kStandby);
  EXPECT_EQ(out.cause, ms::Cause::kEncoderBadNotEntered);
}

namespace {
ms::ModeRequest brake_test(double ma1, double ma2) {
  ms::ModeRequest r;
  r.mode = ms::ServoMode::kTest;
  r.value = {ma1, ma2};
  r.brake_test = true;
  return r;
}
}  // namespace

// The brake hold test: from a braked STANDBY the brakes stay set while the drive rises at its ramp to the
// asked current and holds; the servo then returns to STANDBY by itself. Healthy brakes hold the axes
// still; a weakened one slips, and the drive is cut on the tick that sees it.
TEST(ServoSafety, TheBrakeHoldTestDrivesOnlyAgainstSetBrakesAndEndsBraked) {
  ClosedLoop loop;
  loop.run(1.0);
  const double from[2] = {loop.angle(0), loop.angle(1)};
  const auto& p = loop.params();
  ASSERT_EQ(loop.core().request(brake_test(0.7, -0.5)), std::nullopt);
  const double ramp_s = 0.7 / p.brake_test_ramp_ma_s, length_s = ramp_s + p.brake_test_hold_s;
  double last = 0.0, moved = 0.0;
  int ticks = 0;
  ms::ServoOutput out = loop.tick();
  for (; out.mode == ms::ServoMode::kTest && ticks < 200; ++ticks, out = loop.tick()) {
    for (const auto& a : out.axis) {
      EXPECT_FALSE(a.brake_release);
      EXPECT_TRUE(a.enable);
    }
    EXPECT_GE(out.axis[0].valve_ma, last);  // rising, never beyond the ask or the ramp
    EXPECT_LE(out.axis[0].valve_ma, std::min(0.7, p.brake_test_ramp_ma_s * ticks * p.period_s) + 1e-12);
    EXPECT_LE(out.axis[1].valve_ma, 0.0);
    EXPECT_GE(out.axis[1].valve_ma, -0.5);
    last = out.axis[0].valve_ma;
    for (int i = 0; i < 2; ++i) moved = std::max(moved, std::abs(loop.angle(i) - from[i]));
  }
  EXPECT_DOUBLE_EQ(last, 0.7);
  EXPECT_NEAR(ticks * p.period_s, length_s, 1.5 * p.period_s);
  EXPECT_EQ(out.mode, ms::ServoMode::kStandby);
  EXPECT_EQ(out.cause, ms::Cause::kBrakeTestHeld);
  EXPECT_EQ(out.fault_axis, -1);
  EXPECT_LT(moved, p.brake_test_slip_rad);
  for (const auto& a : out.axis) {
    EXPECT_EQ(a.valve_ma, 0.0);
    EXPECT_FALSE(a.brake_release);
  }

  // A brake at a fifth of its torque slips below the drive asked: cut at once, braked, barely moved.
  loop.run(1.0);
  loop.hw().inject(1, "brake_torque_nm", 0.2, std::nullopt);
  const double at = loop.angle(0);
  ASSERT_EQ(loop.core().request(brake_test(0.7, 0.0)), std::nullopt);
  ticks = 0;
  for (out = loop.tick(); out.mode == ms::ServoMode::kTest && ticks < 200; ++ticks) out = loop.tick();
  EXPECT_EQ(out.cause, ms::Cause::kBrakeTestSlipped);
  EXPECT_EQ(out.fault_axis, 0) << "the status names the axis that slipped";
  EXPECT_EQ(out.health, ms::Health::kBraked);
  EXPECT_LT(ticks * p.period_s, ramp_s);
  EXPECT_EQ(out.axis[0].valve_ma, 0.0);
  EXPECT_FALSE(out.axis[0].brake_release);
  loop.run(2.0);
  EXPECT_LT(std::abs(loop.angle(0) - at), 0.01 * kDeg);
}

TEST(ServoSafety, TheBrakeHoldTestIsRefusedOutsideABrakedStandbyAndEndsOnAStaleEncoder) {
  ClosedLoop loop;
  loop.run(0.5);
  EXPECT_EQ(loop.core().request(brake_test(10.5, 0.0)), ms::Cause::kBrakeTestDriveTooLarge);
  EXPECT_EQ(loop.core().request(brake_test(NAN, 0.0)), ms::Cause::kNonFiniteValue);
  EXPECT_EQ(loop.request(ms::ServoMode::kTest, 0.1 * kDeg, 0.0), ms::Cause::kTestNeedsActiveMode);
  ASSERT_EQ(loop.request(ms::ServoMode::kManualPosition, 0.1745, 0.349), std::nullopt);
  loop.run(1.0);
  EXPECT_EQ(loop.core().request(brake_test(0.5, 0.5)), ms::Cause::kBrakeTestNeedsStandby);
  ASSERT_EQ(loop.request(ms::ServoMode::kStandby), std::nullopt);
  loop.run(1.0);
  ASSERT_EQ(loop.core().request(brake_test(0.5, 0.5)), std::nullopt);
  loop.run(0.3);
  ASSERT_EQ(loop.core().mode(), ms::ServoMode::kTest);
  // The encoder stops: a test that cannot see a slip does not go on driving.
  meridian::time::TaiNs frozen = 0;
  auto stale = [&](ms::ServoInput& in) {
    if (frozen == 0) frozen = in.encoder_tai;
    in.encoder_tai = frozen;
  };
  ms::ServoOutput out;
  int ticks = 0;
  for (out = loop.tick(0.0, stale); out.mode == ms::ServoMode::kTest && ticks < 20; ++ticks)
    out = loop.tick(0.0, stale);
  EXPECT_EQ(out.mode, ms::ServoMode::kStandby);
  EXPECT_EQ(out.cause, ms::Cause::kEncoderStaleBraked);
  EXPECT_LE(ticks * loop.params().period_s, loop.params().stale_hold_s + 0.05);
  for (const auto& a : out.axis) {
    EXPECT_EQ(a.valve_ma, 0.0);
    EXPECT_FALSE(a.brake_release);
  }
}
