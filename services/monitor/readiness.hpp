// The readiness verification (1972 report, sections 2.1-2.11): the monitor drives the antenna through
// constant-rate runs and computes the report's figures from what the hardware reports, compares them with
// the station file's nominal values and names the component at fault. Pure: samples in, servo asks and a
// report out; the node sends the asks and feeds the samples (their own stamps: exact in lockstep).
//
// Done today: 2.1/2.2 (station-wide means and ripples of the mains and DC channels), 2.3 tach gain and
// ripple, 2.4 low-rate ripple (rate loop), 2.9 the hydraulic constants, from two constant-rate runs per
// axis at `monitor.readiness_fast_deg_s` and a quarter of it (the report's 4 and 1 deg/s; the servo's
// MANUAL_RATE limit caps the fast one). Not yet: 2.5-2.8, 2.10, 2.11 (their equations are in
// libs/diag/readiness.hpp).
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

/// What the node must ask of the servo: MANUAL_RATE at these rates (rad/s), or STANDBY.
struct ServoAsk {
  bool standby = false;
  double rate_rad_s[2] = {0, 0};
};

/// One hardware frame as the run sees it.
struct FrameSample {
  TaiNs t = 0;
  double angle_rad[2] = {0, 0};
  double tach_v[2] = {0, 0};
  bool available = true;
  std::map<std::string, double> channel;  // the newest health channels by name ("p1_1", "q1_1", ...)
  std::map<std::string, double> ripple;
  bool manual_rate = false;  // the servo reports MANUAL_RATE
};

class ReadinessRun {
 public:
  explicit ReadinessRun(const meridian::config::Station& station);
  /// The first ask (the fast run).
  ServoAsk start(TaiNs now);
  /// One frame; an ask when the procedure moves on, nothing otherwise.
  std::optional<ServoAsk> frame(const FrameSample& s);
  /// Ends the run early (the servo refused, a timeout): the report says why.
  void abort(const std::string& why);
  bool done() const { return phase_ == Phase::kDone; }
  /// The report (verdict READY / DEGRADED / NOT_READY, tests, diagnosis, message); once done.
  const nlohmann::json& report() const { return report_; }

 private:
  enum class Phase { kFastSettle, kFast, kSlowSettle, kSlow, kDone };
  struct Window {
    std::vector<double> theta[2], tach[2], t;
    std::map<std::string, std::vector<double>> ch;
    std::map<std::string, std::vector<double>> rip;
  };
  void add(Window& w, const FrameSample& s);
  void evaluate();

  meridian::config::Station station_;
  Phase phase_ = Phase::kFastSettle;
  TaiNs phase_start_ = 0;
  double fast_rad_s_, slow_rad_s_;
  double settle_s_ = 3.0, collect_s_ = 4.0, ask_timeout_s_ = 5.0;
  Window fast_, slow_;
  nlohmann::json report_;
  std::string aborted_;
};

}  // namespace meridian::monitor
