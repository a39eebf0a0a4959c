// The servo's distrust of its inputs, closed around the simulated hardware for seconds: a frozen or
// implausible encoder, a stalled axis, a tripped watchdog or an open interlock end in FAULT with the
// brakes set, and only an acknowledged reset with the cause gone leaves it.
#include <gtest/gtest.h>

#include <cmath>

#include "closed_loop.hpp"
#include "servo_core.hpp"

namespace ms = meridian::servo;
using meridian::testing::ClosedLoop;

namespace {
constexpr double kDeg = M_PI / 180;

struct Record {
  int ticks = 0;
  int first_fault = -1;        // tick of the first FAULT
  int driven_after_fault = 0;  // ticks after it with a released brake or a drive
  double max_drive_ma = 0.0;   // |valve| while the encoder was bad
  ms::Cause cause = ms::Cause::kStartup;
  int fault_axis = -2;
  ms::ServoMode mode = ms::ServoMode::kStandby;
};

/// Runs `seconds` with `corrupt` spoiling the input, recording when FAULT came and what moved after.
Record run_corrupted(ClosedLoop& loop, double seconds, const std::function<void(ms::ServoInput&)>& corrupt) {
  Record r;
  const int n = static_cast<int>(std::lround(seconds / loop.params().period_s));
  for (int k = 0; k < n; ++k) {
    const auto out = loop.tick(0.0, corrupt);
    if (getenv("SERVO_TRACE"))
      printf("%d mode %d cause %s u %.2f %.2f enc %.4f tach %.3f\n", k, static_cast<int>(out.mode),
             ms::cause_text(out.cause), out.axis[0].valve_ma, out.axis[1].valve_ma,
             loop.last_input().axis[0].angle_rad, loop.last_input().axis[0].tach_v / 100);
    for (const auto& a : out.axis) r.max_drive_ma = std::max(r.max_drive_ma, std::abs(a.valve_ma));
    if (out.mode == ms::ServoMode::kFault && r.first_fault < 0) {
      r.first_fault = k;
      r.cause = out.cause;
      r.fault_axis = out.fault_axis;
    }
    if (r.first_fault >= 0 && k > r.first_fault) {
      for (const auto& a : out.axis) {
        if (a.brake_release || a.enable || a.valve_ma != 0.0) ++r.driven_after_fault;
      }
    }
    r.mode = out.mode;
    ++r.ticks;
  }
  return r;
}

ClosedLoop moving_loop(double to_deg = 60.0) {
  ClosedLoop loop;
  EXPECT_EQ(loop.request(ms::ServoMode::kManualPosition, to_deg * kDeg, 20 * kDeg), std::nullopt);
  loop.run(0.5);  // slewing, drive well into saturation
  return loop;
}
}  // namespace

TEST(ServoFault, FrozenEncoderWhileDrivingEndsInFaultWithTheBrakesSet) {
  ClosedLoop loop = moving_loop();
  double frozen = NAN;
  const Record r = run_corrupted(loop, 6.0, [&](ms::ServoInput& in) {
    if (std::isnan(frozen)) frozen = in.axis[0].angle_rad;
    in.axis[0].angle_rad = frozen;  // the tach still shows the motion
  });
  ASSERT_GE(r.first_fault, 0) << "no FAULT in 6 s with a frozen encoder";
  EXPECT_LE(r.first_fault * loop.params().period_s, 1.5);
  EXPECT_TRUE(r.cause == ms::Cause::kEncoderFault || r.cause == ms::Cause::kDriveStall)
      << ms::cause_text(r.cause);
  EXPECT_EQ(r.fault_axis, 0);
  EXPECT_EQ(r.driven_after_fault, 0);
  EXPECT_EQ(r.mode, ms::ServoMode::kFault);  // latched, 4.5 s later
  EXPECT_LT(std::abs(loop.rate(0)), 1e-3);   // the axis has stopped on its brakes
}

TEST(ServoFault, StalledAxisUnderFullDriveIsAFault) {
  // Encoder and tach agree that nothing moves (a seized axis): only the stall rule can see it.
  ClosedLoop loop = moving_loop();
  double frozen = NAN;
  const Record r = run_corrupted(loop, 5.0, [&](ms::ServoInput& in) {
    if (std::isnan(frozen)) frozen = in.axis[0].angle_rad;
    in.axis[0].angle_rad = frozen;
    in.axis[0].tach_v = 0.0;
  });
  ASSERT_GE(r.first_fault, 0);
  EXPECT_EQ(r.cause, ms::Cause::kDriveStall) << ms::cause_text(r.cause);
  const double t = r.first_fault * loop.params().period_s;
  EXPECT_GE(t, loop.params().stall_time_s - loop.params().period_s);
  EXPECT_LE(t, 2.0 * loop.params().stall_time_s + 0.5);
  EXPECT_EQ(r.driven_after_fault, 0);
}

TEST(ServoFault, EncoderBeyondTheEndStopsIsNeverDriven) {
  for (const double bad : {3.0, 1e308, -2.0}) {
    ClosedLoop loop = moving_loop();
    const Record r = run_corrupted(loop, 3.0, [&](ms::ServoInput& in) { in.axis[0].angle_rad = bad; });
    ASSERT_GE(r.first_fault, 0) << bad;
    EXPECT_EQ(r.cause, ms::Cause::kEncoderFault) << bad;
    // Valves centred from the first implausible sample, FAULT once stale_brake_s has passed.
    EXPECT_LE(r.first_fault * loop.params().period_s, loop.params().stale_brake_s + 0.1) << bad;
    EXPECT_EQ(r.driven_after_fault, 0) << bad;
  }
}

TEST(ServoFault, AJumpNoDriveCanMakeIsImplausible) {
  ClosedLoop loop = moving_loop();
  // 10 degrees in one frame, inside the range (the axis can move 0.25 deg per frame at its max rate).
  const Record r = run_corrupted(loop, 2.0, [&](ms::ServoInput& in) { in.axis[1].angle_rad += 10 * kDeg; });
  ASSERT_GE(r.first_fault, 0);
  EXPECT_EQ(r.cause, ms::Cause::kEncoderFault);
  EXPECT_EQ(r.fault_axis, 1);
  EXPECT_LT(r.max_drive_ma, 10.5);
}

TEST(ServoFault, FreshButInvalidEncoderBrakesBothAxesAndStaysBraked) {
  // The gateway's answer for a non-finite axis: fresh samples with the axis unavailable.
  for (int bad_axis : {0, 1}) {
    ClosedLoop loop = moving_loop();
    int braked_at = -1;
    int released_after = 0;
    for (int k = 0; k < 100; ++k) {  // 5 s
      const auto out = loop.tick(0.0, [&](ms::ServoInput& in) {
        in.axis[static_cast<std::size_t>(bad_axis)].available = false;
        in.axis[static_cast<std::size_t>(bad_axis)].angle_rad = NAN;
      });
      const bool both_braked = !out.axis[0].brake_release && !out.axis[1].brake_release;
      if (both_braked && braked_at < 0) {
        braked_at = k;
        EXPECT_EQ(out.cause, ms::Cause::kEncoderInvalidBraked);
        EXPECT_EQ(out.mode, ms::ServoMode::kStandby);
      }
      if (braked_at >= 0 && !both_braked) ++released_after;
      for (const auto& a : out.axis) {
        EXPECT_TRUE(std::isfinite(a.valve_ma));
        if (k > 0) {
          EXPECT_EQ(a.valve_ma, 0.0);  // held with the valves centred, then braked
        }
      }
    }
    ASSERT_GE(braked_at, 0) << "axis " << bad_axis + 1;
    EXPECT_LE(braked_at * loop.params().period_s, loop.params().stale_brake_s + 0.1);
    EXPECT_EQ(released_after, 0);
  }
}

TEST(ServoFault, WatchdogThatStaysTrippedWhileDrivingIsAFault) {
  ClosedLoop loop = moving_loop();
  loop.cut_drive(true);  // the drives no longer reach the hardware: its watchdog trips after 200 ms
  const Record r = run_corrupted(loop, 2.0, {});
  ASSERT_GE(r.first_fault, 0);
  EXPECT_EQ(r.cause, ms::Cause::kWatchdogFault);
}

TEST(ServoFault, OpenInterlockIsAFaultAtOnceInAnyMode) {
  ClosedLoop loop;
  const auto out = loop.tick(0.0, [](ms::ServoInput& in) { in.interlock_open = true; });
  EXPECT_EQ(out.mode, ms::ServoMode::kFault);
  EXPECT_EQ(out.cause, ms::Cause::kInterlockFault);
  EXPECT_EQ(out.health, ms::Health::kBraked);
}

TEST(ServoFault, ResetOnlyWhenTheCauseIsGone) {
  ClosedLoop loop = moving_loop();
  bool spoil = true;
  const auto corrupt = [&](ms::ServoInput& in) {
    if (spoil) in.axis[0].angle_rad = 3.0;
  };
  run_corrupted(loop, 1.5, corrupt);
  ASSERT_EQ(loop.core().mode(), ms::ServoMode::kFault);
  // Commands are refused in FAULT; a reset while the encoder is still implausible is refused when due.
  EXPECT_EQ(loop.request(ms::ServoMode::kStandby), ms::Cause::kInFault);
  EXPECT_EQ(loop.request(ms::ServoMode::kManualPosition, 0.1, 0.1), ms::Cause::kInFault);
  ASSERT_EQ(loop.core().reset_fault(5), std::nullopt);
  auto out = loop.tick(0.0, corrupt);
  ASSERT_EQ(out.outcome_count, 1u);
  EXPECT_EQ(out.outcomes[0].kind, ms::ServoOutput::Outcome::kRefused);
  EXPECT_EQ(out.outcomes[0].cause, ms::Cause::kFaultCausePresent);
  EXPECT_EQ(out.mode, ms::ServoMode::kFault);
  // The encoder good again for a while: the reset takes the servo to a braked STANDBY.
  spoil = false;
  loop.run(0.5);
  ASSERT_EQ(loop.core().reset_fault(6), std::nullopt);
  out = loop.tick();
  ASSERT_EQ(out.outcome_count, 1u);
  EXPECT_EQ(out.outcomes[0].kind, ms::ServoOutput::Outcome::kDone);
  EXPECT_EQ(out.mode, ms::ServoMode::kStandby);
  EXPECT_FALSE(out.axis[0].brake_release);
  EXPECT_EQ(loop.core().reset_fault(7), ms::Cause::kNotInFault);
  EXPECT_EQ(loop.request(ms::ServoMode::kManualPosition, 0.1, 0.1), std::nullopt);
  loop.run(3.0);
  EXPECT_NEAR(loop.angle(0), 0.1, 0.2 * kDeg);
}

TEST(ServoFault, EveryCommandOfATickIsAnsweredAndOnlyTheLastIsInEffect) {
  ClosedLoop loop;
  loop.run(0.2);
  for (std::uint64_t id = 1; id <= 7; ++id)
    ASSERT_EQ(loop.core().request(ms::ModeRequest{ms::ServoMode::kManualPosition, {0.01 * id, 0.2}}, 0, id),
              std::nullopt);
  const auto out = loop.tick();
  ASSERT_EQ(out.outcome_count, 7u);
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(out.outcomes[i].id, i + 1);
    EXPECT_EQ(out.outcomes[i].kind, ms::ServoOutput::Outcome::kSuperseded);
  }
  EXPECT_EQ(out.outcomes[6].id, 7u);
  EXPECT_EQ(out.outcomes[6].kind, ms::ServoOutput::Outcome::kDone);
  loop.run(3.0);
  EXPECT_NEAR(loop.angle(0), 0.07, 0.2 * kDeg);
}

TEST(ServoFault, NormalSlewsAndReversalsRaiseNothing) {
  // Full-rate slews and reversals saturate the drive for a while: with the axis moving as driven, no
  // stall and no implausible encoder.
  ClosedLoop loop(std::string(), 0.0, 0.0, 0.0);
  for (const double to : {80.0, -80.0, 40.0, -10.0}) {
    ASSERT_EQ(loop.request(ms::ServoMode::kManualPosition, to * kDeg, -to * kDeg), std::nullopt);
    for (int k = 0; k < 20 * 40; ++k) {
      const auto out = loop.tick();
      ASSERT_NE(out.mode, ms::ServoMode::kFault) << ms::cause_text(out.cause) << " at " << loop.t() << " s";
      ASSERT_EQ(out.health, ms::Health::kOk) << ms::cause_text(out.cause) << " at " << loop.t() << " s";
    }
    EXPECT_NEAR(loop.angle(0), to * kDeg, 0.05 * kDeg);
  }
}

namespace {
TEST(ServoFault, AnEncoderThatJumpsWhileBrakedIsAFaultTheOperatorCanReset) {
  // The hardware restarts with the axis reported elsewhere (a simulator started again at its stow) while
  // the servo is braked in STANDBY: implausible, so FAULT, and a reset once the samples are plausible.
  ClosedLoop loop;
  loop.run(0.5);
  ASSERT_EQ(loop.core().mode(), ms::ServoMode::kStandby);
  const auto jumped = [](ms::ServoInput& in) { in.axis[0].angle_rad += 0.5; };
  const Record r = run_corrupted(loop, 1.0, jumped);
  EXPECT_EQ(r.mode, ms::ServoMode::kFault);
  EXPECT_EQ(r.cause, ms::Cause::kEncoderFault);
  EXPECT_EQ(r.fault_axis, 0);
  EXPECT_EQ(r.driven_after_fault, 0);
  EXPECT_EQ(loop.request(ms::ServoMode::kManualPosition, 0.1, 0.1), ms::Cause::kInFault);
  // 0.5 rad is plausible only after 0.5 / (encoder_step_margin x max rate) s from the last good sample:
  // a reset before is refused, one after is done, and the servo drives again from the new reading.
  const double plausible_after_s =
      0.5 / (loop.params().encoder_step_margin * loop.params().limits[0].max_rate_rad_s);
  run_corrupted(loop, plausible_after_s + 0.5 - 1.5, jumped);
  ASSERT_EQ(loop.core().reset_fault(1), std::nullopt);
  auto out = loop.tick(0.0, jumped);
  ASSERT_EQ(out.outcome_count, 1u);
  EXPECT_EQ(out.outcomes[0].cause, ms::Cause::kFaultCausePresent);
  run_corrupted(loop, 1.0 + loop.params().stale_hold_s, jumped);
  ASSERT_EQ(loop.core().reset_fault(2), std::nullopt);
  out = loop.tick(0.0, jumped);
  ASSERT_EQ(out.outcome_count, 1u);
  EXPECT_EQ(out.outcomes[0].kind, ms::ServoOutput::Outcome::kDone);
  EXPECT_EQ(out.mode, ms::ServoMode::kStandby);
  EXPECT_EQ(loop.request(ms::ServoMode::kManualPosition, 0.6, 0.1), std::nullopt);
  const Record after = run_corrupted(loop, 3.0, jumped);
  EXPECT_EQ(after.mode, ms::ServoMode::kManualPosition);
  EXPECT_NEAR(loop.angle(0) + 0.5, 0.6, 0.5 * kDeg);  // the encoder reads 0.5 rad over the truth
}
}  // namespace
