// PROGRAM mode: entry on a fresh pointing command only, feed-forward of its rate and acceleration, the
// stale-command rules, and every limit still applied.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <memory>

#include "closed_loop.hpp"
#include "servo_core.hpp"

namespace ms = meridian::servo;
using meridian::testing::ClosedLoop;

namespace {
constexpr double kDeg = M_PI / 180;

/// A pointing command for the tick's time from a trajectory of axis 1 (axis 2 held at y2).
struct Program {
  std::function<double(double)> pos, vel, acc;
  double y2 = 0.349;
  bool stale_after_set = false;
  double stale_after_s = 1e9;
  /// The command is for this long before the tick (seconds, by the time since the start), and says so in
  /// its stamp: a pointing loop ticking apart from the frames.
  std::function<double(double)> offset;
  double t0 = -1;
  void operator()(ms::ServoInput& in) {
    const double t = static_cast<double>(in.now) * 1e-9;
    if (t0 < 0) t0 = t;
    const double s = t - t0;
    const double off = offset ? offset(s) : 0.0;
    in.program.valid = true;
    in.program.tai = s < stale_after_s ? in.now - std::llround(off * 1e9)
                                       : in.now - static_cast<long long>((s - stale_after_s) * 1e9);
    const double ss = std::min(s - off, stale_after_s);
    in.program.position_rad = {pos(ss), y2};
    in.program.velocity_rad_s = {vel(ss), 0.0};
    in.program.accel_rad_s2 = {acc(ss), 0.0};
  }
};

Program sine(double a0, double amp, double w) {
  Program p;
  p.pos = [=](double t) { return a0 + amp * std::sin(w * t); };
  p.vel = [=](double t) { return amp * w * std::cos(w * t); };
  p.acc = [=](double t) { return -amp * w * w * std::sin(w * t); };
  return p;
}

double max_error_over(ClosedLoop& loop, Program& prog, double from_s, double to_s) {
  double m = 0;
  const double start = loop.t();
  while (loop.t() - start < to_s) {
    const auto out = loop.tick(0.0, [&](ms::ServoInput& in) { prog(in); });
    if (loop.t() - start >= from_s) m = std::max(m, std::abs(out.axis[0].error_rad));
  }
  return m;
}
}  // namespace

TEST(ServoProgram, RefusedWithoutAFreshPointingCommand) {
  ClosedLoop loop;
  ASSERT_EQ(loop.request(ms::ServoMode::kProgram), std::nullopt);  // accepted, checked when due
  const auto out = loop.tick();
  EXPECT_EQ(out.mode, ms::ServoMode::kStandby);
  ASSERT_EQ(out.outcome_count, 1u);
  EXPECT_EQ(out.outcomes[0].kind, ms::ServoOutput::Outcome::kRefused);
  EXPECT_EQ(out.cause, ms::Cause::kNoPointingNotEntered);
  // A command without a plan (valid = false) is no better.
  ASSERT_EQ(loop.request(ms::ServoMode::kProgram), std::nullopt);
  const auto out2 = loop.tick(0.0, [](ms::ServoInput& in) {
    in.program.tai = in.now;
    in.program.valid = false;
  });
  EXPECT_EQ(out2.mode, ms::ServoMode::kStandby);
}

TEST(ServoProgram, FeedForwardRemovesTheLagOfASinusoidalTrack) {
  // 10 deg at 0.2 rad/s: peak acceleration 7e-3 rad/s^2, a type II lag of theta''/K_a ~ 1 mrad without
  // feed-forward (K_a ~ 6.6 1/s^2); the command's rate and acceleration fed forward remove most of it.
  auto run = [](bool ff) {
    ClosedLoop loop({}, 0.0, 0.1745, 0.349, [&](meridian::config::Station& s) {
      s.mutable_servo()->set_rate_feed_forward(ff);
      s.mutable_servo()->set_accel_feed_forward(ff);
    });
    Program prog = sine(0.1745, 10 * kDeg, 0.2);
    EXPECT_EQ(loop.request(ms::ServoMode::kProgram), std::nullopt);
    return max_error_over(loop, prog, 20.0, 52.0);
  };
  const double without = run(false), with = run(true);
  EXPECT_GT(without, 0.5e-3);
  EXPECT_LT(without, 2.0e-3);
  EXPECT_LT(with, 0.2 * without);
}

TEST(ServoProgram, ACommandStampedApartFromTheFrameIsCarriedToTheFramesTime) {
  // In real time the pointing service ticks apart from the hardware frames, the offset drifting through
  // a period (here 0 to 50 ms once a second). Each command says when it is for; the servo carries it to
  // the frame's time along its own rate and acceleration, so that its error is that of commands aligned
  // with the frames, not rate x offset (2.4 mrad at 0.048 rad/s and 50 ms, the 1972 reference pass at
  // culmination): a sawtooth a second long on the console's strip chart before.
  auto run = [](bool apart) {
    ClosedLoop loop({}, 0.0, 0.1745, 0.349);
    Program prog = sine(0.1745, 0.3, 0.16);  // peak rate 0.048 rad/s
    if (apart) prog.offset = [](double s) { return 0.05 * std::fmod(s, 1.0); };
    EXPECT_EQ(loop.request(ms::ServoMode::kProgram), std::nullopt);
    return max_error_over(loop, prog, 20.0, 40.0);
  };
  const double aligned = run(false), apart = run(true);
  EXPECT_LT(aligned, 0.2e-3);
  EXPECT_LT(apart, aligned + 0.05e-3) << "aligned " << aligned;
}

TEST(ServoProgram, StaleCommandStopsThenBrakes) {
  ClosedLoop loop;
  Program prog;
  prog.pos = [](double t) { return 0.1745 + 1 * kDeg * t; };
  prog.vel = [](double) { return 1 * kDeg; };
  prog.acc = [](double) { return 0.0; };
  prog.stale_after_s = 5.0;
  ASSERT_EQ(loop.request(ms::ServoMode::kProgram), std::nullopt);
  ms::ServoOutput out;
  double t_stopping = -1, t_braked = -1;
  for (int k = 0; k < 200; ++k) {
    out = loop.tick(0.0, [&](ms::ServoInput& in) { prog(in); });
    const double t = loop.t();
    if (t_stopping < 0 && out.cause == ms::Cause::kPointingStaleStopping) t_stopping = t;
    if (t_braked < 0 && out.mode == ms::ServoMode::kStandby) t_braked = t;
  }
  // Held (stopping on the acceleration limit) once the command is older than stale_hold_s (0.15 s), braked
  // once older than stale_brake_s (0.5 s). (loop.t() after a tick is one period past the tick's stamp.)
  EXPECT_NEAR(t_stopping, 5.0 + 0.15 + 0.05, 0.06);
  EXPECT_NEAR(t_braked, 5.0 + 0.5 + 0.05, 0.06);
  EXPECT_EQ(out.mode, ms::ServoMode::kStandby);
  for (const auto& a : out.axis) EXPECT_FALSE(a.brake_release);
}

// Pointing's commands stop for 3 s (a network partition) and come back: by default the antenna stays
// braked until the operator commands it; with servo.pointing_recovery RESUME it enters PROGRAM again by
// itself, from rest and within its limits, and converges on the track. A command in between (the
// operator's STANDBY), or a return after the window, leaves it braked.
TEST(ServoProgram, AfterAStaleBrakeTheStationFileSaysWhetherProgramResumes) {
  struct Run {
    bool resumed = false;
    double resumed_after_s = -1;  // from the command's return
    double error_after = 1;       // |error| 20 s after the return
    double rate_max = 0;
  };
  auto run = [](bool resume, double within_s, bool operator_standby) {
    ClosedLoop loop({}, 0.0, 0.1745, 0.349, [&](meridian::config::Station& s) {
      if (resume) s.mutable_servo()->set_pointing_recovery(meridian::config::POINTING_RECOVERY_RESUME);
      s.mutable_servo()->set_pointing_resume_within_s(within_s);
    });
    Program prog;
    prog.pos = [](double t) { return 0.1745 + 0.2 * kDeg * t; };
    prog.vel = [](double) { return 0.2 * kDeg; };
    prog.acc = [](double) { return 0.0; };
    EXPECT_EQ(loop.request(ms::ServoMode::kProgram), std::nullopt);
    Run r;
    long long last_fresh = 0;
    double prev = loop.angle(0);
    for (int k = 0; k < 900; ++k) {
      const double t = loop.t();
      const bool cut = t >= 10.0 && t < 13.0;
      if (operator_standby && k == 240) {
        EXPECT_EQ(loop.request(ms::ServoMode::kStandby), std::nullopt);
      }
      const auto out = loop.tick(0.0, [&](ms::ServoInput& in) {
        prog(in);
        if (cut)
          in.program.tai = last_fresh;  // the last command before the cut, ever older
        else
          last_fresh = in.program.tai;
      });
      if (cut && t > 10.6) {
        EXPECT_EQ(out.mode, ms::ServoMode::kStandby) << t;  // braked by stale_brake_s
      }
      if (!r.resumed && t >= 13.0 && out.mode == ms::ServoMode::kProgram) {
        r.resumed = true;
        r.resumed_after_s = t - 13.0;
        EXPECT_EQ(out.cause, ms::Cause::kPointingBackResumed);
      }
      if (t >= 33.0 && t < 33.06) r.error_after = std::abs(out.axis[0].error_rad);
      r.rate_max = std::max(r.rate_max, std::abs(loop.angle(0) - prev) / 0.05);
      prev = loop.angle(0);
    }
    return r;
  };
  const Run wait = run(false, 60, false);
  EXPECT_FALSE(wait.resumed);
  const Run resume = run(true, 60, false);
  EXPECT_TRUE(resume.resumed);
  EXPECT_LT(resume.resumed_after_s, 0.2);
  EXPECT_LT(resume.error_after, 0.2e-3);
  EXPECT_LT(resume.rate_max, 5.5 * kDeg);       // never beyond the axis's rate limit (5 deg/s)
  EXPECT_FALSE(run(true, 60, true).resumed);    // the operator's STANDBY in between: it waits
  EXPECT_FALSE(run(true, 2.0, false).resumed);  // back after the window
}

TEST(ServoProgram, NonFiniteCommandIsNeverFollowed) {
  ClosedLoop loop;
  Program prog = sine(0.1745, 1 * kDeg, 0.2);
  ASSERT_EQ(loop.request(ms::ServoMode::kProgram), std::nullopt);
  for (int k = 0; k < 40; ++k) loop.tick(0.0, [&](ms::ServoInput& in) { prog(in); });
  const double before = loop.angle(0);
  ms::ServoOutput out;
  for (int k = 0; k < 4; ++k) {
    out = loop.tick(0.0, [&](ms::ServoInput& in) {
      prog(in);
      in.program.position_rad[0] = NAN;
    });
    EXPECT_TRUE(std::isfinite(out.axis[0].command_rad));
    EXPECT_TRUE(std::isfinite(out.axis[0].valve_ma));
  }
  EXPECT_EQ(out.cause, ms::Cause::kPointingStaleStopping);
  EXPECT_LT(std::abs(loop.angle(0) - before), 0.5 * kDeg);
}

TEST(ServoProgram, CommandBeyondTheSoftwareLimitIsHeldAtIt) {
  ClosedLoop loop({}, 0.0, 80 * kDeg, 0.0);
  Program prog;
  prog.pos = [](double) { return 90 * kDeg; };
  prog.vel = [](double) { return 0.0; };
  prog.acc = [](double) { return 0.0; };
  prog.y2 = 0.0;
  ASSERT_EQ(loop.request(ms::ServoMode::kProgram), std::nullopt);
  for (int k = 0; k < 300; ++k) {
    const auto out = loop.tick(0.0, [&](ms::ServoInput& in) { prog(in); });
    EXPECT_LE(out.axis[0].command_rad, 85 * kDeg + 1e-12);
  }
  EXPECT_NEAR(loop.angle(0), 85 * kDeg, 0.02 * kDeg);
}

TEST(ServoAutotrack, EnteredOnlyOnAValidTrackError) {
  ClosedLoop loop;
  ASSERT_EQ(loop.request(ms::ServoMode::kAutotrack), std::nullopt);
  EXPECT_EQ(loop.tick().mode, ms::ServoMode::kStandby);
  ASSERT_EQ(loop.request(ms::ServoMode::kAugment), std::nullopt);
  EXPECT_EQ(loop.tick().mode, ms::ServoMode::kStandby);
}

TEST(ServoAutotrack, ClosesOnTheTrackErrorCoastsAFadeThenFallsBackToPredicts) {
  // The receiver sees the target 1 mrad off on axis 1: the loop pulls the antenna onto it. A fade shorter
  // than coast_s (0.25 s) is coasted; a longer one with predicts present goes to PROGRAM, announced.
  ClosedLoop loop;
  const double target = 0.1745 + 1e-3;
  Program prog;
  prog.pos = [&](double) { return target; };
  prog.vel = [](double) { return 0.0; };
  prog.acc = [](double) { return 0.0; };
  double fade_from = 1e9, fade_to = 1e9;
  auto inputs = [&](ms::ServoInput& in) {
    prog(in);
    const double s = loop.t();
    in.track.tai = in.now;
    in.track.valid = !(s >= fade_from && s < fade_to);
    in.track.error_rad = {target - in.axis[0].angle_rad, 0.349 - in.axis[1].angle_rad};
  };
  ASSERT_EQ(loop.request(ms::ServoMode::kProgram), std::nullopt);
  for (int k = 0; k < 40; ++k) loop.tick(0.0, inputs);
  ASSERT_EQ(loop.request(ms::ServoMode::kAutotrack), std::nullopt);
  ms::ServoOutput out;
  for (int k = 0; k < 200; ++k) out = loop.tick(0.0, inputs);
  EXPECT_EQ(out.mode, ms::ServoMode::kAutotrack);
  EXPECT_NEAR(loop.angle(0), target, 0.02e-3);
  // A 0.15 s fade: coasted.
  fade_from = loop.t();
  fade_to = fade_from + 0.15;
  bool coasted = false;
  for (int k = 0; k < 20; ++k) {
    out = loop.tick(0.0, inputs);
    coasted = coasted || out.cause == ms::Cause::kTrackCoasting;
    EXPECT_EQ(out.mode, ms::ServoMode::kAutotrack);
  }
  EXPECT_TRUE(coasted);
  // A 1 s fade: PROGRAM on the predicts, and the antenna stays put.
  fade_from = loop.t();
  fade_to = fade_from + 1.0;
  for (int k = 0; k < 19; ++k) out = loop.tick(0.0, inputs);
  EXPECT_EQ(out.mode, ms::ServoMode::kProgram);
  EXPECT_EQ(out.cause, ms::Cause::kSignalLostProgram);
  EXPECT_NEAR(loop.angle(0), target, 0.05e-3);
  // The signal back: PROGRAM stays (autotrack.resume_within_s is 0 by default), on the predicts.
  for (int k = 0; k < 40; ++k) out = loop.tick(0.0, inputs);
  EXPECT_EQ(out.mode, ms::ServoMode::kProgram);
  EXPECT_EQ(out.cause, ms::Cause::kSignalLostProgram);
  EXPECT_NEAR(loop.angle(0), target, 0.05e-3);
}

TEST(ServoAutotrack, TheRateIsHandedOverEnteringAndLeavingAutotrackSoTheAntennaStaysOnTheTarget) {
  // A target crossing axis 1 at 10 mrad/s, the predicts and the receiver's error both exact. PROGRAM feeds
  // the rate forward; AUTOTRACK feeds nothing forward, its loop's integrator carries the rate. Entering
  // AUTOTRACK the integrator takes over the rate that was fed forward, and falling back to the predicts it
  // gives it back, so neither switch lets the antenna fall behind or run ahead of the target.
  ClosedLoop loop;
  const double rate = 10e-3;
  Program prog;
  prog.pos = [&](double t) { return 0.1745 + rate * t; };
  prog.vel = [&](double) { return rate; };
  prog.acc = [](double) { return 0.0; };
  bool signal = true;
  double worst = 0.0;
  auto inputs = [&](ms::ServoInput& in) {
    prog(in);
    in.track.tai = in.now;
    in.track.valid = signal;
    for (std::size_t i = 0; i < 2; ++i)
      in.track.error_rad[i] = in.program.position_rad[i] - in.axis[i].angle_rad;
    worst = std::max(worst, std::abs(in.track.error_rad[0]));
  };
  ASSERT_EQ(loop.request(ms::ServoMode::kProgram), std::nullopt);
  for (int k = 0; k < 200; ++k) loop.tick(0.0, inputs);
  worst = 0.0;
  for (int k = 0; k < 20; ++k) loop.tick(0.0, inputs);
  const double in_program = worst;
  ASSERT_EQ(loop.request(ms::ServoMode::kAutotrack), std::nullopt);
  worst = 0.0;
  ms::ServoOutput out;
  for (int k = 0; k < 100; ++k) out = loop.tick(0.0, inputs);
  EXPECT_EQ(out.mode, ms::ServoMode::kAutotrack);
  const double entering = worst;
  signal = false;
  worst = 0.0;
  for (int k = 0; k < 60; ++k) out = loop.tick(0.0, inputs);
  EXPECT_EQ(out.mode, ms::ServoMode::kProgram);
  EXPECT_EQ(out.cause, ms::Cause::kSignalLostProgram);
  const double leaving = worst;
  std::printf("worst |target - encoder|: PROGRAM %.4f mrad, entering AUTOTRACK %.4f, leaving %.4f\n",
              in_program * 1e3, entering * 1e3, leaving * 1e3);
  EXPECT_LT(entering, 0.05e-3);
  EXPECT_LT(leaving, 0.05e-3);
}

// AUTOTRACK fallen to PROGRAM for a loss of signal (a fade, the autotrack process frozen or restarted)
// enters AUTOTRACK again by itself on three valid track errors in a row within autotrack.resume_within_s,
// bumplessly, unless the operator commanded something meanwhile. After the window, on fewer valid frames,
// or with 0, it stays in PROGRAM.
TEST(ServoAutotrack, TheSignalBackWithinTheWindowResumesAutotrackOnlyThen) {
  struct Result {
    ms::ServoOutput back;   // the tick the signal has been valid for three frames
    ms::ServoOutput later;  // 5 s later
    double step_max;        // the largest command step between ticks after the signal came back
    bool resumed_in_fade;   // AUTOTRACK again after the fall, before the fade ended
  };
  auto run = [](double within_s, double fade_s, bool operator_program, int flicker_frames = 0) {
    ClosedLoop loop({}, 0.0, 0.1745, 0.349, [&](meridian::config::Station& s) {
      s.mutable_autotrack()->set_resume_within_s(within_s);
    });
    // The target drifts at 0.1 mrad/s on axis 1; the predicts lead it by 0.5 mrad (what AUTOTRACK takes out).
    const double rate = 1e-4;
    Program prog;
    prog.pos = [&](double t) { return 0.1745 + 0.5e-3 + rate * t; };
    prog.vel = [&](double) { return rate; };
    prog.acc = [](double) { return 0.0; };
    bool signal = true;
    auto inputs = [&](ms::ServoInput& in) {
      prog(in);
      in.track.tai = in.now;
      in.track.valid = signal;
      in.track.error_rad = {0.1745 + rate * loop.t() - in.axis[0].angle_rad, 0.349 - in.axis[1].angle_rad};
    };
    EXPECT_EQ(loop.request(ms::ServoMode::kProgram), std::nullopt);
    for (int k = 0; k < 40; ++k) loop.tick(0.0, inputs);
    EXPECT_EQ(loop.request(ms::ServoMode::kAutotrack), std::nullopt);
    ms::ServoOutput out;
    for (int k = 0; k < 200; ++k) out = loop.tick(0.0, inputs);
    EXPECT_EQ(out.mode, ms::ServoMode::kAutotrack);
    signal = false;
    bool fell = false, resumed_in_fade = false;
    for (int k = 0; k < static_cast<int>(std::lround(fade_s / 0.05)); ++k) {
      out = loop.tick(0.0, inputs);
      resumed_in_fade = resumed_in_fade || (fell && out.mode == ms::ServoMode::kAutotrack);
      fell = fell || (out.mode == ms::ServoMode::kProgram && out.cause == ms::Cause::kSignalLostProgram);
      // A flicker of valid frames in the fade: fewer than three in a row resume nothing.
      signal = flicker_frames > 0 && k % 10 < flicker_frames;
    }
    EXPECT_TRUE(fell);
    signal = false;
    out = loop.tick(0.0, inputs);
    if (operator_program) {
      EXPECT_EQ(loop.request(ms::ServoMode::kProgram), std::nullopt);
    }
    signal = true;
    Result r{};
    r.resumed_in_fade = resumed_in_fade;
    double prev = out.axis[0].command_rad;
    for (int k = 0; k < 3; ++k) {
      r.back = loop.tick(0.0, inputs);
      r.step_max = std::max(r.step_max, std::abs(r.back.axis[0].command_rad - prev));
      prev = r.back.axis[0].command_rad;
    }
    for (int k = 0; k < 100; ++k) {
      r.later = loop.tick(0.0, inputs);
      r.step_max = std::max(r.step_max, std::abs(r.later.axis[0].command_rad - prev));
      prev = r.later.axis[0].command_rad;
    }
    // On the target in AUTOTRACK, on the predicts (0.5 mrad off it) in PROGRAM.
    const double off = loop.angle(0) - (0.1745 + rate * loop.t());
    EXPECT_NEAR(off, r.later.mode == ms::ServoMode::kAutotrack ? 0.0 : 0.5e-3, 0.1e-3)
        << ms::mode_name(r.later.mode);
    return r;
  };
  // A 1 s fade: AUTOTRACK again on the third valid frame. The command moves from the predicts onto the
  // receiver's target by no more than the track error (0.5 mrad), as an operator's AUTOTRACK does.
  const Result back = run(30.0, 1.0, false);
  EXPECT_EQ(back.back.mode, ms::ServoMode::kAutotrack);
  EXPECT_EQ(back.back.cause, ms::Cause::kAutotrackResumed);
  EXPECT_EQ(back.later.mode, ms::ServoMode::kAutotrack);
  EXPECT_LE(back.step_max, 0.5e-3 + 0.02e-3);
  // Two valid frames in every ten through a 3 s fade: not three in a row, so PROGRAM until the signal
  // stays; then AUTOTRACK.
  const Result flicker = run(30.0, 3.0, false, 2);
  EXPECT_FALSE(flicker.resumed_in_fade);
  EXPECT_EQ(flicker.back.cause, ms::Cause::kAutotrackResumed);
  EXPECT_FALSE(back.resumed_in_fade);
  // A fade longer than the window: PROGRAM stays.
  const Result late = run(2.0, 3.0, false);
  EXPECT_EQ(late.back.mode, ms::ServoMode::kProgram);
  EXPECT_EQ(late.later.mode, ms::ServoMode::kProgram);
  // The operator's PROGRAM in the fade is what stands.
  const Result commanded = run(30.0, 1.0, true);
  EXPECT_EQ(commanded.back.mode, ms::ServoMode::kProgram);
  EXPECT_EQ(commanded.later.mode, ms::ServoMode::kProgram);
  // 0: never by itself.
  const Result never = run(0.0, 1.0, false);
  EXPECT_EQ(never.later.mode, ms::ServoMode::kProgram);
  EXPECT_EQ(never.later.cause, ms::Cause::kSignalLostProgram);
}

TEST(ServoAutotrack, LossOfSignalWithoutPredictsHoldsThePosition) {
  ClosedLoop loop({}, 0.0, 0.1745, 0.349,
                  [](meridian::config::Station& s) { s.mutable_autotrack()->set_resume_within_s(30); });
  bool signal = true;
  auto inputs = [&](ms::ServoInput& in) {
    in.track.tai = in.now;
    in.track.valid = signal;
    in.track.error_rad = {0.0, 0.0};
  };
  ASSERT_EQ(loop.request(ms::ServoMode::kManualPosition, 0.1745, 0.349), std::nullopt);
  for (int k = 0; k < 40; ++k) loop.tick(0.0, inputs);
  ASSERT_EQ(loop.request(ms::ServoMode::kAutotrack), std::nullopt);
  for (int k = 0; k < 40; ++k) loop.tick(0.0, inputs);
  const double at = loop.angle(0);
  signal = false;
  ms::ServoOutput out;
  for (int k = 0; k < 100; ++k) out = loop.tick(0.0, inputs);
  EXPECT_EQ(out.mode, ms::ServoMode::kManualPosition);
  EXPECT_EQ(out.cause, ms::Cause::kSignalLostHolding);
  EXPECT_NEAR(loop.angle(0), at, 0.05e-3);
  // The signal back within autotrack.resume_within_s (set to 30 s here): AUTOTRACK again from the hold.
  signal = true;
  for (int k = 0; k < 3; ++k) out = loop.tick(0.0, inputs);
  EXPECT_EQ(out.mode, ms::ServoMode::kAutotrack);
  EXPECT_EQ(out.cause, ms::Cause::kAutotrackResumed);
}

namespace {

/// AUGMENT's inputs: a pointing command standing at 0.1745 rad and a correction of (0.5, -0.2) mrad, stamped
/// now while `fresh`, else a second old.
std::function<void(ms::ServoInput&)> augment_inputs(const bool& fresh) {
  auto prog = std::make_shared<Program>();
  prog->pos = [](double) { return 0.1745; };
  prog->vel = [](double) { return 0.0; };
  prog->acc = [](double) { return 0.0; };
  return [prog, &fresh](ms::ServoInput& in) {
    (*prog)(in);
    in.correction.tai = fresh ? in.now : in.now - 1'000'000'000LL;
    in.correction.valid = true;
    in.correction.correction_rad = {0.5e-3, -0.2e-3};
  };
}

}  // namespace

TEST(ServoAugment, AddsTheCorrectionAndDropsToProgramWhenItGoesStale) {
  ClosedLoop loop;
  bool fresh = true;
  const auto inputs = augment_inputs(fresh);
  ASSERT_EQ(loop.request(ms::ServoMode::kAugment), std::nullopt);
  ms::ServoOutput out;
  for (int k = 0; k < 200; ++k) out = loop.tick(0.0, inputs);
  EXPECT_EQ(out.mode, ms::ServoMode::kAugment);
  EXPECT_NEAR(out.axis[0].command_rad, 0.1745 + 0.5e-3, 1e-9);
  EXPECT_NEAR(loop.angle(0), 0.1745 + 0.5e-3, 0.02e-3);
  fresh = false;
  out = loop.tick(0.0, inputs);
  EXPECT_EQ(out.mode, ms::ServoMode::kProgram);
  EXPECT_EQ(out.cause, ms::Cause::kCorrectionStaleProgram);
  // Bumpless: the command walks back within the rate and acceleration limits.
  double prev = out.axis[0].command_rad;
  for (int k = 0; k < 40; ++k) {
    out = loop.tick(0.0, inputs);
    EXPECT_LE(std::abs(out.axis[0].command_rad - prev), 5 * kDeg * 0.05 + 1e-12);
    prev = out.axis[0].command_rad;
  }
  EXPECT_NEAR(out.axis[0].command_rad, 0.1745, 1e-9);
}

// A stalled augment correction (its process frozen, restarted or cut off for a moment) drops AUGMENT to
// PROGRAM; fresh corrections within servo.augment_resume_within_s (5 s) bring AUGMENT back by itself,
// bumplessly, unless the operator commanded something meanwhile. After the window, or with 0, it stays in
// PROGRAM.
TEST(ServoAugment, AStalledCorrectionResumesAugmentWithinTheWindowOnly) {
  auto run = [](double within_s, double stall_s, bool operator_program) {
    ClosedLoop loop({}, 0.0, 0.1745, 0.349, [&](meridian::config::Station& s) {
      s.mutable_servo()->set_augment_resume_within_s(within_s);
    });
    bool fresh = true;
    const auto inputs = augment_inputs(fresh);
    EXPECT_EQ(loop.request(ms::ServoMode::kAugment), std::nullopt);
    ms::ServoOutput out;
    for (int k = 0; k < 200; ++k) out = loop.tick(0.0, inputs);
    EXPECT_EQ(out.mode, ms::ServoMode::kAugment);
    fresh = false;
    bool fell = false;
    for (int k = 0; k < static_cast<int>(std::lround(stall_s / 0.05)); ++k) {
      out = loop.tick(0.0, inputs);
      fell = fell || (out.mode == ms::ServoMode::kProgram && out.cause == ms::Cause::kCorrectionStaleProgram);
    }
    EXPECT_TRUE(fell);
    if (operator_program) {
      EXPECT_EQ(loop.request(ms::ServoMode::kProgram), std::nullopt);
    }
    fresh = true;
    out = loop.tick(0.0, inputs);
    const ms::ServoOutput first = out;
    double prev = out.axis[0].command_rad, step_max = 0;
    for (int k = 0; k < 100; ++k) {
      out = loop.tick(0.0, inputs);
      step_max = std::max(step_max, std::abs(out.axis[0].command_rad - prev));
      prev = out.axis[0].command_rad;
    }
    EXPECT_LE(step_max, 5 * kDeg * 0.05 + 1e-12) << "within the rate limit either way";
    return std::pair{first, out};
  };
  // A 0.5 s stall: AUGMENT again on the first fresh correction, and on the corrected track.
  auto [back, later] = run(5.0, 0.5, false);
  EXPECT_EQ(back.mode, ms::ServoMode::kAugment);
  EXPECT_EQ(back.cause, ms::Cause::kAugmentResumed);
  EXPECT_EQ(later.mode, ms::ServoMode::kAugment);
  EXPECT_NEAR(later.axis[0].command_rad, 0.1745 + 0.5e-3, 1e-9);
  // Longer than the window: PROGRAM stays.
  auto [late, late_after] = run(5.0, 6.0, false);
  EXPECT_EQ(late.mode, ms::ServoMode::kProgram);
  EXPECT_EQ(late_after.mode, ms::ServoMode::kProgram);
  EXPECT_NEAR(late_after.axis[0].command_rad, 0.1745, 1e-9);
  // The operator's PROGRAM in between is what stands.
  auto [commanded, commanded_after] = run(5.0, 0.5, true);
  EXPECT_EQ(commanded.mode, ms::ServoMode::kProgram);
  EXPECT_EQ(commanded_after.mode, ms::ServoMode::kProgram);
  // 0: never by itself.
  auto [never, never_after] = run(0.0, 0.5, false);
  EXPECT_EQ(never.mode, ms::ServoMode::kProgram);
  EXPECT_EQ(never_after.mode, ms::ServoMode::kProgram);
  EXPECT_EQ(never_after.cause, ms::Cause::kCorrectionStaleProgram);
}
