// One scenario run over real processes.
#include "runner.hpp"

#include <signal.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>

#include "dds/catalogue.hpp"
#include "google/protobuf/text_format.h"
#include "idl_json.hpp"
#include "launch/launcher.hpp"
#include "launch/lease.hpp"
#include "node/node.hpp"
#include "node/stop.hpp"
#include "node/waiter.hpp"
#include "pass_report.hpp"
#include "pointing/mount.hpp"
#include "predict_wire.hpp"
#include "recorder.hpp"
#include "report.hpp"
#include "resources.hpp"
#include "time/clock.hpp"
#include "truth/true_target.hpp"

namespace meridian::scenario {

using namespace std::chrono_literals;
namespace fs = std::filesystem;
namespace msg = meridian::msg;
namespace topic = meridian::dds::topic;
using nlohmann::json;
using steady = std::chrono::steady_clock;
using meridian::time::TaiNs;

namespace {

/// The runner's DDS side: the commands it sends and the state and acks it follows.
struct Station {
  meridian::dds::Participant& p;
  std::string antenna;
  meridian::dds::Reader<msg::ServiceState> states;
  meridian::dds::Reader<msg::ClockTick> clock;
  meridian::dds::Reader<msg::CommandAck> servo_acks, predict_acks, pointing_acks, autotrack_acks, sim_acks;
  meridian::dds::Writer<msg::ModeCommand> mode;
  meridian::dds::Writer<msg::SimCommand> sim;
  meridian::dds::Writer<msg::TargetRequest> predict;
  meridian::dds::Writer<msg::PointingRequest> pointing;
  meridian::dds::Writer<msg::AcquireRequest> acquire;
  meridian::dds::Reader<msg::PointingState> pointing_state;
  meridian::dds::Reader<msg::Alarm> alarms;
  meridian::dds::Reader<msg::AlarmState> alarm_states;
  meridian::dds::Writer<msg::MonitorRequest> monitor;
  meridian::dds::Reader<msg::CommandAck> monitor_acks;
  meridian::dds::Reader<msg::StationReadiness> readiness;
  std::string readiness_report;  // the newest readiness verification's JSON
  meridian::dds::Reader<msg::AutotrackState> autotrack_state;
  meridian::dds::Reader<msg::PredictErrorEstimate> estimates;
  std::optional<msg::PredictErrorEstimate> estimate;  // the newest
  // The monitor's alarms of the run, one entry per raise: (code, raised) -> its newest record.
  std::map<std::pair<std::string, TaiNs>, msg::AlarmState> episodes;
  std::map<std::string, msg::ServiceState> seen;  // by service name
  std::vector<json> ack_log, alarm_log, autotrack_log;
  json plan_json;
  std::uint64_t seq = 1000;

  Station(meridian::dds::Participant& part, std::string ant)
      : p(part),
        antenna(std::move(ant)),
        states(p.reader<topic::ServiceState>()),
        clock(p.reader<topic::Clock>()),
        servo_acks(p.reader<topic::ServoAck>()),
        predict_acks(p.reader<topic::PredictAck>()),
        pointing_acks(p.reader<topic::PointingAck>()),
        autotrack_acks(p.reader<topic::AutotrackAck>()),
        sim_acks(p.reader<topic::SimAck>()),
        mode(p.writer<topic::ServoMode>()),
        sim(p.writer<topic::SimCommand>()),
        predict(p.writer<topic::PredictRequest>()),
        pointing(p.writer<topic::PointingRequest>()),
        acquire(p.writer<topic::AutotrackRequest>()),
        pointing_state(p.reader<topic::PointingState>()),
        alarms(p.reader<topic::Alarm>()),
        alarm_states(p.reader<topic::AlarmState>()),
        monitor(p.writer<topic::MonitorRequest>()),
        monitor_acks(p.reader<topic::MonitorAck>()),
        readiness(p.reader<topic::StationReadiness>()),
        autotrack_state(p.reader<topic::AutotrackState>()),
        estimates(p.reader<topic::AugmentEstimate>()) {}

  void take_states() {
    msg::ServiceState s;
    while (states.take(s))
      if (s.antenna() == antenna) seen[s.service()] = s;
  }
  bool take_pointing_state() {
    msg::PointingState ps;
    bool got = false;
    while (pointing_state.take(ps)) {
      if (ps.antenna() != antenna) continue;
      plan_json = ps;
      got = true;
    }
    return got;
  }
  /// Acks of every command topic into the log; returns the sim's.
  std::vector<msg::CommandAck> take_acks(std::map<std::uint64_t, std::string>& pending_modes) {
    msg::CommandAck a;
    while (servo_acks.take(a)) {
      ack_log.push_back(a);
      if (a.status() != msg::ACK_DONE) pending_modes.erase(a.command_seq());
      if (a.status() == msg::ACK_REJECTED)
        spdlog::warn("mode command {} refused: {}", a.command_seq(), a.reason());
    }
    for (auto* r : {&pointing_acks, &predict_acks, &autotrack_acks}) {
      while (r->take(a)) {
        ack_log.push_back(a);
        if (a.status() == msg::ACK_REJECTED)
          spdlog::warn("{} {} refused: {}", a.command_topic(), a.command_seq(), a.reason());
      }
    }
    std::vector<msg::CommandAck> sim_out;
    while (sim_acks.take(a)) {
      ack_log.push_back(a);
      sim_out.push_back(a);
    }
    msg::Alarm al;
    while (alarms.take(al)) alarm_log.push_back(al);
    msg::StationReadiness rd;
    while (readiness.take(rd))
      if (rd.antenna() == antenna && !rd.report().empty()) readiness_report = rd.report();
    while (monitor_acks.take(a)) ack_log.push_back(a);
    msg::AlarmState as_;
    while (alarm_states.take(as_)) {
      if (as_.antenna() == antenna && as_.raised_tai_ns() != 0)
        episodes[{as_.code(), as_.raised_tai_ns()}] = as_;
    }
    msg::AutotrackState as;
    while (autotrack_state.take(as)) autotrack_log.push_back(as);
    msg::PredictErrorEstimate pe;
    while (estimates.take(pe))
      if (pe.antenna() == antenna && (!estimate || pe.seq() > estimate->seq())) estimate = pe;
    take_pointing_state();
    take_states();
    return sim_out;
  }
  std::uint64_t send_sim(msg::SimAction action, TaiNs at = 0) {
    msg::SimCommand c;
    c.antenna(antenna);
    c.seq(++seq);
    c.action(action);
    c.at_tai_ns(at);
    sim.write(c);
    return c.seq();
  }
};

/// The predict-error estimator's last word: its model of the predict error with the 1-sigma of each term,
/// and the misalignment as the pointing-model terms that would remove it (to add to the station file's
/// pointing.model: collimation CA across axis 2, the axis-2 index IE along it).
json estimate_json(const msg::PredictErrorEstimate& e) {
  constexpr double kArcsec = 180.0 / M_PI * 3600.0;
  const auto& m = e.misalignment_rad();
  const auto& ms = e.misalignment_sigma_rad();
  return {{"target", e.target()},
          {"in_use", e.in_use()},
          {"time_bias_s", e.time_bias_s()},
          {"time_bias_sigma_s", e.time_bias_sigma_s()},
          {"misalignment_mrad", {m[0] * 1e3, m[1] * 1e3}},
          {"misalignment_sigma_mrad", {ms[0] * 1e3, ms[1] * 1e3}},
          {"residual_mrad", {e.residual_rad()[0] * 1e3, e.residual_rad()[1] * 1e3}},
          {"residual_sigma_mrad", {e.residual_sigma_rad()[0] * 1e3, e.residual_sigma_rad()[1] * 1e3}},
          {"innovation_rms_mrad", {e.innovation_rms_rad()[0] * 1e3, e.innovation_rms_rad()[1] * 1e3}},
          {"samples", e.samples()},
          {"refused", e.refused()},
          {"refits", e.refits()},
          {"pointing_model_terms", {{"ca_arcsec", m[0] * kArcsec}, {"ie_arcsec", -m[1] * kArcsec}}}};
}

/// The predict request for `t` over the scenario's span, or over [from_s, to_s] (scenario times) when given.
msg::TargetRequest target_request(const Target& t, const Plan& plan, TaiNs epoch, std::uint64_t seq,
                                  std::optional<double> from_s = std::nullopt,
                                  std::optional<double> to_s = std::nullopt) {
  using meridian::config::kDegToRad;
  using meridian::predict::TargetKind;
  meridian::predict::Request q;
  q.name = t.name();
  if (t.has_tle()) {
    q.kind = TargetKind::kTle;
    q.text = t.tle();
  } else if (t.has_env()) {
    q.kind = TargetKind::kEnv;
    q.text = t.env();
  } else if (t.has_xy()) {
    q.kind = TargetKind::kXy;
    q.text = t.xy();
  } else if (t.has_circular()) {
    q.kind = TargetKind::kCircular;
    q.circular.height_km = t.circular().height_km();
    q.circular.cross_track_km = t.circular().cross_track_km();
    q.circular.track_az_rad = t.circular().track_az_deg() * kDegToRad;
    q.circular.tca = epoch + meridian::time::nanoseconds(t.circular().tca_s());
  } else {
    q.kind = TargetKind::kStar;
    q.ra_rad = t.ra_deg() * kDegToRad;
    q.dec_rad = t.dec_deg() * kDegToRad;
  }
  const double from = from_s.value_or(plan.scenario.predict_from_s());
  const double to = to_s.value_or(plan.scenario.predict_to_s());
  q.from = epoch + meridian::time::nanoseconds(from);
  q.to = to > 0 ? epoch + meridian::time::nanoseconds(to) : 0;
  msg::TargetRequest r = meridian::predict::to_wire(q);
  r.tai_ns(epoch);
  r.seq(seq);
  return r;
}

json read_json_file(const fs::path& p) {
  std::ifstream in(p);
  if (!in) return nullptr;
  try {
    return json::parse(in);
  } catch (const std::exception&) {
    return nullptr;
  }
}

/// One run, phase by phase: the processes, start-up, the target, the schedule, the run, the end, the
/// exactness and the summary.
class Run {
 public:
  Run(const Plan& plan, const RunOptions& o)
      : plan_(plan),
        o_(o),
        out_(fs::absolute(o.out_dir)),
        lockstep_(plan.lockstep),
        tracking_(plan.target.has_value()),
        fixed_epoch_(lockstep_ || tracking_) {}

  RunResult go(json& summary) {
    fs::create_directories(out_);
    resources_csv_.open(out_ / "resources.csv");
    resources_.emplace(resources_csv_);
    if (o_.domain < 0) lease_.emplace(meridian::launch::DomainLease::acquire());
    dom_ = o_.domain >= 0 ? static_cast<std::uint32_t>(o_.domain) : lease_->domain();
    port_ = meridian::launch::free_tcp_port();
    set_epoch();
    define_processes();
    const auto participant_ptr =
        meridian::node::open_participant(plan_.station, dom_, "meridian-scenario", "");
    meridian::dds::Participant& participant = *participant_ptr;
    secure_ = participant.secure();
    Station st(participant, plan_.station.station.name());
    Recorder rec(participant, st.antenna, out_, tracking_);
    st_ = &st;
    rec_ = &rec;
    waiter_.add(st.clock)
        .add(st.sim_acks)
        .add(st.servo_acks)
        .add(rec.status_reader())
        .add(rec.truth_reader());
    for (auto& p : launcher_.processes()) {
      p->start();
      last_start_ = steady::now();
      // With DDS Security, one process at a time: Fast DDS 2.9.1 started with a station's participants
      // authenticating all at once now and then never delivers one pair's endpoint discovery (one run in
      // three or four on two cores); started each after the last was seen, none was lost in our runs.
      if (!participant.secure()) continue;
      const auto by = steady::now() + 10s;
      while (steady::now() < by && !st.seen.count(p->name()) && !meridian::node::stop_requested()) {
        st.take_states();
        fail_if_dead("during start-up");
        waiter_.wait_for(20ms);
      }
    }
    spdlog::info("scenario {}: domain {}, hardware port {}, {} processes, {}", plan_.name, dom_, port_,
                 launcher_.processes().size(), lockstep_ ? "lockstep" : "real time");
    wait_ready();
    if (!lockstep_ && fixed_epoch_) fix_real_time_epoch();
    if (o_.console_port >= 0) announce_console();
    // Predicts first, then the plan: both exist before time starts, so a lockstep run repeats exactly.
    if (tracking_) retarget(*plan_.target, true);
    schedule();
    start_seq_ = st.send_sim(msg::SIM_START, !lockstep_ && fixed_epoch_ ? epoch_ : 0);
    run_until_the_end();
    finish();
    return report(summary);
  }

 private:
  void set_epoch() {
    // Lockstep: the scenario's start_utc (or the default epoch). Real time: a provisional epoch for the
    // truth file the sim starts with; fix_real_time_epoch() sets the real one once the station is up.
    epoch_ = plan_.epoch_tai;
    epoch_utc_ = plan_.epoch_utc;
    t0_ = epoch_;
    if (!lockstep_) {
      if (plan_.scenario.has_start_utc())
        spdlog::warn("start_utc is ignored in real time: scenario time 0 is set when the station is up");
      epoch_from_now();
    }
  }

  /// Real time: scenario time 0 is the system clock's whole second kLeadS to kLeadS + 1 s from now.
  void epoch_from_now() {
    const auto now = meridian::time::RealClock().now();
    epoch_ = (now / meridian::time::kNsPerSecond + kLeadS + 1) * meridian::time::kNsPerSecond;
    epoch_utc_ = meridian::time::iso_utc(epoch_);
    t0_ = epoch_;
  }

  /// Real time: time 0 fixed once the station is up (every process heard, every input matched, however long
  /// a secure start and its repairs took), so that the predicts, the plan and the schedule are in place
  /// before it. The sim is told it with its start and moves its truth there.
  void fix_real_time_epoch() {
    epoch_from_now();
    spdlog::info("real time: scenario time 0 is {} ({:.1f} s from now)", epoch_utc_,
                 meridian::time::seconds(epoch_ - meridian::time::RealClock().now()));
    write_truth();  // the run's record of its truth, and what a sim started again would read
  }

  /// The truth the sim computes tracking errors against (`true_target.pbtxt`), from the epoch as it is now.
  void write_truth() {
    spec_.set_epoch_utc(epoch_utc_);
    std::string text;
    google::protobuf::TextFormat::PrintToString(spec_, &text);
    std::ofstream(out_ / "true_target.pbtxt") << text;
  }

  void define_processes() {
    const std::string clock = lockstep_ ? "sim" : "real";
    const std::string rate = std::to_string(plan_.rate_hz);
    std::vector<std::string> initial = {"0", "0"};
    const auto& init = plan_.scenario.initial();
    if (init.axis_deg_size() == 2)
      initial = {std::to_string(init.axis_deg(0)), std::to_string(init.axis_deg(1))};
    extra_["meridian-sim"] = {
        "--clock",      clock,         "--port",   std::to_string(port_), "--rate-hz", rate,
        "--wait-start", "--start-utc", epoch_utc_, "--initial-deg",       initial[0],  initial[1]};
    if (lockstep_) {
      // The sim ends a lockstep run itself at the scenario's duration (its tick 0 is the epoch), so that the
      // last tick does not depend on when this runner sees it. In real time the runner stops it.
      extra_["meridian-sim"].push_back("--duration");
      extra_["meridian-sim"].push_back(std::to_string(plan_.scenario.duration_s()));
    }
    extra_["meridian-gateway"] = {"--port", std::to_string(port_), "--hardware-clock",
                                  lockstep_ ? "lockstep" : "real"};
    extra_["meridian-monitor"] = {"--clock", clock, "--database", (out_ / "alarms.sqlite").string()};
    extra_["meridian-servo"] = {"--clock", clock, "--rate-hz", rate};
    if (plan_.scenario.has_feed_forward()) {
      extra_["meridian-servo"].push_back("--feed-forward");
      extra_["meridian-servo"].push_back(plan_.scenario.feed_forward() ? "on" : "off");
    }
    if (tracking_) {
      // The truth the sim computes tracking errors against, independent of the predicts.
      *spec_.mutable_target() = *plan_.target;
      *spec_.mutable_truth() = plan_.scenario.truth();
      if (o_.noise_override_mrad >= 0) spec_.mutable_truth()->set_receiver_noise_mrad(o_.noise_override_mrad);
      write_truth();
      extra_["meridian-sim"].push_back("--truth");
      extra_["meridian-sim"].push_back((out_ / "true_target.pbtxt").string());
      extra_["meridian-predict"] = {};
      extra_["meridian-pointing"] = {"--clock", clock, "--rate-hz", rate};
      if (plan_.receiver) {
        extra_["meridian-autotrack"] = {"--clock", clock};
        extra_["meridian-augment"] = {"--clock", clock, "--rate-hz", rate};
        if (!plan_.augment_method.empty()) {
          extra_["meridian-augment"].push_back("--method");
          extra_["meridian-augment"].push_back(plan_.augment_method);
        }
      }
    }
    // The recorder first: it starts before and stops after everything it records (stop_all goes in reverse).
    std::vector<std::string> order = station_processes();
    if (o_.record) {
      extra_["meridian-recorder"] = {"--out", (out_ / "recording").string()};
      order.erase(std::find(order.begin(), order.end(), "meridian-recorder"));
      order.insert(order.begin(), "meridian-recorder");
    }
    if (o_.console_port >= 0) {
      // The operator console beside the run (a viewer: it takes no part in a lockstep tick).
      extra_["meridian-web"] = {"--bind", "127.0.0.1", "--port", std::to_string(o_.console_port)};
      order.push_back("meridian-web");
    }
    for (const auto& name : order) {
      if (!extra_.count(name)) continue;
      launcher_.add(spec_of(name, 1));
      if (const auto* info = meridian::dds::find_process(name))
        started_ |= meridian::dds::ProcessSet{1} << static_cast<unsigned>(info->id);
    }
  }

  meridian::launch::ProcessSpec spec_of(const std::string& name, int start) {
    static const fs::path bin = fs::canonical("/proc/self/exe").parent_path();
    meridian::launch::ProcessSpec ps;
    ps.name = name;
    ps.argv = {(bin / name).string(),
               "--station",
               plan_.station.path,
               "--domain",
               std::to_string(dom_),
               "--stats",
               (out_ / (name + "." + std::to_string(start) + ".stats.json")).string()};
    // The scenario's antenna of a station of several: each of its processes serves it.
    if (!plan_.station.antenna.empty() && meridian::config::serves_one_antenna(name)) {
      ps.argv.push_back("--antenna");
      ps.argv.push_back(plan_.station.antenna);
    }
    ps.argv.insert(ps.argv.end(), extra_[name].begin(), extra_[name].end());
    ps.log = out_ / (name + ".log");
    return ps;
  }

  struct SecureStart {
    steady::time_point at{};
    int tries = 0;
  };
  std::map<std::string, SecureStart> secure_start_;
  static constexpr int kSecureTries = 3;  // starts again of one process before time starts, at most
  steady::time_point last_start_{};       // the newest start of a process by this runner
  std::map<std::string, steady::time_point> runner_path_since_;  // a path of this runner unmatched since
  bool secure_ = false;

  void fail_if_dead(const char* when) {
    if (auto* d = launcher_.first_dead(); d && !killed_.count(d->name()))
      throw std::runtime_error(d->name() + " exited " + when + " (" + d->exit()->text() + "); see " +
                               (out_ / (d->name() + ".log")).string());
  }

  /// The stream inputs a process must have matched before time starts (from the catalogue: what it reads of
  /// what the started processes write), so that no one's first lockstep wait misses a peer.
  /// True when the process runs on the sim's clock (reads meridian/clock).
  static bool reads_clock(const std::string& name) {
    const auto* info = meridian::dds::find_process(name);
    if (!info) return false;
    const auto me = meridian::dds::ProcessSet{1} << static_cast<unsigned>(info->id);
    for (const auto& t : meridian::dds::topics())
      if (t.id == meridian::dds::TopicId::kClock) return (t.readers & me) != 0;
    return false;
  }

  bool inputs_matched(const std::string& name) {
    const auto* info = meridian::dds::find_process(name);
    const auto it = st_->seen.find(name);
    if (!info || it == st_->seen.end()) return false;
    const auto me = meridian::dds::ProcessSet{1} << static_cast<unsigned>(info->id);
    const bool records_all = info->id == meridian::dds::Process::kRecorder;  // it reads every topic
    for (const auto& t : meridian::dds::topics()) {
      const bool stream =
          t.qos == meridian::dds::QosClass::kControl || t.qos == meridian::dds::QosClass::kTelemetry;
      if (!stream || !((t.readers & me) || records_all) || !(t.writers & started_)) continue;
      if (t.id == meridian::dds::TopicId::kClock && !lockstep_) continue;
      const auto& in = it->second.inputs();
      if (std::find(in.begin(), in.end(), t.name) == in.end()) return false;
    }
    return true;
  }

  /// One thing that keeps the station from being ready, in words, with the processes at its other end
  /// (the ones a start-up repair may start again; none for a process's own state).
  struct Missing {
    std::string what;
    std::vector<std::string> ends;
    /// What it is without its counts ("... (1/2 readers)"): the same path from one look to the next.
    std::string key() const { return what.substr(0, what.find(" (")); }
  };

  /// The started processes at the other end of a path of this runner on `id`: its readers when the
  /// runner writes (the recorder reads every topic), its writers when the runner reads.
  std::vector<std::string> ends_of(meridian::dds::TopicId id, bool runner_writes) const {
    namespace md = meridian::dds;
    const auto& t = md::topic_info(id);
    std::vector<std::string> out;
    for (const auto& p : md::processes()) {
      const auto bit = md::ProcessSet{1} << static_cast<unsigned>(p.id);
      if (!(started_ & bit)) continue;
      const bool end =
          runner_writes ? ((t.readers & bit) || p.id == md::Process::kRecorder) : (t.writers & bit);
      if (end) out.emplace_back(p.binary);
    }
    return out;
  }

  /// The command topics of this runner whose writer has not yet matched every started process that reads
  /// it (the recorder reads them all): the command class is volatile, so a command written before the
  /// match would be lost to that process.
  std::vector<Missing> commands_unheard() {
    namespace md = meridian::dds;
    auto& st = *st_;
    std::vector<Missing> out;
    auto check = [&](md::TopicId id, std::size_t matched) {
      auto ends = ends_of(id, true);
      if (matched < ends.size())
        out.push_back({std::string("the runner's command ") + md::topic_info(id).name + " (" +
                           std::to_string(matched) + "/" + std::to_string(ends.size()) + " readers)",
                       std::move(ends)});
    };
    check(md::TopicId::kServoMode, st.mode.matched());
    check(md::TopicId::kSimCommand, st.sim.matched());
    check(md::TopicId::kPredictRequest, st.predict.matched());
    check(md::TopicId::kPointingRequest, st.pointing.matched());
    check(md::TopicId::kAutotrackRequest, st.acquire.matched());
    check(md::TopicId::kMonitorRequest, st.monitor.matched());
    return out;
  }

  /// The console's address, from its log (it may have taken any free port): the start-up line of its
  /// current start (the log is appended to when it is started again). The port is then pinned, so that a
  /// console started again later (DDS Security's start-up repair, a scenario's kill) listens where the
  /// run said it does.
  void announce_console() {
    const fs::path log = out_ / "meridian-web.log";
    const auto* web = launcher_.find("meridian-web");
    const int wanted = web ? web->starts() : 1;
    const auto by = steady::now() + 10s;
    while (steady::now() < by && !meridian::node::stop_requested()) {
      std::ifstream in(log);
      std::string url;
      int lines = 0;
      for (std::string line; std::getline(in, line);) {
        const auto at = line.find("console at ");
        const auto end = at == std::string::npos ? at : line.find(' ', at + 11);
        // The start-up line ("console at URL (commands allowed), ..."), not the periodic status lines.
        if (end == std::string::npos || line.compare(end, 2, " (") != 0) continue;
        url = line.substr(at + 11, end - at - 11);
        ++lines;
      }
      const auto colon = url.rfind(':');
      if (lines >= wanted && colon != std::string::npos) {
        auto& args = extra_["meridian-web"];
        const auto port = std::find(args.begin(), args.end(), "--port");
        if (port != args.end() && port + 1 != args.end())
          *(port + 1) = std::to_string(std::atoi(url.c_str() + colon + 1));
        spdlog::info("operator console: {} (open it in a browser)", url);
        std::printf("operator console: %s\n", url.c_str());
        std::fflush(stdout);
        return;
      }
      fail_if_dead("during start-up");
      waiter_.wait_for(50ms);
    }
    spdlog::warn("the console did not say where it listens within 10 s; see {}", log.string());
  }

  /// What keeps the station from being ready to run; empty when every process is up with its inputs
  /// matched and every command and telemetry path of this runner is matched.
  std::vector<Missing> not_ready() {
    namespace md = meridian::dds;
    auto& st = *st_;
    auto& rec = *rec_;
    std::vector<Missing> out;
    st.take_states();
    auto up = [&](const std::string& n) {
      return st.seen.count(n) && st.seen[n].state() != msg::SERVICE_STARTING;
    };
    if (!(st.seen.count("meridian-sim") && st.seen["meridian-sim"].state() == msg::SERVICE_ENABLED))
      out.push_back({"meridian-sim not ENABLED", {}});
    if (!up("meridian-servo")) out.push_back({"meridian-servo not up", {}});
    for (const auto& p : launcher_.processes()) {
      if (!st.seen.count(p->name()))
        out.push_back({p->name() + " not seen", {}});
      else if (!inputs_matched(p->name()))
        out.push_back({p->name() + " (inputs not all matched)", {}});
    }
    auto path = [&](bool ok, const char* what, md::TopicId id, bool runner_writes) {
      if (!ok)
        out.push_back({std::string("the runner's ") + what + " unmatched", ends_of(id, runner_writes)});
    };
    path(st.mode.matched() > 0, "servo mode writer", md::TopicId::kServoMode, true);
    path(st.sim.matched() > 0, "sim command writer", md::TopicId::kSimCommand, true);
    path(st.sim_acks.matched() > 0, "sim ack reader", md::TopicId::kSimAck, false);
    path(st.servo_acks.matched() > 0, "servo ack reader", md::TopicId::kServoAck, false);
    path(rec.status_reader().matched() > 0, "servo status reader", md::TopicId::kServoStatus, false);
    path(rec.truth_reader().matched() > 0, "sim truth reader", md::TopicId::kSimTruth, false);
    if (tracking_) {
      path(st.predict.matched() > 0, "predict request writer", md::TopicId::kPredictRequest, true);
      path(st.predict_acks.matched() > 0, "predict ack reader", md::TopicId::kPredictAck, false);
      path(st.pointing.matched() > 0, "pointing request writer", md::TopicId::kPointingRequest, true);
      path(st.pointing_state.matched() > 0, "pointing state reader", md::TopicId::kPointingState, false);
      path(rec.pointing_reader().matched() > 0, "pointing command reader", md::TopicId::kPointingCommand,
           false);
    }
    if (launcher_.find("meridian-autotrack"))
      path(st.acquire.matched() > 0, "autotrack request writer", md::TopicId::kAutotrackRequest, true);
    for (auto& c : commands_unheard()) out.push_back(std::move(c));
    return out;
  }

  /// Every process up with its inputs matched, and every command path of this runner matched.
  void wait_ready() {
    // With DDS Security the processes start one at a time, each with its handshakes (and the repair
    // below may start one again): the bound is four times the plain one.
    const auto bound = secure_ ? 120s : 30s;
    const auto ready_by = steady::now() + bound;
    std::vector<Missing> missing;
    while (steady::now() < ready_by && !meridian::node::stop_requested()) {
      missing = not_ready();
      if (missing.empty()) return;
      fail_if_dead("during start-up");
      if (secure_) repair_secure_start(missing);
      waiter_.wait_for(20ms);
    }
    auto& st = *st_;
    std::string states_seen;
    for (const auto& [k, v] : st.seen) states_seen += " " + k + "=" + msg::to_string(v.state());
    std::string why;
    for (const auto& m : missing) why += (why.empty() ? "" : "; ") + m.what;
    throw std::runtime_error("processes did not come up within " + std::to_string(bound.count()) +
                             " s: " + why + " (states:" + states_seen + ")");
  }

  /// Stops a process and starts it anew (its next start's spec: log, port pinned), noted as the newest start.
  void start_again(meridian::launch::Process& p) {
    p.stop();
    p.respec(spec_of(p.name(), p.starts() + 1));
    p.start();
    last_start_ = steady::now();
  }

  /// Whether the station has heard this very start of a process (its ServiceState, with its pid).
  bool seen_now(const meridian::launch::Process& p) const {
    const auto it = st_->seen.find(p.name());
    return it != st_->seen.end() && it->second.pid() == p.pid();
  }

  /// With DDS Security, a process that has not matched its inputs 8 s after it started is started again (at
  /// most three times): Fast DDS 2.9.1 now and then never delivers the endpoint discovery between two
  /// secure participants that started together, and a new participant is discovered afresh
  /// (docs/security.md). The same for a path of this runner's own unmatched for 8 s: the processes at its
  /// other end are started again (Fast DDS 2.9.1 cannot say which of a topic's readers a writer has
  /// matched, so every one of them). One repair at a time, and only once the station has had 8 s without
  /// a start: each start unmatches its peers for a while, and on a loaded machine the handshakes of seven
  /// participants take longer than 8 s, so repairing everyone at once restarts processes that were only
  /// slow. Before time starts only: nothing has moved, and a lockstep run repeats exactly.
  void repair_secure_start(const std::vector<Missing>& missing) {
    const auto now = steady::now();
    std::set<std::string> unmatched;
    for (const auto& p : launcher_.processes()) {
      auto& since = secure_start_[p->name()];
      if (seen_now(*p) && inputs_matched(p->name())) {
        since.at = {};
        continue;
      }
      if (since.at == steady::time_point{}) since.at = now;
      unmatched.insert(p->name());
    }
    std::set<std::string> still;
    for (const auto& m : missing) {
      if (m.ends.empty()) continue;
      const std::string key = m.key();
      still.insert(key);
      if (runner_path_since_[key] == steady::time_point{}) runner_path_since_[key] = now;
    }
    for (auto it = runner_path_since_.begin(); it != runner_path_since_.end();)
      it = still.count(it->first) ? std::next(it) : runner_path_since_.erase(it);
    if (now - last_start_ < 8s) return;
    auto again = [&](meridian::launch::Process& p, const std::string& why) {
      auto& since = secure_start_[p.name()];
      ++since.tries;
      since.at = {};
      spdlog::warn("{}: {} with DDS Security; starting it again (try {})", p.name(), why, since.tries);
      start_again(p);
    };
    // The process unmatched the longest, if 8 s.
    meridian::launch::Process* oldest = nullptr;
    for (const auto& p : launcher_.processes()) {
      const auto& since = secure_start_[p->name()];
      if (!unmatched.count(p->name()) || since.tries >= kSecureTries || now - since.at < 8s) continue;
      if (!oldest || since.at < secure_start_[oldest->name()].at) oldest = p.get();
    }
    if (oldest) {
      again(*oldest, seen_now(*oldest) ? "inputs not all matched for 8 s" : "not seen for 8 s");
      return;
    }
    // Else a path of the runner's own unmatched the longest, if 8 s: every process at its other end.
    const Missing* path = nullptr;
    steady::time_point path_since{};
    for (const auto& m : missing) {
      if (m.ends.empty()) continue;
      const auto since = runner_path_since_[m.key()];
      if (now - since < 8s || (path && since >= path_since)) continue;
      path = &m;
      path_since = since;
    }
    if (!path) return;
    runner_path_since_.erase(path->key());
    for (const auto& name : path->ends)
      if (auto* p = launcher_.find(name); p && secure_start_[name].tries < kSecureTries)
        again(*p, path->what + " for 8 s");
  }

  /// Asks for a target and waits for its table and the plan made of it. `before_start` with DDS Security:
  /// a plan not made in 8 s starts the predict and pointing services again (twice at most), as
  /// repair_secure_start does for stream inputs (the predict table is of the state class).
  void retarget(const Target& t, bool before_start = false, std::optional<double> from_s = std::nullopt,
                std::optional<double> to_s = std::nullopt) {
    const bool repair = secure_ && before_start;
    for (int attempt = 0;; ++attempt) {
      const bool last = !repair || attempt >= 2;
      if (request_plan(t, last ? 20s : 8s, from_s, to_s)) break;
      if (last) throw std::runtime_error("the pointing service did not plan the predict table within 20 s");
      spdlog::warn("no plan 8 s after the predicts with DDS Security: starting predict and pointing again");
      for (const char* name : {"meridian-predict", "meridian-pointing"}) {
        if (auto* p = launcher_.find(name)) start_again(*p);
      }
      wait_ready();
    }
    spdlog::info("plan: {} ({})", st_->plan_json["strategy"].get<std::string>(),
                 st_->plan_json["events"].dump());
  }

  bool request_plan(const Target& t, std::chrono::seconds plan_wait, std::optional<double> from_s,
                    std::optional<double> to_s) {
    auto& st = *st_;
    msg::TargetRequest r = target_request(t, plan_, epoch_, ++predict_seq_, from_s, to_s);
    r.antenna(st.antenna);
    st.predict.write(r);
    std::string outcome;
    const auto until = steady::now() + 60s;
    while (outcome.empty() && steady::now() < until && !meridian::node::stop_requested()) {
      st.predict_acks.wait(50ms);
      msg::CommandAck a;
      while (st.predict_acks.take(a)) {
        st.ack_log.push_back(a);
        if (a.command_seq() != r.seq()) continue;
        if (a.status() == msg::ACK_REJECTED)
          throw std::runtime_error("predict service refused the target: " + a.reason());
        if (a.status() == msg::ACK_DONE) outcome = a.reason();
      }
    }
    if (outcome.empty())
      throw std::runtime_error("the predict service did not answer the target request in 60 s");
    spdlog::info("predicts: {}", outcome);
    const auto plan_by = steady::now() + plan_wait;
    bool planned = false;
    while (!planned && steady::now() < plan_by && !meridian::node::stop_requested()) {
      st.pointing_state.wait(50ms);
      if (st.take_pointing_state())
        planned = st.plan_json["table_request_seq"].get<std::uint64_t>() == r.seq() &&
                  !st.plan_json["target"].get<std::string>().empty();
    }
    return planned;
  }

  void send_mode(const Event& e, TaiNs t0) {
    msg::ModeCommand mc;
    mc.antenna(st_->antenna);
    mc.seq(++st_->seq);
    mc.tai_ns(t0);
    mc.mode(*e.mode);
    mc.value(e.mode_value_rad);
    mc.at_tai_ns(t0 + meridian::time::nanoseconds(e.at_s));
    mc.source("meridian-scenario");
    st_->mode.write(mc);
    pending_modes_[mc.seq()] = msg::to_string(*e.mode);
  }
  void send_pointing(const Event& e, TaiNs at) {
    msg::PointingRequest r;
    r.antenna(st_->antenna);
    r.seq(++st_->seq);
    r.action(*e.pointing);
    r.value(e.pointing_value);
    r.at_tai_ns(at);
    st_->pointing.write(r);
  }
  void send_acquire(const Event& e, TaiNs at) {
    msg::AcquireRequest r;
    r.antenna(st_->antenna);
    r.seq(++st_->seq);
    r.action(msg::ACQUIRE_START);
    r.then_mode(*e.acquire);
    r.scan_velocity_rad_s(e.scan[0]);
    r.scan_radius_rad(e.scan[1]);
    r.at_tai_ns(at);
    st_->acquire.write(r);
  }

  /// Every timed command scheduled in station time before time starts; in lockstep the sim holds at each
  /// time the station itself is acted on (kill, restart, retarget), so that these happen at an exact tick.
  void schedule() {
    if (!fixed_epoch_) return;
    if (!lockstep_) {
      // A start-up that took past scenario time 0 would send the first commands late (a PROGRAM before
      // any pointing command refused, a pass begun in the middle): the run is refused instead.
      const double late_s =
          meridian::time::seconds(meridian::time::RealClock().now() + kScheduleMarginNs - t0_);
      if (late_s > 0)
        throw std::runtime_error(fmt::format(
            "the predicts, the plan and the schedule took {:.1f} s too long: they must be in place {:.0f} s "
            "before the real-time scenario's time 0, {} s after the station was up; see the processes' logs "
            "in {}",
            late_s, meridian::time::seconds(kScheduleMarginNs), kLeadS, out_.string()));
    }
    std::set<double> hold_times;
    for (const auto& e : plan_.timeline) {
      if (e.mode) send_mode(e, t0_);
      if (e.pointing) send_pointing(e, t0_ + meridian::time::nanoseconds(e.at_s));
      if (e.acquire) send_acquire(e, t0_ + meridian::time::nanoseconds(e.at_s));
      if (lockstep_ && e.acts_on_station()) hold_times.insert(e.at_s);
    }
    // The command class keeps the last 32 samples per antenna: a long scenario's holds and faults go out
    // with at most kSimInFlight unanswered, so that none is overwritten before the sim has read it.
    for (double at : hold_times) {
      const auto seq = st_->send_sim(msg::SIM_HOLD, t0_ + meridian::time::nanoseconds(at));
      holds_[seq] = at;
      sim_unanswered_.insert(seq);
      await_schedule_acks(kSimInFlight);
    }
    send_faults(t0_);
    await_schedule_acks(0);
    if (!faults_.empty()) throw std::runtime_error("the sim did not acknowledge the scenario's faults");
    if (!pending_modes_.empty())
      throw std::runtime_error("the servo did not acknowledge the scenario's commands");
    if (!sim_unanswered_.empty())
      throw std::runtime_error("the sim did not acknowledge the scenario's holds");
    rec_->set_epoch(t0_);
  }

  /// The scenario's faults, each applied by the sim at its tick (scenario time from t0).
  /// Takes the acks of the schedule until at most `in_flight` of the sim's holds and faults (and none of
  /// the servo's timed modes, when 0) are unanswered, or 10 s have passed without an answer.
  void await_schedule_acks(std::size_t in_flight) {
    auto until = steady::now() + 10s;
    auto open = [&] {
      return sim_unanswered_.size() + faults_.size() > in_flight ||
             (in_flight == 0 && !pending_modes_.empty());
    };
    while (open() && steady::now() < until) {
      waiter_.wait_for(20ms);
      for (const auto& a : st_->take_acks(pending_modes_)) {
        const bool fault = faults_.count(a.command_seq()) != 0;
        if (!fault && !sim_unanswered_.count(a.command_seq())) continue;
        if (a.status() == msg::ACK_REJECTED)
          throw std::runtime_error(std::string("the sim refused a ") + (fault ? "fault" : "hold") + ": " +
                                   a.reason());
        faults_.erase(a.command_seq());
        sim_unanswered_.erase(a.command_seq());
        until = steady::now() + 10s;  // answers come: the bound is on silence
      }
    }
  }

  void send_faults(TaiNs t0) {
    for (const auto& f : plan_.faults) {
      msg::SimCommand c;
      c.antenna(st_->antenna);
      c.seq(++st_->seq);
      c.action(msg::SIM_FAULT);
      c.at_tai_ns(t0 + meridian::time::nanoseconds(f.at_s));
      c.axis(f.axis);
      c.parameter(f.parameter);
      c.by_value(f.value.has_value());
      c.factor(f.factor.value_or(1.0));
      c.value(f.value.value_or(0.0));
      st_->sim.write(c);
      faults_.insert(c.seq());
      await_schedule_acks(kSimInFlight);
    }
  }

  /// A station event: kill, restart, retarget. Waits, bounded, for a restarted process to be up again.
  void act(const Event& e, double sim_s) {
    auto& st = *st_;
    if (!e.kill.empty()) {
      if (auto* p = launcher_.find(e.kill)) {
        spdlog::info("t={:.2f} s: killing {}", sim_s, e.kill);
        p->signal(SIGKILL);
        while (p->alive()) std::this_thread::sleep_for(1ms);
        killed_.insert(e.kill);
      }
    }
    if (!e.restart.empty()) {
      if (auto* p = launcher_.find(e.restart)) {
        spdlog::info("t={:.2f} s: restarting {}", sim_s, e.restart);
        const auto old_pid = st.seen.count(e.restart) ? st.seen[e.restart].pid() : 0;
        p->respec(spec_of(e.restart, p->starts() + 1));
        p->start();
        const auto until = steady::now() + 30s;
        auto back = [&] {
          st.take_states();
          const auto it = st.seen.find(e.restart);
          if (it == st.seen.end() || it->second.pid() == old_pid || it->second.pid() != p->pid() ||
              !inputs_matched(e.restart))
            return false;
          // The monitor stays STARTING until its initialization, which waits for 2 s of station time:
          // time held here, it would wait out its 10 s fallback first. Every other process is up first.
          if (it->second.state() == msg::SERVICE_STARTING && e.restart != "meridian-monitor") return false;
          // Lockstep: back once it has heard station time, the newest tick sent again to its new reader
          // while time is held, so that its first station time is that tick in every run.
          if (lockstep_ && reads_clock(e.restart) && it->second.tai_ns() == 0) return false;
          // A restarted gateway counts once the sim has its link again.
          return e.restart != "meridian-gateway" || st.seen["meridian-sim"].state() == msg::SERVICE_ENABLED;
        };
        while (!back() && steady::now() < until) {
          fail_if_dead("while restarting");
          waiter_.wait_for(20ms);
        }
        if (!back()) throw std::runtime_error(e.restart + " did not come back within 30 s of its restart");
      }
    }
    if (e.retarget) {
      spdlog::info("t={:.2f} s: new target {}", sim_s, e.retarget->name());
      retarget(*e.retarget, false, e.retarget_from_s, e.retarget_to_s);
    }
    if (e.readiness) start_readiness(sim_s);
  }

  /// Asks the monitor for its readiness verification and waits, bounded, for it to take the antenna.
  void start_readiness(double sim_s) {
    auto& st = *st_;
    msg::MonitorRequest r;
    r.antenna(st.antenna);
    r.seq(++st.seq);
    r.kind(msg::MONITOR_READINESS);
    r.user("meridian-scenario");
    r.force(true);  // the scenario asked for it where it stands
    // Lockstep: stamped with the event's station time (the sim holds there), at which the run starts.
    if (lockstep_ && fixed_epoch_) r.tai_ns(t0_ + meridian::time::nanoseconds(sim_s));
    spdlog::info("t={:.2f} s: readiness verification", sim_s);
    const auto until = steady::now() + 10s;
    while (st.monitor.matched() == 0 && steady::now() < until) waiter_.wait_for(20ms);
    st.monitor.write(r);
    readiness_asked_ = true;
    while (steady::now() < until) {
      msg::CommandAck a;
      while (st.monitor_acks.take(a)) {
        st.ack_log.push_back(a);
        if (a.command_seq() != r.seq()) continue;
        if (a.status() == msg::ACK_REJECTED)
          throw std::runtime_error("the monitor refused the readiness verification: " + a.reason());
        return;  // accepted: the monitor has the antenna
      }
      fail_if_dead("while asking for the readiness verification");
      waiter_.wait_for(20ms);
    }
    throw std::runtime_error("the monitor did not answer the readiness verification within 10 s");
  }

  /// Records until the sim ends the run (lockstep) or the duration has passed (real time).
  void run_until_the_end() {
    auto& st = *st_;
    bool have_t0 = fixed_epoch_;
    std::size_t next_event = 0;
    auto* sim = launcher_.find("meridian-sim");
    while (!meridian::node::stop_requested() && sim_s_ < plan_.scenario.duration_s()) {
      if (!sim->alive()) {
        if (sim->exit()->exited && sim->exit()->code == 0) break;  // the duration ended
        throw std::runtime_error("meridian-sim exited during the run (" + sim->exit()->text() + "); see " +
                                 (out_ / "meridian-sim.log").string());
      }
      msg::ClockTick tk;
      while (st.clock.take(tk)) {
        if (tk.antenna() != st.antenna) continue;
        if (!have_t0) {
          // Real time without a target: time 0 is the first tick.
          t0_ = epoch_ = tk.tai_ns();
          epoch_utc_ = meridian::time::iso_utc(epoch_);
          have_t0 = true;
          rec_->set_epoch(t0_);
          for (const auto& e : plan_.timeline)
            if (e.mode) send_mode(e, t0_);
          send_faults(t0_);
        }
        sim_s_ = meridian::time::seconds(tk.tai_ns() - t0_);
      }
      if (have_t0 && sim_s_ >= next_resources_s_) {
        sample_resources();
        next_resources_s_ = (std::floor(sim_s_ / kResourcesEveryS) + 1) * kResourcesEveryS;
      }
      for (const auto& a : st.take_acks(pending_modes_)) {
        if (a.command_seq() == start_seq_ && a.status() == msg::ACK_REJECTED)
          throw std::runtime_error("the sim refused to start: " + a.reason());
        const auto it = holds_.find(a.command_seq());
        if (it == holds_.end() || a.status() != msg::ACK_DONE) continue;
        // Held exactly at this event time: act, then let time go on.
        for (const auto& e : plan_.timeline)
          if (e.acts_on_station() && e.at_s == it->second) act(e, it->second);
        st.send_sim(msg::SIM_RESUME);
        holds_.erase(it);
      }
      while (next_event < plan_.timeline.size() && plan_.timeline[next_event].at_s <= sim_s_) {
        const auto& e = plan_.timeline[next_event];
        if (!lockstep_ && e.acts_on_station()) act(e, sim_s_);
        if (!fixed_epoch_ && e.acquire) send_acquire(e, 0);
        if (!fixed_epoch_ && e.pointing) send_pointing(e, 0);
        ++next_event;
      }
      rec_->drain();
      // The sim may end the run (its duration) at any point of this pass: that is the end, not a death.
      if (!sim->alive() && sim->exit()->exited && sim->exit()->code == 0) break;
      fail_if_dead("during the run");
      waiter_.wait_for(20ms);
    }
    sample_resources();  // the last footprint, before anything stops
  }

  /// Every running process's footprint (resources.csv), once a scenario minute.
  void sample_resources() {
    for (const auto& p : launcher_.processes())
      if (p->pid() > 0)
        if (const auto s = sample_process(p->pid())) resources_->add(sim_s_, p->name(), p->pid(), *s);
    resources_csv_.flush();
  }

  /// The sim ends its last tick; then everything else, last started first.
  void finish() {
    auto* sim = launcher_.find("meridian-sim");
    if (!lockstep_) st_->send_sim(msg::SIM_STOP);
    const auto until = steady::now() + 10s;
    while (sim->alive() && steady::now() < until) {
      rec_->drain();
      waiter_.wait_for(5ms);
    }
    if (sim->alive()) st_->send_sim(msg::SIM_STOP);
    rec_->drain();
    launcher_.stop_all();
    rec_->drain();
    st_->take_acks(pending_modes_);
    rec_->close();
  }

  RunResult report(json& summary) {
    auto& rec = *rec_;
    auto& st = *st_;
    // Was the run exact? Every process's own count of lockstep waits that hit their guard, gave up on a
    // peer that was not alive, or answered without an input.
    json processes = json::object();
    std::uint64_t expired = 0, peer_lost = 0, late = 0;
    for (const auto& p : launcher_.processes()) {
      json runs = json::array();
      for (int k = 1; k <= p->starts(); ++k) {
        const json s = read_json_file(out_ / (p->name() + "." + std::to_string(k) + ".stats.json"));
        if (s.is_null()) continue;
        expired += s.value("lockstep_expired", 0ULL);
        peer_lost += s.value("peer_lost", 0ULL);
        late += s.value("late_inputs", 0ULL) + s.value("newer_tick", 0ULL);
        runs.push_back(s);
      }
      processes[p->name()] = {
          {"starts", p->starts()}, {"exit", p->exit() ? p->exit()->text() : "running"}, {"loop_stats", runs}};
    }
    // Every process the scenario did not kill must have stopped cleanly on SIGTERM (exit code 0): a crash
    // or a sanitizer's report at exit fails the run.
    std::string bad_exits;
    for (const auto& p : launcher_.processes()) {
      if (killed_.count(p->name()) || !p->exit()) continue;
      if (!p->exit()->exited || p->exit()->code != 0)
        bad_exits += " " + p->name() + " (" + p->exit()->text() + ")";
    }
    // Lost peers and inputs answered without are explained only by a process the scenario killed.
    const bool peers_explained = (peer_lost == 0 && late == 0) || !killed_.empty();
    const bool exact = lockstep_ && expired == 0 && peers_explained;
    if (tracking_) {
      // The predict error: the RF axis the pointing command alone would give (through the sim's own model
      // of the mount and RF axis) against the true target.
      const meridian::truth::TrueTarget sky(spec_, plan_.station.station);
      auto& truth = rec.truth_records();
      for (std::size_t i = 0; i < truth.size() && i < rec.truth_ticks().size(); ++i) {
        auto& r = truth[i];
        const auto it = rec.commands().find(rec.truth_ticks()[i]);
        if (!r.target_valid || it == rec.commands().end()) continue;
        const auto rf = sky.rf_axis(it->second[0], it->second[1]);
        r.predict_error_rad = meridian::pointing::separation(
            rf, meridian::pointing::direction_from_azel(r.target_az_rad, r.target_el_rad));
      }
    }
    const auto& station = plan_.station.station;
    summary = {
        {"scenario", plan_.name},
        {"station", plan_.station.name},
        {"antenna", st.antenna},
        {"clock", lockstep_ ? "lockstep" : "realtime"},
        {"servo_rate_hz", plan_.rate_hz},
        {"feed_forward", plan_.scenario.has_feed_forward() ? json(plan_.scenario.feed_forward())
                                                           : json(station.servo().rate_feed_forward())},
        {"domain", dom_},
        {"sim_seconds", sim_s_},
        {"wall_seconds", std::chrono::duration<double>(steady::now() - wall_start_).count()},
        {"samples", rec.records().size()},
        {"lockstep_exact", exact},
        {"lockstep_waits_expired", expired},
        {"lockstep_peers_lost", peer_lost},
        {"lockstep_late_inputs", late},
        {"servo_status_gaps", rec.status_gaps()},
        {"processes", processes},
        {"segments", json::array()},
        {"acks", st.ack_log}};
    summary["resources"] = resources_->summary();
    summary["epoch_utc"] = epoch_utc_;
    summary["epoch_tai_ns"] = epoch_;
    if (tracking_) {
      summary["target"] = plan_.target->name();
      const auto& truth = plan_.scenario.truth();
      summary["truth"] = {{"time_error_s", truth.time_error_s()},
                          {"time_error_rate", truth.time_error_rate()},
                          {"rf_misalignment_deg", std::vector<double>(truth.rf_misalignment_deg().begin(),
                                                                      truth.rf_misalignment_deg().end())}};
      summary["plan"] = st.plan_json;
      summary["conditions"] = st.alarm_log;
      summary["autotrack"] = st.autotrack_log;
      if (st.estimate) summary["estimate"] = estimate_json(*st.estimate);
    }
    if (readiness_asked_) {
      // The readiness verification's report (readiness.json), or why there is none.
      json rep =
          st.readiness_report.empty()
              ? json{{"verdict", "NOT_READY"}, {"message", "no readiness report before the end of the run"}}
              : json::parse(st.readiness_report);
      std::ofstream(out_ / "readiness.json") << rep.dump(2) << "\n";
      summary["readiness"] = rep;
    }
    // The monitor's alarms, in scenario time (from the epoch).
    summary["alarms"] = json::array();
    for (const auto& [key, a] : st.episodes) {
      auto rel = [&](TaiNs t) {
        return t == 0 ? json(nullptr) : json(static_cast<double>(t - epoch_) * 1e-9);
      };
      auto bare = [](const char* idl) {  // SEVERITY_CRITICAL -> CRITICAL
        const std::string s = idl;
        return s.substr(s.find('_') + 1);
      };
      summary["alarms"].push_back(
          {{"code", a.code()},
           {"component", a.component()},
           {"severity", bare(msg::to_string(a.highest()))},
           {"raised_s", rel(a.raised_tai_ns())},
           {"cleared_s", rel(a.cleared_tai_ns())},
           {"acknowledged_by", a.acknowledged_by().empty() ? json(nullptr) : json(a.acknowledged_by())},
           {"action", bare(msg::to_string(a.action()))},
           {"action_result", a.action_result()},
           {"text", a.text()}});
    }
    for (const auto& seg : segments(plan_)) {
      auto f = meridian::tools::segment_figures(rec.records(), seg);
      meridian::tools::add_tracking(rec.truth_records(), seg, f);
      summary["segments"].push_back(meridian::tools::segment_json(seg, f));
    }
    std::ofstream(out_ / "summary.json") << summary.dump(2) << "\n";
    print_run(summary, rec.records(), rec.truth_records(), epoch_);
    std::printf("sim %.1f s in %.1f s wall (%.1f sim s per wall s), %zu samples -> %s/summary.json\n", sim_s_,
                summary["wall_seconds"].get<double>(), sim_s_ / summary["wall_seconds"].get<double>(),
                rec.records().size(), out_.c_str());
    if (o_.record) {
      // The post-pass report from the recording (and this summary).
      try {
        const auto r = meridian::tools::write_pass_report(out_, out_ / "report");
        std::printf("pass report: %s\n", r.html.c_str());
      } catch (const std::exception& e) {
        spdlog::warn("no pass report: {}", e.what());
      }
    }
    if (!bad_exits.empty()) {
      spdlog::error("processes did not stop cleanly:{}; see their logs in {}", bad_exits, out_.string());
      return RunResult::kFailed;
    }
    if (lockstep_ && !exact) {
      spdlog::error(
          "lockstep run NOT exact: {} wait(s) hit the lockstep guard, {} gave up on a peer that was not "
          "alive, {} input(s) were answered without{}; its figures do not repeat (see the processes' "
          "logs and stats in {})",
          expired, peer_lost, late, peers_explained ? "" : " and no process was killed", out_.string());
      return RunResult::kNotExact;
    }
    return RunResult::kOk;
  }

  const Plan& plan_;
  const RunOptions& o_;
  const steady::time_point wall_start_ = steady::now();
  const fs::path out_;
  const bool lockstep_, tracking_, fixed_epoch_;
  std::optional<meridian::launch::DomainLease> lease_;
  std::uint32_t dom_ = 0;
  std::uint16_t port_ = 0;
  TaiNs epoch_ = 0, t0_ = 0;
  std::string epoch_utc_;
  std::map<std::string, std::vector<std::string>> extra_;
  meridian::dds::ProcessSet started_ = 0;
  meridian::scenario::TruthSpec spec_;
  meridian::launch::Launcher launcher_;
  meridian::node::Waiter waiter_;
  Station* st_ = nullptr;
  Recorder* rec_ = nullptr;
  std::map<std::uint64_t, std::string> pending_modes_;
  std::map<std::uint64_t, double> holds_;   // hold command seq -> scenario time
  std::uint64_t start_seq_ = 0;             // the seq of SIM_START (its refusal ends the run)
  std::set<std::uint64_t> faults_;          // fault commands not yet acknowledged
  std::set<std::uint64_t> sim_unanswered_;  // hold commands not yet acknowledged
  static constexpr std::size_t kSimInFlight = 16;
  // Real time: scenario time 0 at least this long after the station is up (whole seconds), and the
  // predicts, the plan and the schedule in place this long before it.
  static constexpr std::int64_t kLeadS = 4;
  static constexpr TaiNs kScheduleMarginNs = 1'000'000'000;
  bool readiness_asked_ = false;
  std::set<std::string> killed_;
  std::uint64_t predict_seq_ = 0;
  double sim_s_ = 0.0;
  static constexpr double kResourcesEveryS = 60.0;
  std::ofstream resources_csv_;
  std::optional<ResourceLog> resources_;
  double next_resources_s_ = 0.0;
};

}  // namespace

RunResult run(const Plan& plan, const RunOptions& o, json& summary) {
  Run r(plan, o);
  return r.go(summary);
}

}  // namespace meridian::scenario
