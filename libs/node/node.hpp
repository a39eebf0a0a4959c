// The service skeleton every Meridian process stands on: common options (--station --domain --log-level
// --stats, and --clock/--rate-hz where the process has a periodic loop), the station file, the DDS
// participant, the injected loop clock, the process's ServiceState and its loop statistics. A main only
// wires: it builds a node::Main (node/main.hpp), adds its own options and runs its node's loop inside run().
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "config/station.hpp"
#include "dds/catalogue.hpp"
#include "dds/participant.hpp"
#include "node/loop_clock.hpp"
#include "node/realtime.hpp"
#include "node/stop.hpp"
#include "node/waiter.hpp"
#include "time/loop_stats.hpp"

namespace meridian::node {

struct Options {
  std::string binary;  // e.g. "meridian-servo": the name in discovery and in ServiceState
  std::string station_path;
  int domain = -1;  // -1: the station file's
  std::string log_level = "info";
  std::string stats_path;  // loop statistics as JSON, written at exit
  bool lockstep = false;   // --clock sim
  bool time_master =
      false;             // the sim in lockstep: it makes the clock others follow (its own loop clock is real)
  double rate_hz = 0.0;  // --rate-hz; 0: the station's servo rate
  std::string host;      // --host: the station file's host this process runs on ("": by address or name)
  std::string antenna;   // --antenna: in a station of several antennas, the one this process serves
  bool station_wide = false;      // serves the whole station (launcher, discovery server, recorder)
  bool discovery_server = false;  // meridian-discovery: the participant is the host's discovery server
  RealtimeOutcome realtime;  // what --realtime, --lock-memory and --cpus were granted (node/realtime.hpp)
};

/// The participant of a process of `station` (its per-host profile where the station file needs one:
/// discovery servers or interface allow-lists; the host is `host` or found by this machine's address or
/// name). `server`: as that host's discovery server. Sets `*host_out` to the host used ("" when none).
/// Throws when the station needs a host and this machine is none of them. With the station's security on,
/// the participant authenticates as `identity` (default: the process `name` names, without its "@host"),
/// after its credentials were checked (a bad one throws, naming the file and the reason). `antenna`: the
/// antenna's DDS partition, for a process of one antenna (a Node's); "" for a station-wide tool.
std::unique_ptr<meridian::dds::Participant> open_participant(
    const meridian::config::StationFile& station, std::uint32_t domain, const std::string& name,
    const std::string& host, bool server = false, std::string* host_out = nullptr,
    const std::string& identity = "", eprosima::fastdds::dds::DomainParticipantListener* listener = nullptr,
    const std::string& antenna = "");

/// The process's ServiceState on the state class, stamped by the loop clock; repeats are suppressed.
class ServiceStateWriter {
 public:
  /// `host`: the station file's host this process runs on; "" for the machine's host name.
  ServiceStateWriter(meridian::dds::Participant& participant, const std::string& antenna,
                     const std::string& service, const meridian::time::Clock& clock,
                     const std::string& host = "");
  /// Publishes on a change of state or reason (or when `force`). Call on transitions, not every tick.
  void set(meridian::msg::ServiceStateKind state, const std::string& reason, bool force = false);
  meridian::msg::ServiceStateKind state() const { return last_.state(); }
  /// Publishes again when the set of matched inputs changed (called between waits by the node).
  void refresh_inputs();
  /// The clock the stamps come from (it must outlive its use here).
  void set_clock(const meridian::time::Clock& clock) { clock_ = &clock; }
  /// The sample as last published (identity: antenna, service, host, pid, start time).
  const meridian::msg::ServiceState& sample() const { return last_; }
  ~ServiceStateWriter();
  ServiceStateWriter(const ServiceStateWriter&) = delete;
  ServiceStateWriter& operator=(const ServiceStateWriter&) = delete;

 private:
  meridian::dds::Participant& participant_;
  meridian::dds::Writer<meridian::msg::ServiceState> writer_;
  const meridian::time::Clock* clock_;
  meridian::msg::ServiceState last_;
  bool written_ = false;
  // Writes the sample again every kHeartbeat with its heartbeat counted up: the monitor's liveness of a
  // process (DDS liveliness is not used: Fast DDS 2.9 reports a lost writer only with its participant's
  // 5 s lease while any other participant is alive, Fast-DDS issue 4373).
  void beat();
  std::mutex mutex_;  // last_ between set() and the heartbeat thread
  std::condition_variable beat_cv_;
  bool beat_stop_ = false;
  std::thread beat_;

 public:
  static constexpr std::chrono::milliseconds kHeartbeat{500};
};

/// One process of a kind per antenna (the gateway, the servo): watches meridian/system/state for
/// another live instance of the same service and antenna. Of two, the one started earlier keeps the
/// antenna (a tie goes to the smaller host and pid); the other yields: it says why and does nothing
/// that moves the antenna. A stopped or vanished instance (its state sample gone with its writer) no
/// longer counts once it has published STOPPED.
class SingleInstance {
 public:
  SingleInstance(meridian::dds::Participant& participant, const ServiceStateWriter& self);
  ~SingleInstance();
  SingleInstance(const SingleInstance&) = delete;
  SingleInstance& operator=(const SingleInstance&) = delete;
  struct Verdict {
    std::string yield_to;              // an earlier instance: this one must yield ("" when none)
    std::vector<std::string> refused;  // later instances that yield to this one
  };
  /// Reads what arrived since the last call. Cheap; call between waits (not in the periodic path).
  Verdict check();
  /// Start-up: reads until discovery has settled (the writers of meridian/system/state matched to this
  /// reader unchanged for 0.4 s, a sample received from each of them, and at least 0.5 s), at most
  /// `limit`, so that an instance already running is known before anything is written.
  Verdict settle(std::chrono::milliseconds limit = std::chrono::milliseconds(3000));

 private:
  struct Rival {
    std::string who;
    bool earlier = false;
    eprosima::fastdds::dds::InstanceHandle_t writer;
  };
  class Gone;  // DDS listener: writers that unmatched or lost their liveliness
  static std::string describe(const meridian::msg::ServiceState& s);
  meridian::dds::Reader<meridian::msg::ServiceState> reader_;
  const ServiceStateWriter& self_;
  std::unique_ptr<Gone> gone_;
  std::vector<Rival> rivals_;
  std::vector<eprosima::fastdds::dds::InstanceHandle_t> heard_;  // writers a sample came from
};

/// The process's alarm conditions on meridian/alarm (state class, one instance per antenna and code):
/// raised with a severity and text, cleared with a text; the monitor evaluates and latches them.
class AlarmWriter {
 public:
  AlarmWriter(meridian::dds::Participant& participant, std::string antenna, std::string source);
  void set(const std::string& code, bool active, meridian::msg::Severity severity, const std::string& text,
           meridian::time::TaiNs now, meridian::time::TaiNs from = 0, meridian::time::TaiNs to = 0);
  void raise(const std::string& code, meridian::msg::Severity severity, const std::string& text,
             meridian::time::TaiNs now) {
    set(code, true, severity, text, now);
  }
  /// Clears the code if it is raised (nothing is written otherwise). The clear carries the raise's
  /// severity and its time as from_tai_ns (to_tai_ns: now), so that a monitor that missed the raise (the
  /// state class keeps the newest sample of a code) still records both.
  void clear(const std::string& code, const std::string& text, meridian::time::TaiNs now);
  bool active(const std::string& code) const;

 private:
  meridian::dds::Writer<meridian::msg::Alarm> writer_;
  std::string antenna_, source_;
  std::uint64_t seq_ = 0;
  struct Raised {
    std::string code;
    meridian::time::TaiNs at;
    meridian::msg::Severity severity;
  };
  std::vector<Raised> active_;
};

/// Loop statistics: compute time of each iteration and real-time jitter as percentiles, counters of
/// overruns, late inputs, lockstep waits and refused writes; published about once a second on
/// meridian/system/loop_stats and written as JSON at exit.
class LoopStats {
 public:
  LoopStats(meridian::dds::Participant& participant, const std::string& antenna, const std::string& service,
            const LoopClock& clock, bool lockstep);
  /// Around the work of one iteration. Safe in the periodic path.
  void begin() { started_ = std::chrono::steady_clock::now(); }
  void end();
  void late_input() { ++late_inputs_; }
  std::uint64_t late_inputs() const { return late_inputs_; }
  std::uint64_t iterations() const { return iterations_; }
  /// Publishes when a second has passed since the last time (or `force`). Safe in the periodic path.
  void maybe_publish(bool force = false);
  const meridian::time::DurationSamples& compute() const { return compute_; }
  const meridian::time::DurationSamples& jitter() const { return jitter_; }
  /// A figure of the process's own for the exit summary, as a JSON value (e.g. the sim's latency); set
  /// when the loop ends.
  void set_extra(const std::string& key, std::string json_value) {
    for (auto& [k, v] : extras_)
      if (k == key) {
        v = std::move(json_value);
        return;
      }
    extras_.emplace_back(key, std::move(json_value));
  }
  /// {"iterations":..,"compute":{..},"jitter":{..},"overruns":..,...}
  std::string json() const;

 private:
  meridian::dds::Participant& participant_;
  meridian::dds::Writer<meridian::msg::LoopStats> writer_;
  const LoopClock& clock_;
  meridian::msg::LoopStats sample_;
  meridian::time::DurationSamples compute_, jitter_;
  /// Where the percentiles are worked out, allocated and touched here: once a second, and in a run of
  /// days, the summaries allocate nothing and the resident memory does not step when the window fills.
  mutable std::vector<double> scratch_;
  std::chrono::steady_clock::time_point started_{}, published_{};
  std::uint64_t iterations_ = 0, late_inputs_ = 0;
  bool lockstep_;
  std::vector<std::pair<std::string, std::string>> extras_;
};

class Node {
 public:
  /// Loads the station file (refused with file:line:col), creates the participant on the domain (range
  /// checked) and the clock. Throws at start-up.
  explicit Node(const Options& options);
  ~Node();
  Node(const Node&) = delete;
  Node& operator=(const Node&) = delete;

  const Options& options() const { return options_; }
  const meridian::config::StationFile& station_file() const { return station_; }
  const meridian::config::Station& station() const { return station_.station; }
  const std::string& antenna() const { return antenna_; }
  /// The station file's host this process runs on ("" when the station places nothing by host).
  const std::string& host() const { return host_; }
  std::uint32_t domain() const { return participant_->domain(); }
  meridian::dds::Participant& participant() { return *participant_; }
  /// The loop clock: lockstep (--clock sim) or real time at the loop's rate.
  LoopClock& clock() { return *clock_; }
  /// The loop thread's waiter; the clock's reader is on it already.
  Waiter& waiter() { return *waiter_; }
  /// Prepares a waiter of the loop thread's own (one that is not waiter()): it sends this process's stream
  /// samples again to late readers between waits.
  void prepare(Waiter& w) {
    w.set_hook([this] { between_waits(); });
  }
  /// What a loop does between its waits: stream samples again to late readers, the ServiceState again
  /// when its matched inputs changed. Loops that wait on something else than a Waiter call it themselves.
  void between_waits() {
    participant_->resend_to_late_readers();
    if (clock_) clock_->observe();
    if (state_) state_->refresh_inputs();
  }
  /// The sim stamps its ServiceState with its own station time while it runs; the node's clock again
  /// when that time is gone (restore_state_clock, before the sim's clock is destroyed).
  void use_state_clock(const meridian::time::Clock& clock) { state_->set_clock(clock); }
  void restore_state_clock() { state_->set_clock(*clock_); }
  ServiceStateWriter& state() { return *state_; }
  LoopStats& stats() { return *stats_; }
  /// Lockstep: writers matched on meridian/clock (0 in real time).
  std::size_t clock_writers() const { return clock_reader_ ? clock_reader_->matched() : 0; }
  /// The loop's rate: --rate-hz, else the station's servo rate.
  double rate_hz() const;

  /// Writes --stats and logs the summary; called by Main after the loop returns.
  void finish();

  /// The loop of a service driven by one reader's samples (autotrack by the receiver, augment by the track
  /// error, predict by requests): until stop, `idle()` first, then each sample of this antenna through
  /// `handle` (timed in the loop statistics); with nothing to take, a wait on `w` (which must hold the
  /// reader). `idle` must drain every other reader on `w`.
  template <class T, class Idle, class Handle>
  void run_on_samples(Waiter& w, meridian::dds::Reader<T>& reader, Idle idle, Handle handle) {
    T sample;
    while (!stop_requested()) {
      idle();
      bool any = false;
      while (reader.take(sample)) {
        if (sample.antenna() != antenna_) continue;
        any = true;
        handle(sample);
      }
      if (any) {
        stats_->maybe_publish();
      } else {
        w.wait_for(std::chrono::seconds(1));
      }
    }
  }

 private:
  Options options_;
  meridian::config::StationFile station_;
  std::string antenna_;
  std::string host_;
  std::unique_ptr<meridian::dds::Participant> participant_;
  std::optional<meridian::dds::Reader<meridian::msg::ClockTick>> clock_reader_;
  std::unique_ptr<LoopClock> clock_;
  std::unique_ptr<Waiter> waiter_;
  std::unique_ptr<ServiceStateWriter> state_;
  std::unique_ptr<LoopStats> stats_;
};

}  // namespace meridian::node
