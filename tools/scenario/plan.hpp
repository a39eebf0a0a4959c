// A scenario file read and checked before anything starts: every command resolved to what it will send,
// every target with its files read in, every error at file:line:col. Pure (no DDS, no processes).
#pragma once
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "config/station.hpp"
#include "pointingPubSubTypes.h"
#include "scenario.pb.h"
#include "servoPubSubTypes.h"
#include "time/tai.hpp"

namespace meridian::scenario {

/// What a timeline entry does, resolved.
struct Event {
  double at_s = 0.0;
  std::string label;  // starts a segment when not empty
  std::optional<meridian::msg::ServoMode> mode;
  std::array<double, 2> mode_value_rad{0.0, 0.0};  // MANUAL_POSITION rad, MANUAL_RATE rad/s
  std::string kill, restart;                       // process names
  std::optional<Target> retarget;
  std::optional<double> retarget_from_s, retarget_to_s;  // its predict span (default: the scenario's)
  std::optional<meridian::msg::PointingAction> pointing;
  std::array<double, 2> pointing_value{0.0, 0.0};   // s, rad, or (rad/s, rad)
  std::optional<meridian::msg::ServoMode> acquire;  // then mode: MODE_AUTOTRACK or MODE_AUGMENT
  std::array<double, 2> scan{0.0, 0.0};             // acquisition scan (rad/s, rad); 0 = the station's
  /// Kills, restarts and retargets act on the station itself (not through a scheduled command): in
  /// lockstep the sim is held at this time while they happen.
  bool readiness = false;  // the monitor's readiness verification
  bool acts_on_station() const {
    return !kill.empty() || !restart.empty() || retarget.has_value() || readiness;
  }
};

/// A fault injected into the sim's plant at a scenario time (scenario.proto Fault).
struct FaultEvent {
  double at_s = 0.0;
  int axis = 0;  // 1, 2; 0 the plant
  std::string parameter;
  std::optional<double> factor, value;
};

struct Plan {
  Scenario scenario;
  std::string path;  // the scenario file
  std::string name;
  meridian::config::StationFile station;
  bool lockstep = true;
  double rate_hz = 20.0;
  std::string epoch_utc;  // scenario time 0 (lockstep; real time: set at start)
  meridian::time::TaiNs epoch_tai = 0;
  std::optional<Target> target;    // tracked target, files read in
  std::vector<Event> timeline;     // in time order
  std::vector<FaultEvent> faults;  // in time order
  bool receiver = false;           // autotrack and augment are needed
  std::string track_mode;          // what "TRACK" entries stand for in this run ("" if none)
  std::string augment_method;      // "filter" (AUGMENT), "estimator" (AUGMENT_ESTIMATOR); "" the station's
  std::vector<std::string> compare_modes;
};

/// Process names a scenario may kill or restart.
const std::vector<std::string>& station_processes();

/// Reads and checks a scenario. `track_mode` replaces the timeline's "TRACK" entries (compare runs).
/// Throws meridian::config::ConfigError "file:line:col: field: reason".
Plan load_plan(const std::string& path, const std::string& track_mode = "");

/// Resolves a path written in a scenario: absolute, or searched from `base` upwards (the scenario's
/// folder, then the repository root).
std::string resolve_path(const std::string& path, const std::string& base);

}  // namespace meridian::scenario
