// Servo core: modes, safety and the digital compensation.
#include "servo_core.hpp"

#include <strings.h>
#include <algorithm>
#include <cctype>
#include <cmath>

#include "config/station.hpp"

namespace meridian::servo {

namespace {
struct ModeName {
  ServoMode mode;
  const char* name;
};
constexpr ModeName kModeNames[] = {
    {ServoMode::kStandby, "STANDBY"},
    {ServoMode::kManualRate, "MANUAL_RATE"},
    {ServoMode::kManualPosition, "MANUAL_POSITION"},
    {ServoMode::kProgram, "PROGRAM"},
    {ServoMode::kAutotrack, "AUTOTRACK"},
    {ServoMode::kAugment, "AUGMENT"},
    {ServoMode::kStow, "STOW"},
    {ServoMode::kTest, "TEST"},
    {ServoMode::kFault, "FAULT"},
};
constexpr double kMaxTestStepRad = 2.0 * 0.017453292519943295;
constexpr int kTrackBackFrames = 3;  // AUTOTRACK resumes on this many valid track errors in a row

bool active(ServoMode m) { return m != ServoMode::kStandby && m != ServoMode::kFault; }
double sgn(double v) { return (v > 0) - (v < 0); }
}  // namespace

const char* mode_name(ServoMode mode) {
  for (const auto& m : kModeNames) {
    if (m.mode == mode) return m.name;
  }
  return "UNKNOWN";
}

const char* cause_text(Cause cause) {
  switch (cause) {
    case Cause::kStartup:
      return "start-up";
    case Cause::kCommanded:
      return "commanded";
    case Cause::kStowed:
      return "stowed";
    case Cause::kNonFiniteValue:
      return "non-finite value in the mode command";
    case Cause::kOutsideLimits:
      return "position outside the software limits";
    case Cause::kRateAboveLimit:
      return "rate above the manual rate limit";
    case Cause::kTestStepTooLarge:
      return "test step larger than 2 degrees";
    case Cause::kTestNeedsActiveMode:
      return "a test step starts from an active mode (position the axes first)";
    case Cause::kFaultNotCommandable:
      return "FAULT is entered by the servo, not commanded";
    case Cause::kUnknownMode:
      return "unknown mode";
    case Cause::kQueueFull:
      return "too many scheduled mode commands (16 pending)";
    case Cause::kTestRefusedNotActive:
      return "test step refused: not in an active mode";
    case Cause::kEncoderBadNotEntered:
      return "encoder invalid or stale: mode not entered";
    case Cause::kNoPointingNotEntered:
      return "no fresh, valid pointing command: PROGRAM not entered";
    case Cause::kNoTrackNotEntered:
      return "no valid track error (no signal): AUTOTRACK not entered";
    case Cause::kAugmentInputsNotEntered:
      return "AUGMENT needs a fresh pointing command and augment correction: not entered";
    case Cause::kEncoderStaleBraked:
      return "encoder stale beyond stale_brake_s: braked";
    case Cause::kEncoderInvalidBraked:
      return "encoder invalid or stale: braked";
    case Cause::kCorrectionStaleProgram:
      return "augment correction stale or invalid: PROGRAM";
    case Cause::kTrackCoasting:
      return "track error invalid: coasting";
    case Cause::kSignalLostProgram:
      return "loss of signal: PROGRAM on the predicts";
    case Cause::kSignalLostHolding:
      return "loss of signal and no predicts: holding position";
    case Cause::kPointingStaleBraked:
      return "pointing command stale beyond stale_brake_s: braked";
    case Cause::kNoPlanBraked:
      return "pointing service has no plan: braked";
    case Cause::kPointingStaleStopping:
      return "pointing command stale: stopping";
    case Cause::kPointingBackResumed:
      return "pointing command fresh again after a stale brake: PROGRAM resumed (servo.pointing_recovery "
             "RESUME)";
    case Cause::kAugmentResumed:
      return "augment correction fresh again: AUGMENT resumed (servo.augment_resume_within_s)";
    case Cause::kAutotrackResumed:
      return "track error valid again: AUTOTRACK resumed (autotrack.resume_within_s)";
    case Cause::kBrakeTestNeedsStandby:
      return "the brake hold test starts from STANDBY (braked, not stowed)";
    case Cause::kBrakeTestDriveTooLarge:
      return "brake hold test drive beyond the drive limit";
    case Cause::kBrakeTestHeld:
      return "brake hold test ended: the brakes held, braked";
    case Cause::kBrakeTestSlipped:
      return "brake hold test: an axis slipped against its brakes: drive cut, braked";
    case Cause::kEncoderStaleHolding:
      return "encoder stale: holding";
    case Cause::kEncoderInvalidHolding:
      return "encoder invalid: holding";
    case Cause::kEncoderImplausibleHolding:
      return "encoder implausible (range, step or tach): holding";
    case Cause::kEncoderFault:
      return "encoder implausible beyond stale_brake_s: FAULT, braked";
    case Cause::kDriveStall:
      return "drive beyond the stall fraction without motion in its sense (stall or runaway): FAULT, braked";
    case Cause::kWatchdogFault:
      return "hardware watchdog tripped while driving: FAULT, braked";
    case Cause::kInterlockFault:
      return "safety interlock open: FAULT, braked";
    case Cause::kInFault:
      return "in FAULT: reset it first (meridianctl reset)";
    case Cause::kFaultCausePresent:
      return "reset refused: the cause of the FAULT is still present";
    case Cause::kFaultReset:
      return "FAULT reset: STANDBY";
    case Cause::kNotInFault:
      return "reset refused: not in FAULT";
    case Cause::kSuperseded:
      return "superseded by a later command in the same tick";
    case Cause::kCount:
      break;
  }
  return "?";
}

bool cause_brakes(Cause cause) {
  switch (cause) {
    case Cause::kEncoderStaleBraked:
    case Cause::kEncoderInvalidBraked:
    case Cause::kPointingStaleBraked:
    case Cause::kNoPlanBraked:
    case Cause::kBrakeTestSlipped:
      return true;
    default:
      return cause_faults(cause);
  }
}

bool cause_faults(Cause cause) {
  switch (cause) {
    case Cause::kEncoderFault:
    case Cause::kDriveStall:
    case Cause::kWatchdogFault:
    case Cause::kInterlockFault:
      return true;
    default:
      return false;
  }
}

bool parse_mode(const char* text, ServoMode& mode) {
  for (const auto& m : kModeNames) {
    if (strcasecmp(text, m.name) == 0) {
      mode = m.mode;
      return true;
    }
  }
  return false;
}

ServoParams ServoParams::from_station(const meridian::config::Station& s, double rate_hz_override) {
  using meridian::config::kDegToRad;
  ServoParams p;
  const auto& sv = s.servo();
  p.period_s = 1.0 / (rate_hz_override > 0.0 ? rate_hz_override : sv.rate_hz());
  p.a = {sv.a_gain(), 0.0, sv.a_lag_s(), false};
  p.b = {sv.b_gain(), sv.b_lead_s(), sv.b_lag_s(), false};
  p.c = {sv.c_gain(), sv.c_lead_s(), 0.0, true};
  p.position_gain = sv.position_gain();
  p.rate_feedback_gain = sv.rate_feedback_gain();
  p.tach_gain_v_rad_s = sv.tach_gain_v_rad_s();
  p.velocity_gain_rad_s_ma = sv.velocity_gain_rad_s_ma();
  p.rate_feed_forward = sv.rate_feed_forward();
  p.accel_feed_forward = sv.accel_feed_forward();
  p.drive_limit_ma = sv.drive_limit_ma();
  p.stale_hold_s = sv.stale_hold_s();
  p.stale_brake_s = sv.stale_brake_s();
  p.pointing_resume_within_s = sv.pointing_recovery() == meridian::config::POINTING_RECOVERY_RESUME
                                   ? sv.pointing_resume_within_s()
                                   : 0.0;
  p.augment_resume_within_s = sv.augment_resume_within_s();
  p.brake_test_ramp_ma_s = sv.brake_test_ramp_ma_s();
  p.brake_test_hold_s = sv.brake_test_hold_s();
  p.brake_test_slip_rad = sv.brake_test_slip_deg() * kDegToRad;
  p.manual_rate_limit_rad_s = sv.manual_rate_limit_deg_s() * kDegToRad;
  p.settle_band_rad = sv.settle_band_deg() * kDegToRad;
  p.track_coast_s = s.autotrack().coast_s();
  p.autotrack_resume_within_s = s.autotrack().resume_within_s();
  p.stall_drive_fraction = sv.stall_drive_fraction();
  p.stall_time_s = sv.stall_time_s();
  p.stall_min_rate_rad_s = sv.stall_min_rate_deg_s() * kDegToRad;
  p.encoder_step_margin = sv.encoder_step_margin();
  p.tach_encoder_tolerance_rad_s = sv.tach_encoder_tolerance_deg_s() * kDegToRad;
  for (int i = 0; i < 2; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const auto& ax = s.mount().axis(i);
    p.limits[k] = meridian::config::axis_limits_rad(s, i);
    p.stow_rad[k] = ax.stow_deg() * kDegToRad;
    p.mechanical_min_rad[k] = (ax.min_deg() - ax.end_stop_margin_deg()) * kDegToRad;
    p.mechanical_max_rad[k] = (ax.max_deg() + ax.end_stop_margin_deg()) * kDegToRad;
  }
  return p;
}

AxisLoop::AxisLoop(const ServoParams& p)
    : a_(meridian::control::discretise_w(p.a, p.period_s)),
      b_(meridian::control::discretise_w(p.b, p.period_s)),
      c_(meridian::control::discretise_w(p.c, p.period_s)),
      kp_(p.position_gain),
      kv_(p.rate_feedback_gain),
      limit_(p.drive_limit_ma) {
  // Feed-forward that makes the commanded velocity need no help from C: the A path supplies the valve
  // current the rate needs (1/K_h) plus what the tach path takes away (B's DC gain K_v K_t).
  if (p.rate_feed_forward && p.velocity_gain_rad_s_ma > 0.0) {
    kff_ = (1.0 / p.velocity_gain_rad_s_ma + p.b.gain * kv_ * p.tach_gain_v_rad_s) / p.a.gain;
    if (p.accel_feed_forward) tau_a_ = p.a.lag_s;
  }
}

void AxisLoop::reset() {
  a_.reset();
  b_.reset();
  c_.reset();
  ff_last_rad_s_ = carry_rad_s_ = 0.0;
  stepped_ = false;
}

double AxisLoop::step(double error_rad, double velocity_rad_s, double accel_rad_s2, double tach_v,
                      double lo_ma, double hi_ma, bool& saturated) {
  const double lo = std::max(-limit_, lo_ma);
  const double hi = std::min(limit_, hi_ma);
  const double c_in = kp_ * error_rad;
  ff_last_rad_s_ = velocity_rad_s + tau_a_ * accel_rad_s2;
  if (carry_rad_s_ != 0.0 && kff_ != 0.0) c_.preset(c_.peek(c_in) + kff_ * carry_rad_s_, c_in);
  carry_rad_s_ = 0.0;
  stepped_ = true;
  const double a_in = c_.peek(c_in) + kff_ * ff_last_rad_s_;
  const double b_in = kv_ * tach_v;
  const double u_raw = a_.peek(a_in) - b_.peek(b_in);
  saturated = u_raw > hi || u_raw < lo;
  // Conditional integration: while the drive is held at a limit (valve saturation, limit switch or
  // overspeed guard) in the direction the error pushes, neither C's integrator nor A's lag, which would
  // charge toward the unreachable drive, moves: anti-windup. B, the tachometer path, keeps its dynamics.
  const bool freeze = saturated && sgn(u_raw) == sgn(c_in);
  double u = 0.0;
  if (freeze) {
    u = a_.peek(a_in) - b_.step(b_in);
  } else {
    c_.step(c_in);
    u = a_.step(a_in) - b_.step(b_in);
  }
  return std::clamp(u, lo, hi);
}

ServoCore::ServoCore(const ServoParams& params) : p_(params) {
  for (std::size_t i = 0; i < 2; ++i) {
    loops_[i] = AxisLoop(p_);
    shapers_[i] = meridian::control::AxisShaper(p_.limits[i]);
  }
}

std::optional<Cause> ServoCore::validate(const ModeRequest& r) const {
  if (mode_ == ServoMode::kFault)
    return r.mode == ServoMode::kFault ? Cause::kFaultNotCommandable : Cause::kInFault;
  for (double v : r.value) {
    if (!std::isfinite(v)) return Cause::kNonFiniteValue;
  }
  switch (r.mode) {
    case ServoMode::kStandby:
    case ServoMode::kStow:
      return std::nullopt;
    case ServoMode::kManualPosition:
      for (std::size_t i = 0; i < 2; ++i) {
        if (r.value[i] < p_.limits[i].min_rad || r.value[i] > p_.limits[i].max_rad)
          return Cause::kOutsideLimits;
      }
      return std::nullopt;
    case ServoMode::kManualRate:
      for (double v : r.value) {
        if (std::abs(v) > p_.manual_rate_limit_rad_s) return Cause::kRateAboveLimit;
      }
      return std::nullopt;
    case ServoMode::kTest:
      if (r.brake_test) {
        // The brake hold test: from a braked STANDBY only, and no more drive than the loop may give.
        for (double v : r.value) {
          if (std::abs(v) > p_.drive_limit_ma) return Cause::kBrakeTestDriveTooLarge;
        }
        if (mode_ != ServoMode::kStandby) return Cause::kBrakeTestNeedsStandby;
        return std::nullopt;
      }
      for (double v : r.value) {
        if (std::abs(v) > kMaxTestStepRad) return Cause::kTestStepTooLarge;
      }
      if (!active(mode_)) return Cause::kTestNeedsActiveMode;
      return std::nullopt;
    case ServoMode::kProgram:
    case ServoMode::kAutotrack:
    case ServoMode::kAugment:
      return std::nullopt;  // their inputs are checked when the mode is entered
    case ServoMode::kFault:
      return Cause::kFaultNotCommandable;
  }
  return Cause::kUnknownMode;
}

std::optional<Cause> ServoCore::request(const ModeRequest& r, meridian::time::TaiNs at_tai,
                                        std::uint64_t id) {
  // A scheduled test step is checked for an active mode when it is due, not now.
  if (const auto why = validate(r);
      why && !(r.mode == ServoMode::kTest && at_tai != 0 && *why == Cause::kTestNeedsActiveMode)) {
    return why;
  }
  for (auto& slot : pending_) {
    if (!slot.used) {
      slot = Pending{r, at_tai, id, true};
      return std::nullopt;
    }
  }
  return Cause::kQueueFull;
}

std::optional<Cause> ServoCore::reset_fault(std::uint64_t id) {
  if (mode_ != ServoMode::kFault) return Cause::kNotInFault;
  reset_pending_ = true;
  reset_id_ = id;
  return std::nullopt;
}

void ServoCore::fault(Cause cause, int axis) {
  mode_ = ServoMode::kFault;
  cause_ = fault_cause_ = cause;
  fault_axis_ = axis;
  for (auto& w : watch_) w.stall_since = 0;
}

std::optional<Cause> ServoCore::fault_present(const ServoInput& in) const {
  if (in.interlock_open || in.watchdog_tripped) return Cause::kFaultCausePresent;
  if (in.encoder_tai == 0 || meridian::time::seconds(in.now - in.encoder_tai) > p_.stale_hold_s)
    return Cause::kFaultCausePresent;
  for (const auto& w : watch_) {
    if (w.bad_since != 0 && (w.good_since == 0 ||
                             meridian::time::seconds(in.encoder_tai - w.good_since) < p_.stale_hold_s - 1e-9))
      return Cause::kFaultCausePresent;  // not yet plausible again for stale_hold_s
  }
  return std::nullopt;
}

void ServoCore::check_encoder(const ServoInput& in) {
  if (in.encoder_tai == 0 || in.encoder_tai == checked_tai_) return;  // no new sample
  constexpr double kQuantumRad = 1e-4;    // encoder resolution and timing slack in the step test
  constexpr double kMismatchTauS = 0.25;  // low-pass of the encoder-minus-tach rate
  for (std::size_t i = 0; i < 2; ++i) {
    const auto& a = in.axis[i];
    auto& w = watch_[i];
    const bool ok = a.available && std::isfinite(a.angle_rad) && std::isfinite(a.tach_v);
    bool implausible = false;
    if (ok) {
      const double tach_rate = a.tach_v / p_.tach_gain_v_rad_s;
      if (a.angle_rad < p_.mechanical_min_rad[i] || a.angle_rad > p_.mechanical_max_rad[i]) {
        implausible = true;  // beyond the end stops: no axis can be there
      } else if (w.have_ref) {
        const double dt = meridian::time::seconds(in.encoder_tai - w.ref_tai);
        const double allowed =
            p_.encoder_step_margin * p_.limits[i].max_rate_rad_s * std::max(dt, 0.0) + kQuantumRad;
        if (std::abs(a.angle_rad - w.ref_angle) > allowed) {
          implausible = true;  // a jump no drive can make: the reference stays the last plausible sample
        } else {
          if (dt > 0.0 && dt <= kMismatchTauS) {
            const double mismatch = (a.angle_rad - w.ref_angle) / dt - 0.5 * (tach_rate + w.ref_tach_rate);
            w.mismatch_lp += std::min(1.0, dt / kMismatchTauS) * (mismatch - w.mismatch_lp);
            if (std::abs(w.mismatch_lp) > p_.tach_encoder_tolerance_rad_s + 0.25 * std::abs(tach_rate))
              implausible = true;  // the encoder and the tach disagree on the motion
          } else {
            w.mismatch_lp = 0.0;  // after a gap the two cannot be compared
          }
          w.ref_angle = a.angle_rad;
          w.ref_tai = in.encoder_tai;
          w.ref_tach_rate = tach_rate;
        }
      } else {
        w.have_ref = true;
        w.ref_angle = a.angle_rad;
        w.ref_tai = in.encoder_tai;
        w.ref_tach_rate = tach_rate;
      }
    }
    w.valid = ok && !implausible;
    // A stretch of invalid samples lasts until the axis has been valid for stale_hold_s.
    if (!w.valid) {
      if (w.bad_since == 0) w.bad_since = in.encoder_tai;
      w.good_since = 0;
      w.implausible = w.implausible || implausible;
    } else if (w.bad_since != 0) {
      // An unavailable or non-finite stretch ends after stale_hold_s of valid samples; an implausible one
      // does not end by itself: an encoder that has lied is trusted again only after a FAULT reset.
      if (w.good_since == 0) w.good_since = in.encoder_tai;
      if (!w.implausible && meridian::time::seconds(in.encoder_tai - w.good_since) >= p_.stale_hold_s - 1e-9)
        w.bad_since = w.good_since = 0;
    }
  }
  checked_tai_ = in.encoder_tai;
}

void ServoCore::enter(const ModeRequest& r, const ServoInput& in) {
  const bool from_rest = !active(mode_) || stowed_;
  if (r.mode == ServoMode::kTest && !r.brake_test && !active(mode_)) {
    cause_ = Cause::kTestRefusedNotActive;
    return;
  }
  if (active(r.mode) && from_rest) {
    for (std::size_t i = 0; i < 2; ++i) {
      shapers_[i].reset(std::isfinite(in.axis[i].angle_rad) ? in.axis[i].angle_rad : 0.0, 0.0);
      loops_[i].reset();
    }
  }
  ModeRequest next = r;
  brake_test_ = r.mode == ServoMode::kTest && r.brake_test;
  if (brake_test_) {
    brake_test_start_ = in.now;
    for (std::size_t i = 0; i < 2; ++i) brake_test_from_rad_[i] = in.axis[i].angle_rad;
  } else if (r.mode == ServoMode::kTest) {
    // A raw step relative to where the command is now (the 1972 report's section 2.11 test).
    for (std::size_t i = 0; i < 2; ++i) {
      const double target = shapers_[i].last().position_rad + r.value[i];
      next.value[i] = std::clamp(target, p_.limits[i].min_rad, p_.limits[i].max_rad);
      shapers_[i].reset(next.value[i], 0.0);
    }
  }
  stowed_ = false;
  mode_ = r.mode;
  active_ = next;
  cause_ = Cause::kCommanded;
}

bool ServoCore::program_fresh(const ServoInput& in) const {
  const auto& p = in.program;
  if (!p.valid || p.tai == 0 || meridian::time::seconds(in.now - p.tai) > p_.stale_hold_s) return false;
  for (std::size_t i = 0; i < 2; ++i) {
    if (!std::isfinite(p.position_rad[i]) || !std::isfinite(p.velocity_rad_s[i]) ||
        !std::isfinite(p.accel_rad_s2[i]))
      return false;
  }
  return true;
}

bool ServoCore::track_fresh(const ServoInput& in) const {
  const auto& t = in.track;
  return t.valid && t.tai != 0 && meridian::time::seconds(in.now - t.tai) <= p_.stale_hold_s &&
         std::isfinite(t.error_rad[0]) && std::isfinite(t.error_rad[1]);
}

bool ServoCore::correction_fresh(const ServoInput& in) const {
  const auto& c = in.correction;
  return c.valid && c.tai != 0 && meridian::time::seconds(in.now - c.tai) <= p_.stale_hold_s &&
         std::isfinite(c.correction_rad[0]) && std::isfinite(c.correction_rad[1]) &&
         std::isfinite(c.rate_rad_s[0]) && std::isfinite(c.rate_rad_s[1]);
}

double ServoCore::autotrack_error(std::size_t i, const ServoInput& in, double e, bool& limited) const {
  const auto& lim = p_.limits[i];
  const double enc = in.axis[i].angle_rad;
  const double v = in.axis[i].tach_v / p_.tach_gain_v_rad_s;
  const double brake = v * v / (2.0 * lim.max_accel_rad_s2);
  const double hi = lim.max_rad - (v > 0 ? brake : 0.0), lo = lim.min_rad + (v < 0 ? brake : 0.0);
  const double cmd = std::clamp(enc + e, std::min(lo, enc), std::max(hi, enc));
  limited = cmd != enc + e;
  return cmd - enc;
}

ServoOutput ServoCore::step(const ServoInput& in) {
  ServoOutput out;
  check_encoder(in);
  bool inputs_ok = in.encoder_tai != 0;
  bool implausible = false;
  double bad_age_s = 0.0;
  int bad_axis = -1;
  for (std::size_t i = 0; i < 2; ++i) {
    const auto& w = watch_[i];
    if (w.bad_since == 0) continue;
    inputs_ok = false;
    implausible = implausible || w.implausible;
    const double age = meridian::time::seconds(in.now - w.bad_since);
    if (age >= bad_age_s) {
      bad_age_s = age;
      bad_axis = bad_axis == -1 ? static_cast<int>(i) : -1;
    }
  }
  if (watch_[0].bad_since != 0 && watch_[1].bad_since != 0) bad_axis = -1;
  const double age_s = in.encoder_tai == 0 ? 1e9 : meridian::time::seconds(in.now - in.encoder_tai);
  auto outcome = [&](std::uint64_t id, ServoOutput::Outcome::Kind kind, Cause cause, ServoMode mode) {
    if (out.outcome_count < out.outcomes.size()) out.outcomes[out.outcome_count++] = {id, kind, cause, mode};
  };

  // A reset asked for last tick: STANDBY (braked) when the cause is gone.
  if (reset_pending_) {
    reset_pending_ = false;
    if (mode_ != ServoMode::kFault) {
      outcome(reset_id_, ServoOutput::Outcome::kRefused, Cause::kNotInFault, ServoMode::kStandby);
    } else if (fault_present(in)) {
      outcome(reset_id_, ServoOutput::Outcome::kRefused, Cause::kFaultCausePresent, ServoMode::kStandby);
    } else {
      mode_ = ServoMode::kStandby;
      cause_ = Cause::kFaultReset;
      fault_axis_ = -1;
      for (auto& w : watch_) {
        w.bad_since = w.good_since = 0;
        w.implausible = false;
        w.mismatch_lp = 0.0;
      }
      implausible = false;  // this tick's judgement was made before the reset
      bad_age_s = 0.0;
      outcome(reset_id_, ServoOutput::Outcome::kDone, Cause::kFaultReset, ServoMode::kStandby);
    }
  }

  // Scheduled and immediate requests, earliest first. An active mode is not entered on invalid or stale
  // inputs: the request is refused with the reason rather than entered and dropped at once.
  for (;;) {
    Pending* due = nullptr;
    for (auto& slot : pending_) {
      if (slot.used && slot.at <= in.now && (!due || slot.at < due->at)) due = &slot;
    }
    if (!due) break;
    const ModeRequest r = due->request;
    due->used = false;
    std::optional<Cause> why = validate(r);
    if (!why && active(r.mode) && (!inputs_ok || age_s > p_.stale_hold_s)) why = Cause::kEncoderBadNotEntered;
    if (!why && r.mode == ServoMode::kProgram && !program_fresh(in)) why = Cause::kNoPointingNotEntered;
    if (!why && r.mode == ServoMode::kAutotrack && !track_fresh(in)) why = Cause::kNoTrackNotEntered;
    if (!why && r.mode == ServoMode::kAugment && !(program_fresh(in) && correction_fresh(in)))
      why = Cause::kAugmentInputsNotEntered;
    if (!why && r.mode == ServoMode::kAutotrack) track_ok_at_ = in.now;
    if (!why) {
      // An earlier command of this tick that took effect is superseded by this one.
      for (std::size_t k = 0; k < out.outcome_count; ++k) {
        auto& o = out.outcomes[k];
        if (o.kind == ServoOutput::Outcome::kDone && o.cause != Cause::kFaultReset) {
          o.kind = ServoOutput::Outcome::kSuperseded;
          o.cause = Cause::kSuperseded;
        }
      }
      enter(r, in);
      outcome(due->id, ServoOutput::Outcome::kDone, Cause::kCommanded, r.mode);
    } else {
      if (mode_ != ServoMode::kFault) cause_ = *why;
      outcome(due->id, ServoOutput::Outcome::kRefused, *why, r.mode);
    }
  }

  // servo.pointing_recovery RESUME: braked for a stale pointing command and nothing else since (a command,
  // a refusal or a fault changes the mode or the cause), a fresh valid command and a good encoder within
  // the window: PROGRAM again, entered from rest as the operator's PROGRAM is (the shaper from where the
  // axes stand, within the rate and acceleration limits).
  if (resume_until_ != 0) {
    if (mode_ != ServoMode::kStandby || cause_ != Cause::kPointingStaleBraked || in.now > resume_until_) {
      resume_until_ = 0;
    } else if (program_fresh(in) && inputs_ok && age_s <= p_.stale_hold_s) {
      ModeRequest r;
      r.mode = ServoMode::kProgram;
      enter(r, in);
      cause_ = Cause::kPointingBackResumed;
      resume_until_ = 0;
    }
  }

  // FAULT: an open interlock in any mode; while driving, a watchdog that stays tripped; in any mode, an
  // encoder implausible beyond stale_brake_s (in STANDBY too: else the latched implausibility would refuse
  // every mode with no FAULT for the operator to reset). Braked STANDBY: an encoder stale or invalid beyond
  // stale_brake_s.
  const bool driving = active(mode_) && !stowed_;
  tripped_since_ = in.watchdog_tripped && driving ? (tripped_since_ ? tripped_since_ : in.now) : 0;
  if (mode_ != ServoMode::kFault && in.interlock_open) {
    fault(Cause::kInterlockFault, -1);
  } else if (driving && tripped_since_ &&
             meridian::time::seconds(in.now - tripped_since_) > p_.stale_brake_s) {
    fault(Cause::kWatchdogFault, -1);
  } else if (mode_ != ServoMode::kFault && implausible && bad_age_s > p_.stale_brake_s) {
    fault(Cause::kEncoderFault, bad_axis);
  } else if (active(mode_) && age_s > p_.stale_brake_s) {
    mode_ = ServoMode::kStandby;
    cause_ = Cause::kEncoderStaleBraked;
  } else if (active(mode_) && !inputs_ok && bad_age_s > p_.stale_brake_s) {
    mode_ = ServoMode::kStandby;
    cause_ = Cause::kEncoderInvalidBraked;
  }
  // servo.augment_resume_within_s: fallen from AUGMENT to PROGRAM for a stale correction and nothing else
  // since (a command, a refusal, a brake or a fault changes the mode or the cause), fresh corrections and
  // a fresh pointing command within the window: AUGMENT again, through the shaper as every switch is.
  if (augment_resume_until_ != 0) {
    if (mode_ != ServoMode::kProgram || cause_ != Cause::kCorrectionStaleProgram ||
        in.now > augment_resume_until_) {
      augment_resume_until_ = 0;
    } else if (correction_fresh(in) && program_fresh(in)) {
      mode_ = ServoMode::kAugment;
      cause_ = Cause::kAugmentResumed;
      augment_resume_until_ = 0;
    }
  }
  // AUGMENT without a fresh correction: PROGRAM on the predicts alone (announced).
  if (mode_ == ServoMode::kAugment && !correction_fresh(in)) {
    mode_ = ServoMode::kProgram;
    cause_ = Cause::kCorrectionStaleProgram;
    if (p_.augment_resume_within_s > 0)
      augment_resume_until_ = in.now + meridian::time::nanoseconds(p_.augment_resume_within_s);
  }
  // autotrack.resume_within_s: fallen from AUTOTRACK for a loss of signal (to PROGRAM, or to a hold without
  // predicts) and nothing else since (a command, a refusal, a brake or a fault changes the mode or the
  // cause), the track error valid for kTrackBackFrames frames in a row within the window: AUTOTRACK
  // again. Its shaper follows the antenna, so the command moves onto the target by the track error, and
  // the loop's C takes over the rate fed forward (below). Off by default: on good predicts PROGRAM is the
  // better track than AUTOTRACK's noise response.
  if (autotrack_resume_until_ != 0) {
    const bool fallen = (mode_ == ServoMode::kProgram && cause_ == Cause::kSignalLostProgram) ||
                        (mode_ == ServoMode::kManualPosition && cause_ == Cause::kSignalLostHolding);
    track_back_frames_ = track_fresh(in) ? track_back_frames_ + 1 : 0;
    if (!fallen || in.now > autotrack_resume_until_) {
      autotrack_resume_until_ = 0;
    } else if (track_back_frames_ >= kTrackBackFrames) {
      mode_ = ServoMode::kAutotrack;
      cause_ = Cause::kAutotrackResumed;
      track_ok_at_ = in.now;
      autotrack_resume_until_ = 0;
    }
  }
  // AUTOTRACK: a short fade is coasted (zero error: the type II loop keeps its rate); a longer loss of
  // signal goes to PROGRAM when the predicts are there, else holds the position. Never runs away.
  bool coasting = false;
  if (mode_ == ServoMode::kAutotrack) {
    if (track_fresh(in)) {
      track_ok_at_ = in.now;
      if (cause_ == Cause::kTrackCoasting) cause_ = Cause::kCommanded;
    } else if (meridian::time::seconds(in.now - track_ok_at_) <= p_.track_coast_s) {
      coasting = true;
      cause_ = Cause::kTrackCoasting;
    } else {
      if (program_fresh(in)) {
        mode_ = ServoMode::kProgram;
        cause_ = Cause::kSignalLostProgram;
      } else {
        mode_ = ServoMode::kManualPosition;
        for (std::size_t i = 0; i < 2; ++i) active_.value[i] = shapers_[i].last().position_rad;
        cause_ = Cause::kSignalLostHolding;
      }
      track_back_frames_ = 0;
      if (p_.autotrack_resume_within_s > 0)
        autotrack_resume_until_ = in.now + meridian::time::nanoseconds(p_.autotrack_resume_within_s);
    }
  }
  // PROGRAM without a fresh pointing command: stop on the acceleration limit and hold; braked when it
  // stays missing beyond stale_brake_s.
  const bool program_ok = mode_ != ServoMode::kProgram || program_fresh(in);
  if (mode_ == ServoMode::kProgram && !program_ok) {
    const double p_age = in.program.tai == 0 ? 1e9 : meridian::time::seconds(in.now - in.program.tai);
    if (p_age > p_.stale_brake_s || !in.program.valid) {
      mode_ = ServoMode::kStandby;
      cause_ = in.program.valid ? Cause::kPointingStaleBraked : Cause::kNoPlanBraked;
      if (cause_ == Cause::kPointingStaleBraked && p_.pointing_resume_within_s > 0)
        resume_until_ = in.now + meridian::time::nanoseconds(p_.pointing_resume_within_s);
    } else {
      cause_ = Cause::kPointingStaleStopping;
    }
  } else if (mode_ == ServoMode::kProgram && cause_ == Cause::kPointingStaleStopping) {
    cause_ = Cause::kCommanded;
  }
  const bool hold = active(mode_) && (!inputs_ok || age_s > p_.stale_hold_s);

  auto braked = [&] {
    for (std::size_t i = 0; i < 2; ++i) {
      auto& o = out.axis[i];
      o = AxisOutput{};
      o.brake_release = false;
      o.enable = false;
      o.command_rad = in.axis[i].angle_rad;
      loops_[i].reset();
      watch_[i].stall_since = 0;
      if (std::isfinite(in.axis[i].angle_rad)) shapers_[i].reset(in.axis[i].angle_rad, 0.0);
    }
    out.mode = mode_;
    out.health = cause_brakes(cause_) ? Health::kBraked : Health::kOk;
    out.cause = cause_;
    out.fault_axis = mode_ == ServoMode::kFault           ? fault_axis_
                     : cause_ == Cause::kBrakeTestSlipped ? brake_test_slipped_axis_
                                                          : -1;
    return out;
  };
  if (mode_ != ServoMode::kTest) brake_test_ = false;
  if (!active(mode_)) return braked();

  if (brake_test_) {
    // The brake hold test: the brakes stay set and the drive rises against them. It ends braked in
    // STANDBY: held for brake_test_hold_s at the asked drive, at once on a slip, or on a stale or invalid
    // encoder (a test that cannot see a slip does not go on driving).
    const double t = meridian::time::seconds(in.now - brake_test_start_);
    double top = 0.0;
    int slipped = -1;
    for (std::size_t i = 0; i < 2; ++i) {
      top = std::max(top, std::abs(active_.value[i]));
      if (slipped < 0 && std::abs(in.axis[i].angle_rad - brake_test_from_rad_[i]) > p_.brake_test_slip_rad)
        slipped = static_cast<int>(i);
    }
    const bool ended = t >= top / p_.brake_test_ramp_ma_s + p_.brake_test_hold_s;
    if (hold || slipped >= 0 || ended) {
      brake_test_ = false;
      mode_ = ServoMode::kStandby;
      cause_ = hold           ? (inputs_ok ? Cause::kEncoderStaleBraked : Cause::kEncoderInvalidBraked)
               : slipped >= 0 ? Cause::kBrakeTestSlipped
                              : Cause::kBrakeTestHeld;
      brake_test_slipped_axis_ = slipped;
      return braked();
    }
    for (std::size_t i = 0; i < 2; ++i) {
      auto& o = out.axis[i];
      const double v = active_.value[i];
      o.enable = true;
      o.brake_release = false;
      o.valve_ma = sgn(v) * std::min(std::abs(v), p_.brake_test_ramp_ma_s * t);
      o.command_rad = brake_test_from_rad_[i];
      o.error_rad = brake_test_from_rad_[i] - in.axis[i].angle_rad;
    }
    out.mode = mode_;
    out.cause = cause_;
    return out;
  }

  if (hold) {
    // Inputs missing or too old: centre the valves, keep the brakes released briefly, freeze every state.
    for (std::size_t i = 0; i < 2; ++i) {
      auto& o = out.axis[i];
      o.enable = true;
      o.brake_release = true;
      o.valve_ma = 0.0;
      o.command_rad = shapers_[i].last().position_rad;
    }
    for (auto& w : watch_) w.stall_since = 0;
    holding_ = true;
    out.mode = mode_;
    out.health = Health::kHolding;
    out.cause = inputs_ok ? Cause::kEncoderStaleHolding
                          : (implausible ? Cause::kEncoderImplausibleHolding : Cause::kEncoderInvalidHolding);
    out.fault_axis = inputs_ok ? -1 : bad_axis;
    return out;
  }
  if (holding_) {
    // Fresh inputs again: restart the command where the axes are, so nothing jumps.
    for (std::size_t i = 0; i < 2; ++i) {
      shapers_[i].reset(in.axis[i].angle_rad, 0.0);
      loops_[i].reset();
    }
    holding_ = false;
  }

  // The pointing command and the augment correction hold for their own stamps; the drive answers the
  // encoder's frame. In real time the pointing loop ticks apart from the frames (up to a period, the phase
  // drifting), so each is carried to the frame's time along its own rates: else the servo error carries
  // velocity x offset, a sawtooth as the phases drift (2.4 mrad at 50 ms on the 1972 reference pass).
  // In lockstep all three are the tick's time and nothing changes.
  const auto offset_s = [&](meridian::time::TaiNs stamp) {
    if (stamp == 0 || in.encoder_tai == 0) return 0.0;
    return std::clamp(meridian::time::seconds(in.encoder_tai - stamp), -p_.stale_hold_s, p_.stale_hold_s);
  };
  const double dt_program = offset_s(in.program.tai), dt_correction = offset_s(in.correction.tai);
  std::array<double, 2> program_rad{}, program_rate{};
  for (std::size_t i = 0; i < 2; ++i) {
    const double a = in.program.accel_rad_s2[i];
    program_rad[i] =
        in.program.position_rad[i] + dt_program * (in.program.velocity_rad_s[i] + 0.5 * a * dt_program);
    program_rate[i] = in.program.velocity_rad_s[i] + a * dt_program;
  }

  // Into or out of AUTOTRACK since the loops last stepped: the feed-forward jumps (AUTOTRACK feeds
  // nothing forward), the drive must not. Entering, C takes over the rate last fed forward; leaving for
  // the predicts (PROGRAM, AUGMENT), it gives back their rate, which the feed-forward now carries. Left
  // for a hold (MANUAL_POSITION, no predicts) nothing is handed over: the shaper starts at the tach's rate
  // and decelerates, and C's rate adds to it as it did before this hand-over existed.
  const bool was_autotrack = loop_mode_ == ServoMode::kAutotrack;
  if (mode_ == ServoMode::kAutotrack && !was_autotrack) {
    for (auto& l : loops_) l.hand_over(l.fed_forward_rad_s(), 0.0);
  } else if (was_autotrack && ((mode_ == ServoMode::kProgram && program_fresh(in)) ||
                               (mode_ == ServoMode::kAugment && correction_fresh(in)))) {
    for (std::size_t i = 0; i < 2; ++i) {
      const double rate =
          program_rate[i] + (mode_ == ServoMode::kAugment ? in.correction.rate_rad_s[i] : 0.0);
      loops_[i].hand_over(-rate, -in.program.accel_rad_s2[i]);
    }
  }
  loop_mode_ = mode_;
  bool all_settled = true;
  int stalled = -1;
  for (std::size_t i = 0; i < 2; ++i) {
    auto& sh = shapers_[i];
    meridian::control::AxisCommand cmd;
    switch (mode_) {
      case ServoMode::kManualPosition:
        cmd = sh.step_position(active_.value[i], 0.0, p_.period_s);
        break;
      case ServoMode::kManualRate:
        cmd = sh.step_rate(active_.value[i], p_.period_s);
        break;
      case ServoMode::kStow:
        cmd = sh.step_position(p_.stow_rad[i], 0.0, p_.period_s);
        break;
      case ServoMode::kTest:
        sh.reset(active_.value[i], 0.0);
        cmd = sh.last();
        break;
      case ServoMode::kAugment:
        // The predicts plus the filtered receiver error (section 4.5).
        cmd = sh.step_position(
            program_rad[i] + in.correction.correction_rad[i] + dt_correction * in.correction.rate_rad_s[i],
            program_rate[i] + in.correction.rate_rad_s[i], p_.period_s);
        if (!cmd.limited) cmd.accel_rad_s2 = in.program.accel_rad_s2[i];
        break;
      case ServoMode::kAutotrack: {
        // The receiver closes the loop: the error is the track error (no feed-forward, as in 4.3); the
        // shaper follows the antenna so that leaving AUTOTRACK is bumpless.
        bool lim = false;
        const double e = coasting ? 0.0 : autotrack_error(i, in, in.track.error_rad[i], lim);
        const double rate = in.axis[i].tach_v / p_.tach_gain_v_rad_s;
        sh.reset(in.axis[i].angle_rad + e, rate);
        cmd = sh.last();
        cmd.velocity_rad_s = 0.0;  // nothing fed forward
        cmd.limited = lim;
        break;
      }
      case ServoMode::kProgram:
        if (program_ok) {
          cmd = sh.step_position(program_rad[i], program_rate[i], p_.period_s);
          // The command's own acceleration feeds forward while the shaper follows it unmodified.
          if (!cmd.limited) cmd.accel_rad_s2 = in.program.accel_rad_s2[i];
        } else {
          cmd = sh.step_stop(p_.period_s);
        }
        break;
      default:
        cmd = sh.step_stop(p_.period_s);
        break;
    }
    const auto& ax = in.axis[i];
    auto& o = out.axis[i];
    o.command_rad = cmd.position_rad;
    o.velocity_rad_s = cmd.velocity_rad_s;
    o.error_rad = cmd.position_rad - ax.angle_rad;
    o.limited = cmd.limited;
    // Measured-rate guard and limit switches: never drive further into an overspeed or a limit.
    const double rate = ax.tach_v / p_.tach_gain_v_rad_s;
    const double overspeed = 1.2 * p_.limits[i].max_rate_rad_s;
    const bool block_pos = ax.limit_pos || rate > overspeed;
    const bool block_neg = ax.limit_neg || rate < -overspeed;
    const bool ff = p_.rate_feed_forward;
    const bool program_like = mode_ == ServoMode::kProgram || mode_ == ServoMode::kAugment;
    const double u = loops_[i].step(
        o.error_rad, ff ? cmd.velocity_rad_s : 0.0, ff && program_like ? cmd.accel_rad_s2 : 0.0, ax.tach_v,
        block_neg ? 0.0 : -p_.drive_limit_ma, block_pos ? 0.0 : p_.drive_limit_ma, o.saturated);
    if ((block_pos && u >= 0.0 && o.saturated) || (block_neg && u <= 0.0 && o.saturated)) o.limited = true;
    o.valve_ma = u;
    // Stall / runaway: a drive held beyond the stall fraction in one sense must move the axis that way,
    // by the encoder and by the tach, in every stall_time_s window.
    auto& w = watch_[i];
    if (std::abs(u) >= p_.stall_drive_fraction * p_.drive_limit_ma) {
      const int sense = u > 0.0 ? 1 : -1;
      if (w.stall_since == 0 || w.stall_sign != sense) {
        w.stall_since = in.now;
        w.stall_sign = sense;
        w.stall_angle = ax.angle_rad;
      } else if (const double held = meridian::time::seconds(in.now - w.stall_since);
                 held >= p_.stall_time_s) {
        const double moved = sense * (ax.angle_rad - w.stall_angle);
        const double tach_rate = sense * rate;
        if (moved < p_.stall_min_rate_rad_s * held || tach_rate < p_.stall_min_rate_rad_s)
          stalled = static_cast<int>(i);
        w.stall_since = in.now;
        w.stall_angle = ax.angle_rad;
      }
    } else {
      w.stall_since = 0;
    }
    o.enable = true;
    o.brake_release = true;
    all_settled = all_settled && std::abs(o.error_rad) < p_.settle_band_rad && cmd.velocity_rad_s == 0.0 &&
                  std::abs(p_.stow_rad[i] - cmd.position_rad) < 1e-12;
  }
  if (stalled >= 0) {
    fault(Cause::kDriveStall, stalled);
    return braked();
  }
  if (mode_ == ServoMode::kStow && all_settled) {
    // Stowed: brakes on, hydraulics off, mode stays STOW.
    for (auto& o : out.axis) {
      o.valve_ma = 0.0;
      o.brake_release = false;
      o.enable = false;
    }
    stowed_ = true;
    cause_ = Cause::kStowed;
  }
  if (stowed_) {
    for (auto& l : loops_) l.reset();
    for (auto& o : out.axis) {
      o.valve_ma = 0.0;
      o.brake_release = false;
      o.enable = false;
    }
  }
  out.mode = mode_;
  out.cause = cause_;
  return out;
}

}  // namespace meridian::servo
