// The readiness verification (1972 report, sections 2.1-2.11): the monitor drives the antenna through
// the report's sequence of runs and computes its figures from what the hardware reports, compares them
// with the station file's nominal values and limits, and names the component at fault. Pure: samples in,
// servo asks and a report out; the node sends the asks and feeds the samples (their own stamps: exact in
// lockstep).
//
// The sequence, both axes together: MANUAL_RATE at a quarter of `monitor.readiness_fast_deg_s` (2.4, the
// 2.9 slow reading), at the fast rate (2.3, the 2.9 fast reading; the servo's MANUAL_RATE limit caps it),
// STANDBY from the fast rate (2.5: the brakes stop the antenna), a creep from rest (2.6: the drive builds
// until the axis breaks away), a rate step from rest (2.10), a hold in MANUAL_POSITION and a TEST position
// step (2.11), STANDBY. The synchro against the encoder over the constant-rate runs gives 2.8, the
// station's channels over every run 2.1/2.2. With a boresight source in the station file
// (`receiver.boresight`), the sequence begins with 2.7: MANUAL_POSITION onto the tower, 6 s of error
// volts, the same `offset_deg` off it on both axes, 6 s more.
#pragma once
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "config/station.hpp"
#include "time/tai.hpp"

namespace meridian::monitor {

using meridian::time::TaiNs;

/// The servo modes the run asks for and watches.
enum class SeenMode { kOther, kStandby, kManualRate, kManualPosition, kTest };

/// What the node must ask of the servo: STANDBY, MANUAL_RATE (value: rad/s), MANUAL_POSITION (value:
/// rad) or a TEST step (value: rad, relative to the command).
struct ServoAsk {
  SeenMode mode = SeenMode::kStandby;
  double value[2] = {0, 0};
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
};

class ReadinessRun {
 public:
  explicit ReadinessRun(const meridian::config::Station& station);
  /// The first ask (the slow run).
  ServoAsk start(TaiNs now);
  /// One frame; an ask when the procedure moves on, nothing otherwise.
  std::optional<ServoAsk> frame(const FrameSample& s);
  /// Ends the run early (the servo refused, a timeout): the report says why.
  void abort(const std::string& why);
  bool done() const { return phase_ == Phase::kDone; }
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
    kCreep,
    kRateStep,
    kHold,
    kPositionStep,
    kDone
  };
  struct Window {
    std::vector<double> theta[2], tach[2], t, error[2];
    std::map<std::string, std::vector<double>> ch;
    std::map<std::string, std::vector<double>> rip;
  };
  void add(Window& w, const FrameSample& s);
  bool arrived(const FrameSample& s, const double target[2]) const;
  ServoAsk to_slow_run(const FrameSample& s);
  ServoAsk go(Phase next, const FrameSample& s, SeenMode mode, double v0, double v1);
  void evaluate();

  meridian::config::Station station_;
  Phase phase_ = Phase::kSlowSettle;
  TaiNs phase_start_ = 0;
  bool entered_ = false;  // the servo has taken this phase's ask
  TaiNs entered_at_ = 0;
  double fast_rad_s_, slow_rad_s_, creep_rad_s_, step_rad_;
  double settle_s_ = 3.0, collect_s_ = 4.0, ask_timeout_s_ = 5.0, brake_s_ = 3.0, creep_max_s_ = 8.0,
         rate_step_s_ = 3.0, position_step_s_ = 5.0;
  double creep_start_[2] = {0, 0}, hold_angle_[2] = {0, 0};
  long brake_at_ = -1;  // the brake window's first frame with the servo in STANDBY
  Window slow_, fast_, brake_, creep_, rate_step_, position_step_, tower_null_, tower_offset_;
  bool has_tower_ = false;
  double tower_rad_[2] = {0, 0}, offset_rad_ = 0, tower_max_s_ = 60.0, tower_collect_s_ = 6.0;
  nlohmann::json report_;
  std::string aborted_;
};

}  // namespace meridian::monitor
