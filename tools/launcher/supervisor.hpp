// The per-host launcher's decisions, apart from processes and DDS so that they can be tested: which host
// of the station file this machine is, what it starts there, and when a process that ended is started
// again (back-off doubling from supervision.restart_min_s to restart_max_s; crash_loop_exits ends within
// crash_loop_window_s stop the restarts), and when a process that is alive but silent is frozen.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "config.pb.h"
#include "config/deployment.hpp"

namespace meridian::launcher {

using meridian::config::local_ipv4_addresses;
using meridian::config::pick_host;

/// One process to start: its binary's name and its command line after the executable.
struct Planned {
  std::string process;
  std::vector<std::string> args;
  std::string antenna;  // in a station of several antennas, the one it serves ("": the whole station)
  /// Its name on this host, unique there (log file, alarms, unit): "meridian-servo", "meridian-servo.east".
  std::string name() const { return antenna.empty() ? process : process + "." + antenna; }
};
/// The processes placed on `host`, in start order (a station of several antennas: antenna by antenna, in
/// the order the station file declares them, within each process), each with --station, --domain, --host,
/// --antenna where the station has several, --clock real for the loops that take it, then the
/// placement's own arguments.
std::vector<Planned> plan_host(const meridian::config::Station& station, const std::string& host,
                               const std::string& station_path, unsigned domain);

/// The heartbeat watchdog of one process (supervision.watchdog_s), on the launcher's monotonic clock: armed
/// by the first ServiceState heard from the running instance (a process that never comes up is the exit
/// path's to judge), frozen once silent for the timeout since the last one.
class Watchdog {
 public:
  explicit Watchdog(double timeout_s) : timeout_(timeout_s) {}
  /// A new instance started: not judged until it is heard.
  void started() { heard_.reset(); }
  void heard(double now) { heard_ = now; }
  bool armed() const { return heard_.has_value(); }
  bool frozen(double now) const { return timeout_ > 0 && heard_ && now - *heard_ >= timeout_; }
  /// Seconds since the last heartbeat (0 before the first).
  double silent_s(double now) const { return heard_ ? now - *heard_ : 0.0; }

 private:
  double timeout_;
  std::optional<double> heard_;
};

/// The restart policy of one process, on the launcher's monotonic clock (seconds).
class RestartPolicy {
 public:
  explicit RestartPolicy(const meridian::config::Supervision& s) : s_(s) {}
  /// The process ended at `now`, having started at `started`. Returns when to start it again, or nothing
  /// when it is in a crash loop (the restarts stop until reset()).
  std::optional<double> ended(double started, double now);
  /// The process ended asking to be started afresh (node::kExitRestart, 75: it was stopped beyond its DDS
  /// lease). Not a crash: started again after restart_min_s, neither counted toward a crash loop nor
  /// lengthening the back-off.
  double afresh(double now) const { return now + s_.restart_min_s(); }
  /// A crash loop's text: "N exits within W s".
  std::string why() const;
  bool looping() const { return looping_; }
  /// The operator's restart: forget the history.
  void reset();
  double delay() const { return delay_; }

 private:
  meridian::config::Supervision s_;
  std::vector<double> exits_;
  double delay_ = 0;
  bool looping_ = false;
};

/// The stream inputs (control and telemetry topics, docs/topics.md) that `service` reads and lacks: each
/// one not in `inputs` (its ServiceState's topics with a matched writer) that a process of
/// `live_writers` writes. Only the station's service loops are judged, as readers and as writers, and
/// the lockstep clock is not (a deployed station runs in real time).
std::vector<std::string> unmatched_inputs(const std::string& service, const std::vector<std::string>& inputs,
                                          const std::vector<std::string>& live_writers);

/// With DDS Security, Fast DDS 2.9.1 now and then never delivers one pair's endpoint discovery between
/// participants (docs/security.md): a process then runs with an input whose writer is alive and never
/// matched. A new participant is discovered afresh, so the cure is to start the reader again. The
/// judgement for one process, on the launcher's monotonic clock: an instance lacking an input for
/// `after_s` on end is started again, `tries` times at most until it has had every input once.
class StartRepair {
 public:
  explicit StartRepair(double after_s = 10.0, int tries = 3) : after_(after_s), tries_(tries) {}
  /// The instance is judged at `now`: whether it lacks an input. True when it is to be started again.
  bool judge(double now, bool lacking);
  /// A new instance started (by the repair or otherwise): judged afresh.
  void started() { since_.reset(); }
  /// The repairs so far since the process last had every input.
  int repairs() const { return done_; }
  /// Every try spent and the instance still lacking an input `after_s` after the last judged start: the
  /// repair cannot cure it, and the operator is to be told (launch.unmatched.<service>).
  bool exhausted(double now) const { return done_ >= tries_ && since_ && now - *since_ >= after_; }
  double after_s() const { return after_; }
  int tries() const { return tries_; }

 private:
  double after_;
  int tries_;
  int done_ = 0;
  std::optional<double> since_;  // lacking since
};

}  // namespace meridian::launcher
