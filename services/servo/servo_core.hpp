// The servo's pure core: the 1972 report's digital compensation (A, B, C by the W transform) closing a
// type II position loop around the tachometer-fed rate path, the operating modes, and every safety rule
// of docs/architecture.md "Modes and safety". Plain structs in and out, time passed in; no DDS, threads or
// clocks.
#pragma once
#include <array>
#include <cstdint>
#include <optional>

#include "config.pb.h"
#include "control/compensator.hpp"
#include "control/shaper.hpp"
#include "time/tai.hpp"

namespace meridian::servo {

/// Mirrors meridian::msg::ServoMode (idl/servo.idl); the node static_asserts the values.
enum class ServoMode : std::int32_t {
  kStandby = 0,
  kManualRate = 1,
  kManualPosition = 2,
  kProgram = 3,
  kAutotrack = 4,
  kAugment = 5,
  kStow = 6,
  kTest = 7,
  kFault = 8,
};
const char* mode_name(ServoMode mode);

/// Why the mode or health is what it is, or why a request was refused. Mirrors meridian::msg::ServoCause
/// (idl/servo.idl) in order; the node static_asserts the count. Decisions read this, never its text.
enum class Cause : std::uint8_t {
  kStartup = 0,
  kCommanded,
  kStowed,
  kNonFiniteValue,
  kOutsideLimits,
  kRateAboveLimit,
  kTestStepTooLarge,
  kTestNeedsActiveMode,
  kFaultNotCommandable,
  kUnknownMode,
  kQueueFull,
  kTestRefusedNotActive,
  kEncoderBadNotEntered,
  kNoPointingNotEntered,
  kNoTrackNotEntered,
  kAugmentInputsNotEntered,
  kEncoderStaleBraked,
  kEncoderInvalidBraked,
  kCorrectionStaleProgram,
  kTrackCoasting,
  kSignalLostProgram,
  kSignalLostHolding,
  kPointingStaleBraked,
  kNoPlanBraked,
  kPointingStaleStopping,
  kEncoderStaleHolding,
  kEncoderInvalidHolding,
  kEncoderImplausibleHolding,
  kEncoderFault,
  kDriveStall,
  kWatchdogFault,
  kInterlockFault,
  kInFault,
  kFaultCausePresent,
  kFaultReset,
  kNotInFault,
  kSuperseded,
  kPointingBackResumed,  // appended: the causes' numbers are on the wire (idl/servo.idl)
  kAugmentResumed,
  kBrakeTestNeedsStandby,
  kBrakeTestDriveTooLarge,
  kBrakeTestHeld,
  kBrakeTestSlipped,
  kAutotrackResumed,
  kCount
};
/// The cause in words (static text), for acks, status and logs.
const char* cause_text(Cause cause);
/// The servo set the brakes for this cause (as opposed to an operator's STANDBY).
bool cause_brakes(Cause cause);
/// The cause puts the servo in FAULT (left only by an acknowledged reset once the cause is gone).
bool cause_faults(Cause cause);
/// Parses "STANDBY", "MANUAL_RATE", ... (case-insensitive); false when unknown.
bool parse_mode(const char* text, ServoMode& mode);

struct ServoParams {
  double period_s = 0.05;
  meridian::control::ContinuousSection a{1.96, 0.0, 0.47, false};
  meridian::control::ContinuousSection b{0.75, 0.0864, 0.47, false};
  meridian::control::ContinuousSection c{12.1, 1.1, 0.0, true};
  double position_gain = 1.0;              // K_p: rad of error into C
  double rate_feedback_gain = 1.0;         // K_v: tach volts into B
  double tach_gain_v_rad_s = 100.0;        // nominal tach gain
  double velocity_gain_rad_s_ma = 0.0149;  // nominal K_h for the feed-forward
  bool rate_feed_forward = true;
  bool accel_feed_forward = true;  // PROGRAM: the command's acceleration through A's lag
  double drive_limit_ma = 10.0;
  double stale_hold_s = 0.15;
  double stale_brake_s = 0.5;
  // PROGRAM braked for a stale pointing command: resume by itself when it is fresh again within this long
  // (servo.pointing_recovery RESUME); 0: wait for the operator.
  double pointing_resume_within_s = 0.0;
  // AUGMENT dropped to PROGRAM for a stale correction: AUGMENT again when fresh corrections return within
  // this long (servo.augment_resume_within_s); 0: wait for the operator.
  double augment_resume_within_s = 0.0;
  double manual_rate_limit_rad_s = 0.035;
  double settle_band_rad = 1.7e-4;
  double track_coast_s = 0.25;  // AUTOTRACK: invalid track error this long -> loss of signal
  // AUTOTRACK fallen to PROGRAM or a hold for a loss of signal: AUTOTRACK again when the track error is
  // valid for kTrackBackFrames in a row within this long (autotrack.resume_within_s); 0: the operator.
  double autotrack_resume_within_s = 0.0;
  // Stall / runaway: |drive| >= stall_drive_fraction * drive_limit_ma in one sense for stall_time_s must
  // show encoder and tach motion of stall_min_rate_rad_s in that sense.
  double stall_drive_fraction = 0.8;
  double stall_time_s = 1.0;
  double stall_min_rate_rad_s = 0.05 * 0.017453292519943295;
  // Encoder plausibility: mechanical range (software limits widened by the end-stop margin), a step per
  // frame of at most encoder_step_margin * max rate * dt, encoder and tach rates within the tolerance.
  double encoder_step_margin = 2.0;
  double tach_encoder_tolerance_rad_s = 0.017453292519943295;
  std::array<double, 2> mechanical_min_rad{-3.2, -3.2};
  std::array<double, 2> mechanical_max_rad{3.2, 3.2};
  std::array<meridian::control::AxisLimitsRad, 2> limits{};
  std::array<double, 2> stow_rad{0.0, 0.0};
  // The brake hold test: the drive's rise against the set brakes (mA/s), the hold at the asked current,
  // and the encoder's excursion from the test's start that is a slip.
  double brake_test_ramp_ma_s = 0.5;
  double brake_test_hold_s = 1.0;
  double brake_test_slip_rad = 8.7e-5;

  /// From a validated station file; period from rate_hz_override when > 0.
  static ServoParams from_station(const meridian::config::Station& station, double rate_hz_override = 0.0);
};

struct AxisInput {
  double angle_rad = 0.0;  // encoder
  double tach_v = 0.0;     // tachometer
  bool limit_pos = false;
  bool limit_neg = false;
  bool available = true;  // the gateway says the axis answers
};

/// The pointing service's command (PROGRAM mode).
struct ProgramInput {
  meridian::time::TaiNs tai = 0;  // stamp of the newest command (0: none yet)
  bool valid = false;             // the pointing service has a plan
  std::array<double, 2> position_rad{0.0, 0.0};
  std::array<double, 2> velocity_rad_s{0.0, 0.0};
  std::array<double, 2> accel_rad_s2{0.0, 0.0};
};

/// The autotrack service's angular track error (AUTOTRACK) and the augment correction (AUGMENT).
struct TrackInput {
  meridian::time::TaiNs tai = 0;
  bool valid = false;
  std::array<double, 2> error_rad{0.0, 0.0};  // axis frame
};
struct CorrectionInput {
  meridian::time::TaiNs tai = 0;
  bool valid = false;
  std::array<double, 2> correction_rad{0.0, 0.0};
  std::array<double, 2> rate_rad_s{0.0, 0.0};
};

struct ServoInput {
  meridian::time::TaiNs now = 0;          // station time of this tick
  meridian::time::TaiNs encoder_tai = 0;  // stamp of the newest encoder sample (0: none yet)
  std::array<AxisInput, 2> axis{};
  bool watchdog_tripped = false;  // the hardware's drive watchdog (in the encoder sample)
  bool interlock_open = false;    // a hardware safety interlock is open (in the encoder sample)
  ProgramInput program{};
  TrackInput track{};
  CorrectionInput correction{};
};

struct AxisOutput {
  double valve_ma = 0.0;
  bool brake_release = false;
  bool enable = false;
  double command_rad = 0.0;
  double velocity_rad_s = 0.0;
  double error_rad = 0.0;
  bool saturated = false;
  bool limited = false;
};

enum class Health : std::uint8_t { kOk = 0, kHolding = 1, kBraked = 2 };

struct ServoOutput {
  std::array<AxisOutput, 2> axis{};
  ServoMode mode = ServoMode::kStandby;
  Health health = Health::kOk;
  Cause cause = Cause::kStartup;  // why the mode or health is what it is
  /// What became of each request that fell due this tick (as many as can be pending): in effect,
  /// superseded by a later one of the same tick, or refused with the cause.
  struct Outcome {
    std::uint64_t id = 0;
    enum Kind : std::uint8_t { kDone, kSuperseded, kRefused } kind = kDone;
    Cause cause = Cause::kCommanded;
    ServoMode mode = ServoMode::kStandby;  // the mode asked for
  };
  std::array<Outcome, 17> outcomes{};
  std::size_t outcome_count = 0;
  int fault_axis = -1;  // the axis a FAULT or an encoder hold concerns (0, 1), -1 both or none
};

struct ModeRequest {
  ServoMode mode = ServoMode::kStandby;
  std::array<double, 2> value{0.0, 0.0};  // MANUAL_POSITION rad, MANUAL_RATE rad/s, brake test mA
  // TEST from STANDBY: the brake hold test. The brakes stay set while the drive rises at
  // brake_test_ramp_ma_s to value[i] mA and holds brake_test_hold_s; then STANDBY (kBrakeTestHeld), or at
  // once when an axis moves brake_test_slip_rad (kBrakeTestSlipped).
  bool brake_test = false;
};

/// The digital compensation of one axis:
///   u = A(z)[ K_p C(z)[e] + K_ff (v_cmd + tau_A a_cmd) ] - B(z)[ K_v tach ]
/// (the acceleration term undoes A's lag tau_A for the feed-forward path).
/// with conditional integration in C while the drive saturates. Safe in the periodic path.
class AxisLoop {
 public:
  AxisLoop() = default;
  explicit AxisLoop(const ServoParams& p);
  /// One tick: position error (rad), commanded velocity (rad/s) and acceleration (rad/s^2), tach volts;
  /// the drive is held within [lo_ma, hi_ma] and the drive limit. Returns valve mA.
  double step(double error_rad, double velocity_rad_s, double accel_rad_s2, double tach_v, double lo_ma,
              double hi_ma, bool& saturated);
  void reset();
  /// Bumpless transfer into or out of AUTOTRACK, which feeds nothing forward: at the next step C's state
  /// moves so that its output carries K_ff (velocity + tau_A accel) more (negative: less), as a type II
  /// loop's integrator carries the rate. Entering, C takes over what was fed forward; leaving for the
  /// predicts, it gives back the rate they feed forward. No effect on a loop not stepped since its reset.
  void hand_over(double velocity_rad_s, double accel_rad_s2) {
    if (stepped_) carry_rad_s_ += velocity_rad_s + tau_a_ * accel_rad_s2;
  }
  /// The velocity (with tau_A accel) the last step fed forward, rad/s.
  double fed_forward_rad_s() const { return ff_last_rad_s_; }
  /// Freeze: output zero without moving any state (stale input).
  const meridian::control::SectionFilter& a() const { return a_; }
  const meridian::control::SectionFilter& b() const { return b_; }
  const meridian::control::SectionFilter& c() const { return c_; }

 private:
  meridian::control::SectionFilter a_, b_, c_;
  double kp_ = 1.0, kv_ = 1.0, kff_ = 0.0, tau_a_ = 0.0, limit_ = 10.0;
  double ff_last_rad_s_ = 0.0, carry_rad_s_ = 0.0;
  bool stepped_ = false;
};

class ServoCore {
 public:
  explicit ServoCore(const ServoParams& params);

  /// Asks for a mode, now (at_tai == 0) or at station time at_tai. Returns nothing when accepted, or the
  /// cause of the refusal. Allocation-free.
  std::optional<Cause> request(const ModeRequest& request, meridian::time::TaiNs at_tai = 0,
                               std::uint64_t id = 0);

  /// Asks to leave FAULT for STANDBY (braked). Takes effect on the next tick when the cause is gone
  /// (else that tick refuses it with kFaultCausePresent); refused at once when not in FAULT.
  std::optional<Cause> reset_fault(std::uint64_t id = 0);

  /// One servo tick. Safe in the periodic path.
  ServoOutput step(const ServoInput& input);

  ServoMode mode() const { return mode_; }
  const ServoParams& params() const { return p_; }

 private:
  std::optional<Cause> validate(const ModeRequest& r) const;
  bool program_fresh(const ServoInput& in) const;
  bool track_fresh(const ServoInput& in) const;
  bool correction_fresh(const ServoInput& in) const;
  /// AUTOTRACK: the loop error from the track error, within the software limits with braking distance.
  double autotrack_error(std::size_t axis, const ServoInput& in, double error_rad, bool& limited) const;
  void enter(const ModeRequest& r, const ServoInput& in);
  /// Encoder plausibility of each axis on a new sample; updates the bad stretches.
  void check_encoder(const ServoInput& in);
  /// The fault cause still present (for a reset), or nothing.
  std::optional<Cause> fault_present(const ServoInput& in) const;
  void fault(Cause cause, int axis);

  ServoParams p_;
  ServoMode mode_ = ServoMode::kStandby;
  ServoMode loop_mode_ = ServoMode::kStandby;  // the mode of the loops' last step
  ModeRequest active_{};
  std::array<AxisLoop, 2> loops_{};
  std::array<meridian::control::AxisShaper, 2> shapers_{};
  struct Pending {
    ModeRequest request;
    meridian::time::TaiNs at = 0;
    std::uint64_t id = 0;
    bool used = false;
  };
  std::array<Pending, 16> pending_{};
  // Per axis: the last plausible encoder sample, the low-passed encoder-minus-tach rate, the stretch of
  // invalid samples (ends after stale_hold_s valid), and the stall window.
  struct AxisWatch {
    bool have_ref = false;
    double ref_angle = 0.0;
    meridian::time::TaiNs ref_tai = 0;
    double ref_tach_rate = 0.0;
    double mismatch_lp = 0.0;
    bool valid = false;                    // this sample
    meridian::time::TaiNs bad_since = 0;   // first invalid sample of the stretch (0: none)
    meridian::time::TaiNs good_since = 0;  // first valid sample after it
    bool implausible = false;              // an implausible sample in the stretch
    meridian::time::TaiNs stall_since = 0;
    int stall_sign = 0;
    double stall_angle = 0.0;
  };
  std::array<AxisWatch, 2> watch_{};
  meridian::time::TaiNs checked_tai_ = 0;    // encoder sample last checked
  meridian::time::TaiNs tripped_since_ = 0;  // watchdog seen tripped while driving since
  Cause fault_cause_ = Cause::kStartup;
  int fault_axis_ = -1;
  bool reset_pending_ = false;
  std::uint64_t reset_id_ = 0;
  bool stowed_ = false;
  bool holding_ = false;
  meridian::time::TaiNs track_ok_at_ = 0;  // last tick with a valid track error
  Cause cause_ = Cause::kStartup;
  meridian::time::TaiNs resume_until_ = 0;  // servo.pointing_recovery RESUME: the window after a stale brake
  meridian::time::TaiNs augment_resume_until_ = 0;    // the window after AUGMENT fell to PROGRAM
  meridian::time::TaiNs autotrack_resume_until_ = 0;  // the window after AUTOTRACK lost its signal
  int track_back_frames_ = 0;                         // frames in a row with a valid track error since
  // The brake hold test under way: when it began and where each axis stood.
  bool brake_test_ = false;
  meridian::time::TaiNs brake_test_start_ = 0;
  std::array<double, 2> brake_test_from_rad_{0.0, 0.0};
  int brake_test_slipped_axis_ = -1;  // the axis that slipped, reported while the cause stands
  /// One tick of the brake hold test: brakes set, the drive on its ramp; STANDBY when it ends or slips.
  ServoOutput brake_test_step(const ServoInput& in);
};

}  // namespace meridian::servo
