#include "monitor_node.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <deque>
#include <map>
#include <mutex>
#include <set>

#include "alarm_book.hpp"
#include "alarm_store.hpp"
#include "clock_offsets.hpp"
#include "dds/ack.hpp"
#include "diag/burst_analysis.hpp"
#include "idl_json.hpp"
#include "readiness.hpp"
#include "rules.hpp"

namespace meridian::monitor {

using namespace std::chrono_literals;
namespace msg = meridian::msg;
namespace topic = meridian::dds::topic;
namespace fields = meridian::dds::fields;
namespace fdds = eprosima::fastdds::dds;
using meridian::time::seconds;

namespace {

/// Writers of meridian/system/state that unmatched (from DDS's thread).
class StateWriters : public fdds::DataReaderListener {
 public:
  void on_subscription_matched(fdds::DataReader*, const fdds::SubscriptionMatchedStatus& st) override {
    if (st.current_count_change < 0) add(st.last_publication_handle);
  }
  std::vector<fdds::InstanceHandle_t> take() {
    std::lock_guard lock(mutex_);
    return std::exchange(gone_, {});
  }

 private:
  void add(const fdds::InstanceHandle_t& h) {
    std::lock_guard lock(mutex_);
    gone_.push_back(h);
  }
  std::mutex mutex_;
  std::vector<fdds::InstanceHandle_t> gone_;
};

msg::Severity wire(Severity s) { return static_cast<msg::Severity>(static_cast<int>(s)); }
Severity core(msg::Severity s) {
  const int v = static_cast<int>(s);
  return v >= 0 && v <= 3 ? static_cast<Severity>(v) : Severity::kCritical;
}

/// The axis an alarm code names by its last part ("hyd.supply_low.2": 2); 0 for a station-wide one.
int axis_of_code(const std::string& code) {
  const auto dot = code.rfind('.');
  if (dot == std::string::npos) return 0;
  const std::string tail = code.substr(dot + 1);
  return tail == "1" ? 1 : tail == "2" ? 2 : 0;
}

const std::vector<std::string> kDefaultExpected = {"meridian-gateway", "meridian-servo", "meridian-predict",
                                                   "meridian-pointing"};

}  // namespace

struct MonitorNode::Impl {
  meridian::node::Node& node;
  std::string antenna;
  AlarmBook book;
  Rules rules;
  AlarmStore store;
  meridian::dds::Reader<msg::Alarm> conditions;
  meridian::dds::Reader<msg::Health> health;
  meridian::dds::Reader<msg::Encoder> encoder;
  meridian::dds::Reader<msg::Receiver> receiver;
  meridian::dds::Reader<msg::ServiceState> states;
  meridian::dds::Reader<msg::LoopStats> loops;
  meridian::dds::Reader<msg::ServoStatus> servo_status;
  meridian::dds::Reader<msg::CommandAck> servo_acks;
  meridian::dds::Reader<msg::MonitorRequest> requests;
  meridian::dds::Writer<msg::AlarmState> alarm_writer;
  meridian::dds::Writer<msg::StationReadiness> readiness_writer;
  meridian::dds::Writer<msg::ModeCommand> servo_mode;
  meridian::dds::Writer<msg::BurstRequest> burst_requests;
  meridian::dds::Reader<msg::RawBurst> bursts;
  meridian::dds::Writer<msg::MonitorPace> pace_writer;
  msg::MonitorPace pace;  // lockstep: the newest frame judged; written when it moves or the run changes
  TaiNs paced_to = 0;
  /// A stream's samples taken and the ones its writer's seq says never came (a new writer starts again).
  struct SeqGaps {
    std::uint64_t last = 0, taken = 0, missed = 0, first_missed = 0;
    void take(std::uint64_t seq) {
      ++taken;
      if (last != 0 && seq > last + 1) {
        missed += seq - last - 1;
        if (first_missed == 0) first_missed = last + 1;
      }
      last = seq;
    }
    std::string text() const {
      return std::to_string(taken) + " (" + std::to_string(missed) + " not received" +
             (missed ? ", the first seq " + std::to_string(first_missed) : std::string()) + ")";
    }
  };
  SeqGaps health_seen, status_seen;
  std::uint64_t health_lost = 0;  // lockstep: frames whose health sample never came, paced past
  TaiNs next_burst = 0;
  std::uint64_t burst_seq = 0;
  std::map<std::uint64_t, std::string> bursts_asked;      // request seq -> channel
  std::map<std::uint64_t, std::string> recordings_asked;  // request seq -> the readiness run's key
  std::map<std::string, ChannelReading> from_bursts;      // the newest burst figures, by channel
  meridian::dds::AckWriter acks;
  meridian::node::Waiter waiter;
  StateWriters writers_listener;
  std::uint64_t alarm_seq = 0, readiness_seq = 0, mode_seq = 0;
  std::uint64_t sent_seq = 0;  // the newest mode command written

  // What the monitor knows of the station.
  struct Service {
    msg::ServiceState last;
    bool lost = false;
    fdds::InstanceHandle_t writer;
    std::chrono::steady_clock::time_point heard;  // the newest sample (heartbeats every 0.5 s)
  };
  std::map<std::string, Service> services;
  std::string gateway_fault;  // the gateway's reason at its last FAULT, until its link is up again  // by
                              // service name, this antenna
  msg::Health last_health;
  bool have_health = false;
  msg::Encoder last_encoder;
  bool have_encoder = false;
  msg::ServoStatus last_status;
  bool have_status = false;
  double servo_period_s = 0.05;
  struct PendingAction {
    std::vector<std::string> codes;
    msg::ServoMode mode;
    TaiNs deadline;
  };
  std::map<std::uint64_t, PendingAction> pending_actions;  // by command seq
  std::optional<ReadinessRun> readiness_run;
  std::deque<msg::Encoder> recent_encoders;  // the last frames', to pair with their health samples
  std::deque<msg::Receiver> recent_receivers;
  std::deque<msg::ServoStatus> recent_status;  // the servo's last, to pair a frame with the mode of its tick
  std::deque<msg::Health> pending_health;      // a running verification's samples waiting for their encoder
  std::uint64_t readiness_seq_asked = 0;       // the request the run answers
  std::uint64_t readiness_asks_from = 0;       // the run's first mode command's seq
  TaiNs readiness_from = 0;                    // the run takes the frames stamped after this
  bool readiness_heard = false;                // the servo has answered one of the run's mode commands
  std::string last_report;                     // JSON of the last readiness verification
  TaiNs first_seen = 0;
  std::chrono::steady_clock::time_point started = std::chrono::steady_clock::now();
  bool initialized = false;
  std::vector<std::string> expected;
  double synchro_tolerance_rad;
  double link_timeout_s;
  double liveness_s;
  // Hosts' clocks against the hardware's (real time only), judged once a second.
  ClockOffsets clock_offsets;
  std::chrono::steady_clock::time_point offsets_judged{};
  std::set<std::string> offset_hosts;  // hosts whose alarm was evaluated (to clear when they go quiet)

  Impl(meridian::node::Node& n, const MonitorOptions& o)
      : node(n),
        antenna(n.antenna()),
        rules(n.station()),
        store(o.database.empty() ? n.station().monitor().database() : o.database),
        conditions(n.participant().reader<topic::Alarm>()),
        health(n.participant().reader<topic::Health>(meridian::dds::ReaderDepth::kRecord)),
        encoder(n.participant().reader<topic::Encoder>(meridian::dds::ReaderDepth::kRecord)),
        receiver(n.participant().reader<topic::Receiver>(meridian::dds::ReaderDepth::kRecord)),
        states(n.participant().reader<topic::ServiceState>()),
        loops(n.participant().reader<topic::LoopStats>()),
        servo_status(n.participant().reader<topic::ServoStatus>()),
        servo_acks(n.participant().reader<topic::ServoAck>()),
        requests(n.participant().reader<topic::MonitorRequest>()),
        alarm_writer(n.participant().writer<topic::AlarmState>()),
        readiness_writer(n.participant().writer<topic::StationReadiness>()),
        servo_mode(n.participant().writer<topic::ServoMode>()),
        burst_requests(n.participant().writer<topic::BurstRequest>()),
        bursts(n.participant().reader<topic::Burst>()),
        pace_writer(n.participant().writer<topic::MonitorPace>()),
        acks(meridian::dds::AckWriter::make<topic::MonitorAck, topic::MonitorRequest>(n.participant(),
                                                                                      n.antenna())) {
    const auto& m = n.station().monitor();
    // Up for READY: the station file's list; else every process it places (the monitor itself and the sim
    // aside); else the tracking chain.
    for (const auto& s : m.expected_service()) expected.push_back(s);
    if (expected.empty())
      for (const auto& pl : n.station().placement())
        if (pl.process() != "meridian-monitor" && pl.process() != "meridian-sim" &&
            std::find(expected.begin(), expected.end(), pl.process()) == expected.end())
          expected.push_back(pl.process());
    if (expected.empty()) expected = kDefaultExpected;
    synchro_tolerance_rad = m.synchro_tolerance_deg() * meridian::config::kDegToRad;
    link_timeout_s = m.link_timeout_s();
    liveness_s = m.liveness_s();
    servo_period_s = 1.0 / n.station().servo().rate_hz();
    states.raw()->set_listener(&writers_listener, fdds::StatusMask::subscription_matched());
    n.prepare(waiter);
    waiter.add(conditions)
        .add(health)
        .add(encoder)
        .add(states)
        .add(loops)
        .add(servo_status)
        .add(servo_acks)
        .add(requests);
    // A restarted monitor: every record as the database had it, published again.
    const auto loaded = store.load(antenna);
    for (const auto& r : loaded) {
      book.restore(r);
      publish(r);
    }
    const auto active = std::count_if(loaded.begin(), loaded.end(), [](const Record& r) { return r.active; });
    spdlog::info("meridian-monitor: database {}: {} alarm records ({} active), {} history rows", store.path(),
                 loaded.size(), active, store.history_rows());
  }

  bool marked_running = false;
  std::chrono::steady_clock::time_point last_judged{}, stall_grace_until{};

  ~Impl() {
    if (states.raw()) states.raw()->set_listener(nullptr);
  }

  TaiNs now() const { return node.clock().now(); }

  void publish(const Record& r) {
    msg::AlarmState a;
    a.antenna(antenna);
    a.code(r.code);
    a.tai_ns(r.changed);
    a.seq(++alarm_seq);
    a.component(r.component);
    a.phase(static_cast<msg::AlarmPhase>(static_cast<int>(r.phase)));
    a.active(r.active);
    a.severity(wire(r.severity));
    a.highest(wire(r.highest));
    a.text(r.text);
    a.source(r.source);
    a.raised_tai_ns(r.raised);
    a.cleared_tai_ns(r.cleared);
    a.raises(r.raises);
    a.acknowledged_by(r.acknowledged_by);
    a.acknowledged_tai_ns(r.acknowledged);
    a.muted_until_tai_ns(r.muted_until);
    a.muted_by(r.muted_by);
    a.mute_why(r.mute_why);
    a.action(static_cast<msg::SafetyAction>(static_cast<int>(r.action)));
    a.action_result(r.action_result);
    alarm_writer.write(a);
  }

  /// 2.1/2.2 on raw bursts: every monitor.burst_period_s of station time, 300 samples at 12 kHz of the
  /// mains and of each DC supply, from the stamp of the frame that made one due (so the same in every
  /// lockstep run, whenever the ask arrives).
  void ask_bursts(TaiNs t) {
    const double period = node.station().monitor().burst_period_s();
    if (period <= 0 || !have_health || t < next_burst) return;
    next_burst = t + meridian::time::nanoseconds(period);
    for (const char* channel : {"ac_mains", "dc_28v", "dc_p15v", "dc_n15v"}) {
      msg::BurstRequest r;
      r.antenna(antenna);
      r.tai_ns(t);
      burst_seq = std::max<std::uint64_t>(burst_seq + 1, static_cast<std::uint64_t>(std::max<TaiNs>(t, 0)));
      r.seq(burst_seq);
      r.channel(channel);
      r.rate_hz(12000);
      r.count(300);
      r.start_tai_ns(t);
      bursts_asked[burst_seq] = channel;
      burst_requests.write(r);
    }
    while (bursts_asked.size() > 64) bursts_asked.erase(bursts_asked.begin());
  }

  void take_bursts() {
    msg::RawBurst b;
    while (bursts.take(b)) {
      if (b.antenna() == antenna) {
        if (const auto r = recordings_asked.find(b.request_seq()); r != recordings_asked.end()) {
          if (readiness_run) {
            Recorded got;
            got.first = b.first_tai_ns();
            got.rate_hz = b.rate_hz();
            got.samples.assign(b.samples().begin(), b.samples().end());
            got.error = b.error();
            if (!got.error.empty()) spdlog::warn("recording {} refused: {}", r->second, got.error);
            readiness_run->recorded(r->second, std::move(got));
          }
          recordings_asked.erase(r);
          continue;
        }
      }
      const auto it = bursts_asked.find(b.request_seq());
      if (b.antenna() != antenna || it == bursts_asked.end()) continue;  // not one of ours
      bursts_asked.erase(it);
      if (!b.error().empty()) {
        spdlog::warn("burst of {} refused: {}", b.channel(), b.error());
        continue;
      }
      const std::vector<double> v(b.samples().begin(), b.samples().end());
      if (b.channel() == "ac_mains") {
        const auto ac = meridian::diag::ac_figures(v, b.rate_hz());
        if (!ac.valid) {
          spdlog::warn("burst of ac_mains: {}", ac.why);
          continue;
        }
        if (!from_bursts.count("ac_mains"))
          spdlog::info("mains from bursts (2.1): {:.2f} V rms, {:.3f} Hz", ac.v_rms, ac.frequency_hz);
        from_bursts["ac_mains"] = {"ac_mains", ac.v_rms, 0.0};
        from_bursts["ac_mains_freq"] = {"ac_mains_freq", ac.frequency_hz, 0.0};
      } else {
        const auto dc = meridian::diag::dc_figures(v);
        from_bursts[b.channel()] = {b.channel(), dc.mean, dc.ripple_rms};
      }
    }
  }

  /// The high-rate recordings a readiness run asks for (2.5, 2.6).
  void ask_recordings(TaiNs t) {
    for (const auto& a : readiness_run->take_record_asks()) {
      msg::BurstRequest r;
      r.antenna(antenna);
      r.tai_ns(t);
      burst_seq = std::max<std::uint64_t>(burst_seq + 1, static_cast<std::uint64_t>(std::max<TaiNs>(t, 0)));
      r.seq(burst_seq);
      r.channel(a.channel);
      r.rate_hz(a.rate_hz);
      r.count(a.count);
      r.start_tai_ns(a.start);
      recordings_asked[burst_seq] = a.key;
      burst_requests.write(r);
    }
    while (recordings_asked.size() > 64) recordings_asked.erase(recordings_asked.begin());
  }

  /// A servo mode command of this monitor's, stamped and numbered: the seq is the station time in ns, made
  /// strictly increasing, so that it stays unique across monitor restarts.
  msg::ModeCommand mode_command() {
    msg::ModeCommand c;
    c.antenna(antenna);
    c.tai_ns(now());
    mode_seq = std::max<std::uint64_t>(mode_seq + 1, static_cast<std::uint64_t>(std::max<TaiNs>(now(), 0)));
    c.seq(mode_seq);
    return c;
  }

  /// The safety actions of the alarms raised in this pass, as one servo command (STOW over STANDBY): two
  /// commands in one servo tick would supersede each other. In lockstep, one command per frame that raised
  /// alarms, each taking effect at the first tick after its frame (`at_tai_ns` = the frame's stamp + 1 ns):
  /// the servo waits at each tick for the pace of the frame before it, so the brake comes at the same tick
  /// in every run, however early or late this monitor judged the frame.
  void ask_actions() {
    auto asked = book.take_actions();
    if (asked.empty()) return;
    const bool lockstep = node.clock().lockstep();
    if (lockstep)
      std::stable_sort(asked.begin(), asked.end(),
                       [](const ActionRequest& a, const ActionRequest& b) { return a.raised < b.raised; });
    Action strongest_of_all = Action::kNone;
    std::string all;
    for (std::size_t from = 0; from < asked.size();) {
      std::size_t to = from + 1;
      while (to < asked.size() && (!lockstep || asked[to].raised == asked[from].raised)) ++to;
      Action strongest = Action::kNone;
      std::vector<std::string> codes;
      for (std::size_t i = from; i < to; ++i) {
        strongest = std::max(strongest, asked[i].action);
        codes.push_back(asked[i].code);
      }
      send_action(codes, strongest, lockstep ? asked[from].raised + 1 : 0);
      strongest_of_all = std::max(strongest_of_all, strongest);
      for (const auto& code : codes) all += (all.empty() ? "" : ", ") + code;
      from = to;
    }
    // A readiness verification stops here: the antenna is the safety action's now, whatever mode its
    // phase had it in (in STANDBY already, the run would otherwise drive on after the alarm).
    if (readiness_run) {
      // The frames the run has not taken yet (those waiting for the servo's status) go in first, their
      // asks dropped: the figures of a stopped run, the supply pressure first, reach up to the alarm.
      feed_readiness(/*flush=*/true);
      if (readiness_run) {
        readiness_run->abort("alarm " + all + " asked the servo for " + action_name(strongest_of_all) +
                             " (its safety action)");
        finish_readiness();
      }
    }
  }

  /// One safety command for the alarms `codes`, at station time `at` (0: at once).
  void send_action(const std::vector<std::string>& codes, Action action, TaiNs at) {
    msg::ModeCommand c = mode_command();
    c.mode(action == Action::kStow ? msg::MODE_STOW : msg::MODE_STANDBY);
    c.at_tai_ns(at);
    std::string list;
    for (const auto& code : codes) list += (list.empty() ? "" : ", ") + code;
    c.source("meridian-monitor (" + list + ")");
    const bool sent = write_mode(c);
    const std::string what = std::string("asked the servo for ") + action_name(action);
    spdlog::warn("alarm {}: {}", list, what);
    for (const auto& code : codes) {
      if (!sent) {
        book.action_result(code, what + ": DDS refused the command", now());
        failed_action(code, "DDS refused the command");
      } else {
        book.action_result(code, what + ": waiting for its answer", now());
      }
    }
    if (sent) pending_actions[mode_seq] = {codes, c.mode(), now() + meridian::time::nanoseconds(2.0)};
  }

  /// Writes a mode command; the pace counts only the commands written (the servo waits for that seq).
  bool write_mode(msg::ModeCommand& c) {
    if (!servo_mode.write(c)) return false;
    sent_seq = c.seq();
    return true;
  }

  void failed_action(const std::string& code, const std::string& why) {
    book.report("monitor.action_failed", true, Severity::kCritical,
                "the safety action of " + code + " was not carried out (" + why +
                    "): " + find_rule("monitor.action_failed")->text,
                "meridian-monitor", now());
  }

  void take_servo_acks() {
    msg::CommandAck a;
    while (servo_acks.take(a)) {
      if (readiness_run && a.command_topic() == topic::ServoMode::name &&
          a.command_seq() >= readiness_asks_from)
        readiness_heard = true;
      const auto it = pending_actions.find(a.command_seq());
      if (it == pending_actions.end()) continue;
      const std::string result = std::string("servo ") + msg::to_string(a.status()) + ": " + a.reason();
      for (const auto& code : it->second.codes) book.action_result(code, result, now());
      if (a.status() == msg::ACK_REJECTED || a.status() == msg::ACK_SUPERSEDED) {
        for (const auto& code : it->second.codes) failed_action(code, result);
        pending_actions.erase(it);
      } else if (a.status() == msg::ACK_DONE) {
        spdlog::info("safety action: {}", result);
        if (book.active("monitor.action_failed"))
          book.report("monitor.action_failed", false, Severity::kCritical, "the safety action is done",
                      "meridian-monitor", now());
        pending_actions.erase(it);
      }
    }
    for (auto it = pending_actions.begin(); it != pending_actions.end();) {
      if (now() >= it->second.deadline) {
        for (const auto& code : it->second.codes) {
          book.action_result(code, "no answer from the servo within 2 s", now());
          failed_action(code, "no answer from the servo within 2 s");
        }
        it = pending_actions.erase(it);
      } else {
        ++it;
      }
    }
  }

  void take_requests() {
    msg::MonitorRequest r;
    while (requests.take(r)) {
      if (r.antenna() != antenna) {
        acks.send(now(), r.seq(), msg::ACK_REJECTED,
                  "request for antenna " + fields::quoted(r.antenna()) + ", this monitor watches '" +
                      antenna + "'");
        continue;
      }
      if (const std::string why =
              fields::first_of(fields::too_long("code", r.code()), fields::too_long("user", r.user()),
                               fields::too_long("why", r.why(), 4 * fields::kMaxName));
          !why.empty()) {
        acks.send(now(), r.seq(), msg::ACK_REJECTED, why);
        continue;
      }
      std::optional<std::string> refused;
      std::string done;
      switch (r.kind()) {
        case msg::MONITOR_ACK:
          refused = book.acknowledge(r.code(), r.user(), now());
          done = "acknowledged " + r.code() + " by " + r.user();
          break;
        case msg::MONITOR_MUTE:
          refused = book.mute(r.code(), r.user(), r.why(), r.duration_s(), now());
          done = "muted " + r.code() + " by " + r.user();
          break;
        case msg::MONITOR_UNMUTE:
          refused = book.unmute(r.code(), r.user(), now());
          done = "unmuted " + r.code() + " by " + r.user();
          break;
        case msg::MONITOR_INITIALIZE:
          done = initialize("asked by " + (r.user().empty() ? std::string("the operator") : r.user()));
          break;
        case msg::MONITOR_READINESS:
          if (const auto why = start_readiness(r)) {
            refused = why;
          } else {
            acks.send(now(), r.seq(), msg::ACK_ACCEPTED,
                      "readiness verification started: the monitor has the antenna");
            continue;  // DONE when the report is out
          }
          break;
        default:
          refused =
              "request kind " + std::to_string(static_cast<int>(r.kind())) + " is not a monitor request";
      }
      if (refused) {
        spdlog::warn("request {}: refused: {}", r.seq(), *refused);
        acks.send(now(), r.seq(), msg::ACK_REJECTED, *refused);
      } else {
        spdlog::info("request {}: {}", r.seq(), done);
        acks.send(now(), r.seq(), msg::ACK_DONE, done);
      }
    }
  }

  void take_conditions() {
    msg::Alarm a;
    while (conditions.take(a)) {
      if (a.antenna() != antenna) continue;
      // A clear of a condition this monitor never heard raised (raised and cleared while the monitor was
      // cut off or down: the state class keeps only the newest sample of a code): the clear says when it
      // was raised (from_tai_ns) and how severe, so the history keeps both.
      const auto known = book.records().find(a.code());
      const bool heard =
          known != book.records().end() && (known->second.active || known->second.cleared >= a.tai_ns() ||
                                            known->second.raised >= a.from_tai_ns());
      if (!a.active() && a.from_tai_ns() > 0 && !heard)
        book.report(a.code(), true, core(a.severity()),
                    a.text() + " (raised at " + meridian::time::iso_utc(a.from_tai_ns()) +
                        " while the monitor did not hear it)",
                    a.source(), a.from_tai_ns());
      // At the service's own stamp (station time, so exact in lockstep); now when it has none.
      book.report(a.code(), a.active(), core(a.severity()), a.text(), a.source(),
                  a.tai_ns() ? a.tai_ns() : now());
    }
  }

  /// What the gateway said of the hardware link at its last FAULT, until the link is up again.
  std::string gateway_reason() const { return gateway_fault; }

  bool alive(const std::string& service) const {
    const auto it = services.find(service);
    return it != services.end() && !it->second.lost && it->second.last.state() != msg::SERVICE_STOPPED;
  }

  void take_states() {
    msg::ServiceState s;
    fdds::InstanceHandle_t writer;
    const auto& me = node.state().sample();
    while (states.take(s, writer)) {
      if (s.antenna() != antenna || s.service() == me.service()) continue;
      auto& known = services[s.service()];
      const bool restarted =
          known.last.pid() != 0 && (known.last.pid() != s.pid() || known.last.host() != s.host());
      if (restarted && known.last.state() != msg::SERVICE_STOPPED) {
        // Ended without its goodbye and already back (a supervisor's restart is often quicker than the
        // lost rule): raised and cleared at once, so it stays latched for the operator.
        const std::string code = "service." + short_name(s.service()) + ".restarted";
        const std::string text = fmt::format(
            "{} ended without stopping (pid {} on {}) and runs again (pid {} on {}). {}", s.service(),
            known.last.pid(), known.last.host(), s.pid(), s.host(), find_rule("service.x.restarted")->text);
        spdlog::warn("{}", text);
        book.observe(code, true, Severity::kWarning, text, now());
        book.observe(code, false, Severity::kWarning, "", now());
      }
      if (restarted) {
        // The conditions the old process reported die with it: the new one reports its own.
        for (const auto& [code, r] : book.records()) {
          if (r.active && r.source == s.service())
            book.report(code, false, r.severity, "cleared: the reporting process restarted", s.service(),
                        now());
        }
      }
      if (!node.clock().lockstep())
        clock_offsets.host_sample(s.host(), s.host_tai_ns(), meridian::time::RealClock().now());
      if (s.service() == "meridian-gateway") {
        if (s.state() == msg::SERVICE_FAULT) gateway_fault = fields::bounded(s.reason());
        if (s.state() == msg::SERVICE_ENABLED) gateway_fault.clear();
      }
      known.last = s;
      known.writer = writer;
      known.heard = std::chrono::steady_clock::now();
      known.lost = false;
      book.observe("service." + short_name(s.service()) + ".lost", false, Severity::kSerious, "", now());
    }
    // Gone: its writer unmatched (the participant's lease, 5 s), or silent beyond monitor.liveness_s
    // (real time: a process is alive or not whatever the station clock does).
    auto gone = writers_listener.take();
    const auto wall = std::chrono::steady_clock::now();
    // The monitor itself stalled (frozen, starved of the CPU): whoever it did not hear meanwhile, and any
    // writer its own participant gave up on meanwhile, proves nothing. For liveness_s and one participant
    // announcement (1 s: the dropped writers are found again) after such a gap, silence counts from the
    // resume and no unmatched writer is judged; a service really gone is lost after that.
    if (last_judged.time_since_epoch().count() != 0 &&
        std::chrono::duration<double>(wall - last_judged).count() > 0.5 * liveness_s) {
      spdlog::warn("the monitor did not run for {:.1f} s: liveness judged again from now",
                   std::chrono::duration<double>(wall - last_judged).count());
      for (auto& [name, known] : services) known.heard = std::max(known.heard, wall);
      stall_grace_until = wall + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                     std::chrono::duration<double>(liveness_s + 1.0));
    }
    last_judged = wall;
    if (wall < stall_grace_until) gone.clear();
    for (auto& [name, known] : services) {
      if (known.lost || known.last.state() == msg::SERVICE_STOPPED) continue;  // a STOPPED one said goodbye
      const double silent_s = std::chrono::duration<double>(wall - known.heard).count();
      const bool unmatched = std::find(gone.begin(), gone.end(), known.writer) != gone.end();
      if (!unmatched && silent_s <= liveness_s) continue;
      known.lost = true;
      const std::string text =
          fmt::format("{} (pid {} on {}) is gone: {}. {}", name, known.last.pid(), known.last.host(),
                      unmatched ? "its participant left" : fmt::format("silent for {:.1f} s", silent_s),
                      find_rule("service.x.lost")->text);
      spdlog::error("{}", text);
      book.observe("service." + short_name(name) + ".lost", true, Severity::kSerious, text, now());
    }
  }

  /// time.clock_offset.<host>: each host's clock against the hardware's stamps, with a band (raised beyond
  /// the bound, cleared within 80 % of it) on top of the rule's debounce and clear times.
  void judge_clock_offsets() {
    if (node.clock().lockstep()) return;
    const auto wall = std::chrono::steady_clock::now();
    if (wall - offsets_judged < std::chrono::seconds(1)) return;
    offsets_judged = wall;
    const TaiNs mine = meridian::time::RealClock().now();  // the monitor's own host: no latency
    clock_offsets.host_sample(node.state().sample().host(), mine, mine);
    const double bound = node.station().monitor().clock_offset_max_s();
    for (const auto& [host, off] : clock_offsets.offsets()) {
      const std::string code = "time.clock_offset." + host;
      const bool holds = std::fabs(off) > (book.active(code) ? 0.8 * bound : bound);
      offset_hosts.insert(host);
      book.observe(code, holds, Severity::kSerious,
                   fmt::format("the clock of host {} is {:+.3f} s off the hardware's stamps (bound {:.3f} s, "
                               "monitor.clock_offset_max_s): {}",
                               host, off, bound, find_rule("time.clock_offset.*")->text),
                   now());
    }
  }

  static std::string short_name(const std::string& service) {
    return service.starts_with("meridian-") ? service.substr(9) : service;
  }

  /// Observations at `t` (a sample's stamp), or now.
  void observe(const std::vector<Observation>& obs, TaiNs t = 0) {
    if (t == 0) t = now();
    for (const auto& o : obs) book.observe(o.code, o.holds, o.severity, o.text, t, o.debounce_s, o.clear_s);
  }

  // Health and encoder samples are each evaluated, in order, at their own stamp: in lockstep a rule's
  // debounce then counts frames of the station clock, never how the samples were batched on arrival.
  void take_health() {
    msg::Health h;
    while (health.take(h)) {
      if (h.antenna() != antenna) continue;
      health_seen.take(h.seq());
      last_health = h;
      have_health = true;
      std::vector<ChannelReading> ch;
      for (const auto& c : h.channels()) {
        // A channel the bursts measure (2.1/2.2) is judged by its newest burst, not the frame's figures.
        const auto b = from_bursts.find(c.name());
        ch.push_back(b != from_bursts.end() ? b->second : ChannelReading{c.name(), c.value(), c.ripple()});
      }
      for (const auto& [name, reading] : from_bursts) {  // burst figures the frames do not carry
        bool present = false;
        for (const auto& c : ch) present = present || c.name == name;
        if (!present) ch.push_back(reading);
      }
      const bool interlocks_ok = h.interlocks_ok() && !(have_encoder && last_encoder.interlock_open());
      observe(rules.health(ch, interlocks_ok, h.breakers_ok(), book), h.tai_ns());
      ask_bursts(h.tai_ns());
      if (readiness_run)
        pending_health.push_back(h);
      else
        paced_to = std::max(paced_to, h.tai_ns());
    }
    feed_readiness();
  }

  /// Lockstep: the gateway writes a frame's encoder sample after its health sample, both to this
  /// participant's one socket, so an encoder sample (reliable) newer than the newest health frame judged
  /// means that frame's health sample (best effort) was lost: dropped by a socket that overflowed while
  /// this monitor did not read, as when it starts again in a running station. The pace moves on to that
  /// frame, so that the servo never waits for a health frame that cannot come.
  void pace_past_lost_health() {
    if (!node.clock().lockstep() || readiness_run || !have_encoder || last_encoder.tai_ns() <= paced_to)
      return;
    if (health_lost++ == 0)
      spdlog::warn(
          "lockstep: the health sample of the frame at {} did not come (its encoder sample, written after "
          "it, did): paced past it, and past any other such frame (counted at the end)",
          meridian::time::iso_utc(last_encoder.tai_ns()));
    paced_to = last_encoder.tai_ns();
  }

  void take_encoder() {
    msg::Encoder e;
    while (encoder.take(e)) {
      if (e.antenna() != antenna) continue;
      if (have_encoder && e.tai_ns() < last_encoder.tai_ns()) continue;
      last_encoder = e;
      have_encoder = true;
      if (!node.clock().lockstep())
        clock_offsets.hardware_sample(e.tai_ns(), meridian::time::RealClock().now());
      const bool pos[2] = {e.axis()[0].limit_pos(), e.axis()[1].limit_pos()};
      const bool neg[2] = {e.axis()[0].limit_neg(), e.axis()[1].limit_neg()};
      observe(rules.encoder(pos, neg, e.watchdog_tripped(), alive("meridian-servo")), e.tai_ns());
      recent_encoders.push_back(e);
      if (recent_encoders.size() > 64) recent_encoders.pop_front();
    }
    msg::Receiver r;
    while (receiver.take(r)) {
      if (r.antenna() != antenna) continue;
      recent_receivers.push_back(r);
      if (recent_receivers.size() > 64) recent_receivers.pop_front();
    }
  }

  void take_loops() {
    msg::LoopStats l;
    while (loops.take(l)) {
      if (l.antenna() != antenna || l.service() != "meridian-servo") continue;
      const double period = l.period_s() > 0 ? l.period_s() : servo_period_s;
      const TaiNs t = l.tai_ns() ? l.tai_ns() : now();
      observe(rules.servo_loop(t, l.overruns(), l.compute_p99_s(), period, book), t);
    }
  }

  void take_status() {
    msg::ServoStatus st;
    while (servo_status.take(st)) {
      if (st.antenna() != antenna) continue;
      status_seen.take(st.seq());
      last_status = st;
      have_status = true;
      recent_status.push_back(st);
      if (recent_status.size() > 64) recent_status.pop_front();
    }
  }

  /// The servo's status as it was at stamp t: its newest sample stamped at or before t (the oldest kept
  /// when every one is newer). A verification runs on frames in order, and on a loaded machine it may be
  /// some frames behind the servo: the newest status would say STANDBY of a frame before the servo braked.
  const msg::ServoStatus* status_at(TaiNs t) const {
    for (auto it = recent_status.rbegin(); it != recent_status.rend(); ++it)
      if (it->tai_ns() <= t) return &*it;
    return recent_status.empty() ? nullptr : &recent_status.front();
  }

  /// Starts the readiness verification, or says why not.
  std::optional<std::string> start_readiness(const msg::MonitorRequest& r) {
    if (readiness_run) return std::string("a readiness verification is running already");
    if (!alive("meridian-servo") || !have_status) return std::string("no servo to drive the antenna");
    if (!have_encoder || !have_health) return std::string("no hardware samples yet");
    const auto m = last_status.mode();
    if (!r.force() && (m == msg::MODE_PROGRAM || m == msg::MODE_AUTOTRACK || m == msg::MODE_AUGMENT))
      return std::string("a pass is being tracked (") + msg::to_string(m) +
             "): the readiness verification takes the antenna; ask again with --force";
    if (m == msg::MODE_FAULT) return std::string("the servo is in FAULT: reset it first");
    readiness_run.emplace(node.station());
    readiness_seq_asked = r.seq();
    readiness_asks_from = mode_seq + 1;
    readiness_heard = false;
    spdlog::warn("readiness verification {} by {}: the monitor takes the antenna", r.seq(),
                 r.user().empty() ? std::string("the operator") : r.user());
    // Lockstep: a request stamped with a station time near the newest frame (the scenario's event, at
    // which the sim holds) starts the run there, whichever frames of before it have arrived by now.
    readiness_from = last_encoder.tai_ns();
    if (node.clock().lockstep() && r.tai_ns() > 0 &&
        std::llabs(r.tai_ns() - readiness_from) <= meridian::time::nanoseconds(2.0))
      readiness_from = r.tai_ns() - 1;
    ask_servo(readiness_run->start(readiness_from));
    paced_to = std::max(paced_to, readiness_from);
    write_pace();
    return std::nullopt;
  }

  void ask_servo(const ServoAsk& a) {
    msg::ModeCommand c = mode_command();
    switch (a.mode) {
      case SeenMode::kManualRate:
        c.mode(msg::MODE_MANUAL_RATE);
        break;
      case SeenMode::kManualPosition:
        c.mode(msg::MODE_MANUAL_POSITION);
        break;
      case SeenMode::kTest:
        c.mode(msg::MODE_TEST);
        break;
      default:
        c.mode(msg::MODE_STANDBY);
        break;
    }
    c.value()[0] = a.value[0];
    c.value()[1] = a.value[1];
    c.brake_test(a.brake_test);
    c.source("meridian-monitor (readiness)");
    if (!write_mode(c)) spdlog::error("readiness: DDS refused the mode command {}", c.seq());
  }

  /// Lockstep: the pace the servo waits for (idl/monitor.idl MonitorPace), written after the asks and the
  /// safety commands of the frames it covers. Active from the first frame judged until a clean stop
  /// (`stopping`), when it is written inactive so that the servo does not wait for a monitor that left.
  void write_pace(bool stopping = false) {
    if (!node.clock().lockstep()) return;
    const bool active = !stopping && (readiness_run.has_value() || paced_to > 0);
    if (pace.seq() != 0 && paced_to == pace.tai_ns() && active == pace.active() &&
        sent_seq == pace.command_seq())
      return;
    pace.antenna(antenna);
    pace.tai_ns(paced_to);
    pace.seq(pace.seq() + 1);
    pace.active(active);
    pace.command_seq(sent_seq);
    pace_writer.write(pace);
  }

  /// One hardware frame for a running readiness verification: the health sample with the encoder sample
  /// of the same frame (the gateway writes both from each frame; the newest earlier one if it is missing).
  /// `flush`: every frame waiting goes in now, without waiting for its status or encoder, and the run's
  /// asks are dropped (the run is about to be stopped).
  void feed_readiness(bool flush = false) {
    while (readiness_run && !pending_health.empty()) {
      const msg::Health h = pending_health.front();
      const msg::Encoder* e = nullptr;
      for (const auto& r : recent_encoders)
        if (r.tai_ns() == h.tai_ns()) e = &r;
      if (!e) {
        // Its encoder sample is still on its way, or was lost (a newer one is here): wait, or drop it.
        const bool lost = !recent_encoders.empty() && recent_encoders.back().tai_ns() > h.tai_ns();
        if (!lost && !flush && pending_health.size() < 64) return;
        pending_health.pop_front();
        paced_to = std::max(paced_to, h.tai_ns());
        continue;
      }
      // The servo's status of this frame's tick, or of a later one, is here (the status of a frame may
      // arrive after it): its mode is then the servo's at this frame. A servo that sends none holds the
      // frames for 64 at most.
      const bool status_known = !recent_status.empty() && recent_status.back().tai_ns() >= h.tai_ns();
      if (!status_known && have_status && !flush && pending_health.size() < 64) return;
      pending_health.pop_front();
      // Frames of before the run's start (a frame that came after the request) are not the run's.
      if (h.tai_ns() > readiness_from) feed_readiness(h, *e, flush);
      paced_to = std::max(paced_to, h.tai_ns());
    }
    if (!readiness_run) {
      for (const auto& h : pending_health) paced_to = std::max(paced_to, h.tai_ns());
      pending_health.clear();
    }
  }

  void feed_readiness(const msg::Health& h, const msg::Encoder& enc, bool flush) {
    const msg::Encoder* e = &enc;
    FrameSample f;
    f.t = h.tai_ns();
    for (int i = 0; i < 2; ++i) {
      f.angle_rad[i] = e->axis()[i].angle_rad();
      f.tach_v[i] = e->axis()[i].tach_v();
    }
    f.available = e->axis()[0].available() && e->axis()[1].available() && h.link_up();
    for (const auto& r : recent_receivers) {
      if (r.tai_ns() != e->tai_ns()) continue;
      f.error_v[0] = r.error_x_v();
      f.error_v[1] = r.error_y_v();
      f.have_receiver = true;
    }
    for (const auto& c : h.channels()) {
      f.channel[c.name()] = c.value();
      f.ripple[c.name()] = c.ripple();
    }
    f.mode = SeenMode::kOther;
    if (const msg::ServoStatus* st = status_at(f.t)) {
      switch (st->mode()) {
        case msg::MODE_STANDBY:
          f.mode = SeenMode::kStandby;
          break;
        case msg::MODE_MANUAL_RATE:
          f.mode = SeenMode::kManualRate;
          break;
        case msg::MODE_MANUAL_POSITION:
          f.mode = SeenMode::kManualPosition;
          break;
        case msg::MODE_TEST:
          f.mode = SeenMode::kTest;
          break;
        default:
          break;
      }
      if (st->cause() == msg::CAUSE_BRAKE_TEST_SLIPPED) f.brake_test_slipped_axis = st->fault_axis();
    }
    // Until the servo has answered one of the run's asks it may not have heard them (discovery).
    if (!readiness_heard) readiness_run->unheard(f.t);
    const auto ask = readiness_run->frame(f);
    if (flush) return;
    if (ask) ask_servo(*ask);
    ask_recordings(f.t);
    if (readiness_run->done()) finish_readiness();
  }

  void finish_readiness() {
    auto rep = readiness_run->report();
    if (!readiness_run->aborted().empty()) {
      // A run stopped early has few figures (the supply pressure it read: a pump that lost it, whose
      // alarm braked the antenna); the rest of its diagnosis is what the monitor holds now, the most
      // severe first. An alarm on a component and axis a figure already names adds to that finding.
      std::vector<const Record*> held;
      for (const auto& [code, rec] : book.records())
        if (rec.active) held.push_back(&rec);
      std::stable_sort(held.begin(), held.end(),
                       [](const Record* a, const Record* b) { return a->severity > b->severity; });
      std::string said;
      for (const Record* a : held) {
        const bool serious = a->severity >= Severity::kSerious;
        const int axis = axis_of_code(a->code);
        const std::string evidence = a->code + ": " + a->text;
        said += (said.empty() ? "" : "; ") + a->code + " (" + severity_name(a->severity) + ")";
        auto& diagnosis = rep["diagnosis"];
        const auto same = std::find_if(diagnosis.begin(), diagnosis.end(), [&](const nlohmann::json& d) {
          return d.value("component", "") == a->component && d.value("axis", -1) == axis;
        });
        if (same != diagnosis.end()) {
          (*same)["evidence"] = (*same)["evidence"].get<std::string>() + "; alarm " + evidence;
          continue;
        }
        diagnosis.push_back({{"component", a->component},
                             {"axis", axis},
                             {"evidence", evidence},
                             {"severity", serious ? "SERIOUS" : "WARNING"}});
      }
      if (!said.empty()) rep["message"] = rep.value("message", "") + "; alarms active: " + said;
    }
    rep["request_seq"] = readiness_seq_asked;  // which request this report answers
    last_report = rep.dump();
    const std::string verdict = rep.value("verdict", "NOT_READY");
    const std::string message = rep.value("message", "");
    spdlog::info("readiness verification: {}", message);
    store.save_readiness(antenna, now(), verdict, last_report);
    acks.send(now(), readiness_seq_asked, msg::ACK_DONE, message);
    initialize("after the readiness verification");  // publishes the report with the station state
    readiness_run.reset();
  }

  /// The initialization (report section 1): every expected service up, the hardware link live, interlocks
  /// and breakers closed, brakes as the servo's mode wants them, encoders finite and agreeing with the
  /// synchros. Publishes and stores the verdict; returns its one-line summary.
  std::string initialize(const std::string& why) {
    msg::StationReadiness r;
    r.antenna(antenna);
    r.tai_ns(now());
    r.seq(++readiness_seq);
    auto check = [&](const char* name, bool ok, const std::string& text) {
      msg::ReadinessCheck c;
      c.name(name);
      c.ok(ok);
      c.text(text);
      r.checks().push_back(c);
      return ok;
    };
    std::string missing;
    for (const auto& s : expected) {
      const auto it = services.find(s);
      if (!alive(s)) {
        missing += (missing.empty() ? "" : ", ") + s + (it == services.end() ? " (never seen)" : " (gone)");
      } else if (it->second.last.state() == msg::SERVICE_FAULT) {
        missing += (missing.empty() ? "" : ", ") + s + " (FAULT: " + it->second.last.reason() + ")";
      }
    }
    check("services", missing.empty(),
          missing.empty() ? "every expected service is up" : "not up: " + missing);
    const double age = have_encoder ? seconds(now() - last_encoder.tai_ns()) : -1;
    const bool available =
        have_encoder && last_encoder.axis()[0].available() && last_encoder.axis()[1].available();
    const bool link_ok =
        have_health && last_health.link_up() && have_encoder && age <= link_timeout_s && available;
    check("hardware_link", link_ok,
          !have_encoder ? "no encoder sample"
          : !link_ok    ? (age > link_timeout_s ? "newest encoder sample " + std::to_string(age) + " s old"
                           : !available         ? "an axis is not available"
                                                : "the gateway reports the link down")
                        : "encoder samples arrive, both axes available");
    const bool safe = have_health && last_health.interlocks_ok() && last_health.breakers_ok() &&
                      !(have_encoder && last_encoder.interlock_open());
    check("interlocks", safe,
          !have_health ? "no health sample"
          : safe       ? "interlocks and breakers closed"
                       : "an interlock or breaker is open");
    std::string brakes_text;
    bool brakes_ok = have_status && have_encoder;
    if (!have_status) {
      brakes_text = "no servo status";
    } else if (have_encoder) {
      const auto mode = last_status.mode();
      const bool braked_mode = mode == msg::MODE_STANDBY || mode == msg::MODE_FAULT;
      for (int i = 0; i < 2; ++i) {
        const bool engaged = last_encoder.axis()[i].brake_engaged();
        if (braked_mode && !engaged) {
          brakes_ok = false;
          brakes_text +=
              "axis " + std::to_string(i + 1) + " brake released in " + msg::to_string(mode) + "; ";
        }
      }
      if (brakes_ok) brakes_text = std::string("brakes as ") + msg::to_string(mode) + " wants them";
    } else {
      brakes_text = "no encoder sample";
    }
    check("brakes", brakes_ok, brakes_text);
    std::string enc_text;
    bool enc_ok = have_encoder && have_health;
    for (int i = 0; i < 2 && enc_ok; ++i) {
      const double a = last_encoder.axis()[i].angle_rad();
      double synchro = NAN;
      for (const auto& c : last_health.channels())
        if (c.name() == "synchro_" + std::to_string(i + 1)) synchro = c.value();
      if (!std::isfinite(a)) {
        enc_ok = false;
        enc_text = "axis " + std::to_string(i + 1) + " encoder not finite";
      } else if (!std::isfinite(synchro)) {
        enc_ok = false;
        enc_text = "axis " + std::to_string(i + 1) + " has no synchro reading";
      } else {
        const double d = std::remainder(a - synchro, 2 * M_PI);
        if (std::abs(d) > synchro_tolerance_rad) {
          enc_ok = false;
          enc_text = fmt::format("axis {} encoder and synchro differ by {:.3f} deg (limit {:.3f})", i + 1,
                                 d * meridian::config::kRadToDeg,
                                 synchro_tolerance_rad * meridian::config::kRadToDeg);
        }
      }
    }
    if (!have_encoder || !have_health) enc_text = "no encoder or health sample";
    if (enc_ok) enc_text = "encoders finite and within the synchro tolerance";
    check("encoders", enc_ok, enc_text);
    r.verdict(msg::READINESS_READY);
    r.reason("all checks passed");
    for (const auto& c : r.checks()) {
      if (!c.ok()) {
        r.verdict(msg::READINESS_NOT_READY);
        r.reason(c.name() + ": " + c.text());
        break;
      }
    }
    r.report(last_report);
    readiness_writer.write(r);
    nlohmann::json j;
    msg::to_json(j, r);
    store.save_readiness(antenna, r.tai_ns(), msg::to_string(r.verdict()), j.dump());
    const std::string line = std::string(msg::to_string(r.verdict())) + " (" + why + "): " + r.reason();
    spdlog::info("initialization: {}", line);
    node.state().set(r.verdict() == msg::READINESS_READY ? msg::SERVICE_ENABLED : msg::SERVICE_DEGRADED,
                     std::string("station ") + msg::to_string(r.verdict()) + ": " + r.reason());
    initialized = true;
    return line;
  }

  void commit() {
    const auto changed = book.take_changed();
    const auto events = book.take_events();
    if (changed.empty() && events.empty()) return;
    std::vector<Record> rows;
    for (const auto& code : changed) rows.push_back(*book.find(code));
    // Stored before published: what an operator saw is never lost with the process.
    store.save(antenna, rows, events);
    for (const auto& r : rows) publish(r);
    for (const auto& e : events) {
      if (e.kind == "raised")
        spdlog::warn("alarm {} raised ({}): {}", e.code, severity_name(e.severity), e.text);
      else if (e.kind != "severity")
        spdlog::info("alarm {} {}{}{}", e.code, e.kind, e.user.empty() ? "" : " by " + e.user,
                     e.text.empty() ? "" : ": " + e.text);
    }
  }

  int run() {
    node.state().set(msg::SERVICE_STARTING, "watching");
    while (!meridian::node::stop_requested()) {
      waiter.wait_for(100ms);
      node.stats().begin();
      const TaiNs t = now();
      if (!marked_running && t != 0) mark_running(t);
      take_requests();
      take_states();
      judge_clock_offsets();
      take_conditions();
      take_status();
      take_bursts();
      take_encoder();
      take_health();
      pace_past_lost_health();
      take_loops();
      if (have_encoder || have_health) {
        if (first_seen == 0) first_seen = t;
        observe({rules.link(t, have_encoder ? last_encoder.tai_ns() : 0, alive("meridian-gateway"),
                            !have_health || last_health.link_up(), gateway_reason())});
      }
      take_servo_acks();
      book.tick(t);
      ask_actions();
      commit();
      write_pace();
      // The initialization at start: once the hardware has been heard for 2 s of station time (or 10 s
      // after start without it), and again on request.
      if (!initialized && ((first_seen != 0 && seconds(t - first_seen) >= 2.0) ||
                           std::chrono::steady_clock::now() - started > 10s))
        initialize("at start");
      node.stats().end();
      node.stats().maybe_publish();
    }
    commit();
    write_pace(/*stopping=*/true);
    // Both are telemetry (best effort, keep-last 1): a sample lost on the way or overwritten before it was
    // taken is a gap in the writer's seq. In lockstep a readiness run waits for each frame's pair.
    spdlog::info(
        "telemetry taken: health {}, servo status {}; lockstep frames paced past without their "
        "health sample: {}",
        health_seen.text(), status_seen.text(), health_lost);
    store.set_meta(running_key(), "");  // stopped cleanly: the next start raises nothing
    return 0;
  }

  std::string running_key() const { return "running." + antenna; }

  /// The database holds a marker while a monitor runs: one found at start is a monitor that ended without
  /// stopping (killed, crashed, its host lost), which no other process can name.
  void mark_running(TaiNs t) {
    marked_running = true;
    const auto& me = node.state().sample();
    const std::string before = store.meta(running_key());
    if (!before.empty()) {
      const std::string text =
          fmt::format("meridian-monitor ended without stopping ({}) and runs again (pid {} on {}). {}",
                      before, me.pid(), me.host(), find_rule("service.x.restarted")->text);
      spdlog::warn("{}", text);
      // Lockstep: stamped with the first station time it heard (the scenario runner holds time until it
      // has, so that is the same tick in every run), not the newest at its first look.
      const TaiNs at =
          node.clock().lockstep() && node.clock().first_heard() != 0 ? node.clock().first_heard() : t;
      book.observe("service.monitor.restarted", true, Severity::kWarning, text, at);
      book.observe("service.monitor.restarted", false, Severity::kWarning, "", at);
    }
    store.set_meta(running_key(), fmt::format("pid {} on {} since {}", me.pid(), me.host(),
                                              meridian::time::iso_utc(meridian::time::RealClock().now())));
  }
};

MonitorNode::MonitorNode(meridian::node::Node& node, const MonitorOptions& options)
    : impl_(std::make_unique<Impl>(node, options)) {}
MonitorNode::~MonitorNode() = default;
int MonitorNode::run() { return impl_->run(); }

}  // namespace meridian::monitor
