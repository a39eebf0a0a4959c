// The readiness verification (1972 report, sections 2.1-2.11): the monitor drives the antenna through
// the report's sequence of runs and computes its figures from what the hardware reports, compares them
// with the station file's nominal values and limits, and names the component at fault. Pure: samples in,
// servo asks and a report out; the node sends the asks and feeds the samples (their own stamps: exact in
// lockstep).
//
// The sequence, both axes together: STANDBY until the structure is at rest, a creep from rest (2.6: the
// drive builds until the axis breaks away; the encoder and the motor pressure recorded by the hardware at
// 100 Hz), a rate step from the creep to a quarter of `monitor.readiness_fast_deg_s` (2.10), which settles
// into the slow run (2.4, the 2.9 slow reading), the fast rate (2.3, the 2.9 fast reading; the servo's
// MANUAL_RATE limit caps it), STANDBY from the fast rate (2.5: the brakes stop the antenna; the tach
// recorded at 800 Hz), a hold in MANUAL_POSITION and a TEST position step (2.11), STANDBY until at rest
// again and the brake hold test (beyond the report: TEST with brake_test, the drive rising against the set
// brakes to a share of their nominal holding torque; the encoder, motor pressure and tach recorded at
// 100 Hz), STANDBY. The synchro
// against the encoder over the constant-rate runs gives 2.8, the station's channels over every run
// 2.1/2.2. With a boresight source in the station file (`receiver.boresight`), the sequence begins with
// 2.7: MANUAL_POSITION onto the tower, 6 s of error volts, the same `offset_deg` off it on both axes, 6 s
// more. Hardware that cannot record leaves 2.5 and 2.6 to the 20 Hz frames, and the report says so.
#pragma once
#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "config/station.hpp"
#include "time/tai.hpp"

namespace meridian::monitor {

using meridian::time::TaiNs;

/// The servo modes the run asks for and watches.
enum class SeenMode { kOther, kStandby, kManualRate, kManualPosition, kTest };

/// What the node must ask of the servo: STANDBY, MANUAL_RATE (value: rad/s), MANUAL_POSITION (value:
/// rad), a TEST step (value: rad, relative to the command) or, with brake_test, the brake hold test (TEST
/// from STANDBY, value: the drive against the set brakes, mA).
struct ServoAsk {
  SeenMode mode = SeenMode::kStandby;
  double value[2] = {0, 0};
  bool brake_test = false;
};

/// A high-rate recording the run needs from the hardware: a burst of one of the plant's channels, taken
/// as the antenna moves (2.5: the tach at 800 Hz through the stop; 2.6: the encoder and the motor's
/// differential pressure at 100 Hz through the break).
struct RecordAsk {
  std::string key;      // names the answer, "brake/tach1"
  std::string channel;  // "tach1", "encoder2", "dp_motor1"
  double rate_hz = 0;
  std::uint32_t count = 0;
  TaiNs start = 0;  // from this stamp (the hardware keeps a short history: it may be gone by)
};

/// A recording as the hardware answered it: samples from `first`, every 1 / rate_hz; or why not.
struct Recorded {
  TaiNs first = 0;
  double rate_hz = 0;
  std::vector<double> samples;
  std::string error;
};

/// One hardware frame as the run sees it.
struct FrameSample {
  TaiNs t = 0;
  double angle_rad[2] = {0, 0};
  double tach_v[2] = {0, 0};
  bool available = true;
  std::map<std::string, double> channel;  // the newest health channels by name ("p1_1", "q1_1", ...)
  std::map<std::string, double> ripple;
  double error_v[2] = {0, 0};  // the receiver's error channels of the same frame
  bool have_receiver = false;
  SeenMode mode = SeenMode::kOther;  // the servo's mode as it reports it
  int brake_test_slipped_axis = 0;   // 1 or 2 while the servo reports that axis slipped in a brake test
};

class ReadinessRun {
 public:
  explicit ReadinessRun(const meridian::config::Station& station);
  /// The first ask (the slow run).
  ServoAsk start(TaiNs now);
  /// One frame; an ask when the procedure moves on, nothing otherwise.
  std::optional<ServoAsk> frame(const FrameSample& s);
  /// The monitor's mode commands do not reach the servo yet (its writer has no matched reader: discovery
  /// on a loaded machine, where a lockstep run's 5 s are a fraction of a second): the ask's time-out waits,
  /// and the ask goes again at the first frame they do; for kUnheardMaxS of frames at most.
  void unheard(TaiNs now);
  /// The recordings asked since the last call: the node sends them to the hardware.
  std::vector<RecordAsk> take_record_asks();
  /// A recording's answer, by its ask's key. Hardware that cannot record leaves the test to the frames.
  void recorded(const std::string& key, Recorded r);
  /// Ends the run early (the servo refused, a timeout): the report says why.
  void abort(const std::string& why);
  bool done() const { return phase_ == Phase::kDone; }
  /// Why the run stopped early; "" when it ran to its end.
  const std::string& aborted() const { return aborted_; }
  /// The report (verdict READY / DEGRADED / NOT_READY, tests, diagnosis, message); once done.
  const nlohmann::json& report() const { return report_; }

 private:
  enum class Phase {
    kToTower,
    kTowerNull,
    kTowerOffset,
    kTowerOffsetCollect,
    kSlowSettle,
    kSlow,
    kFastSettle,
    kFast,
    kBrake,
    kRest,
    kBrakeHold,
    kCreep,
    kRateStep,
    kHold,
    kPositionStep,
    kAwaitRecordings,
    kDone
  };
  struct Window {
    std::vector<double> theta[2], tach[2], t, error[2];
    std::map<std::string, std::vector<double>> ch;
    std::map<std::string, std::vector<double>> rip;
  };
  /// The k-th of n consecutive, equal blocks of `w`, every series cut alike.
  static Window block(const Window& w, std::size_t k, std::size_t n);
  void add(Window& w, const FrameSample& s);
  bool arrived(const FrameSample& s, const double target[2]) const;
  ServoAsk to_slow_run(const FrameSample& s);
  ServoAsk to_rest(const FrameSample& s);
  ServoAsk go(Phase next, const FrameSample& s, SeenMode mode, double v0, double v1);
  void evaluate();
  /// The runs are over: STANDBY, and the figures once the recordings are in.
  std::optional<ServoAsk> finish(const FrameSample& s);
  /// Whether the figures of `p` can be taken: every phase in a run that ran to its end; in a run stopped
  /// early, the phases whose samples were all collected before it stopped.
  bool measured(Phase p) const { return aborted_.empty() || collected_.count(p) > 0; }
  void ask_record(const std::string& what, const char* channel, double rate_hz, std::uint32_t count,
                  TaiNs from);
  /// The answered recording of `key`, or nullptr (not asked, refused, or not in).
  const Recorded* recording(const std::string& key) const;
  std::string recording_why(const std::string& key) const;

  meridian::config::Station station_;
  Phase phase_ = Phase::kRest;
  TaiNs phase_start_ = 0;
  bool entered_ = false;  // the servo has taken this phase's ask
  TaiNs entered_at_ = 0;
  double fast_rad_s_, slow_rad_s_, creep_rad_s_, step_rad_;
  double settle_s_ = 3.0, collect_s_ = 4.0, ask_timeout_s_ = 5.0, brake_s_ = 3.0, creep_max_s_ = 8.0,
         rate_step_s_ = 3.0, position_step_s_ = 5.0, creep_rest_s_ = 0.5, rest_min_s_ = 1.0,
         rest_max_s_ = 12.0;
  double creep_start_[2] = {0, 0}, creep_band_[2] = {0, 0}, hold_angle_[2] = {0, 0};
  long brake_at_ = -1;  // the brake window's first frame with the servo in STANDBY
  Window slow_, fast_, brake_, rest_, creep_, rate_step_, position_step_, tower_null_, tower_offset_;
  bool has_tower_ = false;
  double tower_rad_[2] = {0, 0}, offset_rad_ = 0, tower_max_s_ = 60.0, tower_collect_s_ = 6.0;
  std::vector<RecordAsk> record_asks_;
  std::map<std::string, double> awaited_s_;  // asked recordings not yet answered: their length, s
  std::map<std::string, Recorded> recorded_;
  ServoAsk last_ask_;  // the phase's ask, made again while the servo has not taken it
  TaiNs last_ask_at_ = 0;
  double unheard_s_ = 0;  // frames' time the asks were held for an unmatched writer
  TaiNs unheard_last_ = 0;
  TaiNs ask_creep_at_ = 0;  // when the creep was asked (2.6's rest ends there)
  // The brake hold test: run once, last, from a rest; the drive asked of each axis (mA) for the torque
  // it must hold (N m, from the nominal plant), how long the servo takes over it, when it was asked.
  bool brake_tested_ = false;
  double hold_ma_[2] = {0, 0}, hold_torque_nm_[2] = {0, 0}, hold_s_ = 0;
  TaiNs ask_hold_at_ = 0, hold_end_at_ = 0;  // asked; the servo reported STANDBY again
  int servo_slipped_axis_ = 0;               // the axis the servo saw slip (1, 2), 0 when it held
  double await_max_s_ = 0;
  std::deque<std::pair<TaiNs, double>> p1_recent_[2];  // each axis's supply pressure P1, its last second
  nlohmann::json report_;
  std::string aborted_;
  std::set<Phase> collected_;  // the phases whose samples are all in
};

}  // namespace meridian::monitor
