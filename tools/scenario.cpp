// meridian-scenario: runs a scripted scenario with every process it needs as a real process on a fresh
// DDS domain, records what happened and writes DIR/summary.json.
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>
#include <CLI/CLI.hpp>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <thread>

#include "config/station.hpp"
#include "config/text_proto.hpp"
#include "dds/service.hpp"
#include "google/protobuf/text_format.h"
#include "scenario.pb.h"
#include "scenario_metrics.hpp"
#include "servo_core.hpp"
#include "topic_json.hpp"
#include "true_target.hpp"

namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;
namespace msg = meridian::msg;
namespace topic = meridian::dds::topic;
using meridian::dds::QosClass;
using meridian::tools::json;

constexpr const char* kEpoch = "2026-01-01T00:00:00Z";

class Process {
 public:
  Process(std::string name, std::vector<std::string> argv, fs::path log)
      : name_(std::move(name)), argv_(std::move(argv)), log_(std::move(log)) {}
  void start() {
    pid_ = fork();
    if (pid_ == 0) {
      const int fd = open(log_.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
      if (fd >= 0) {
        dup2(fd, 1);
        dup2(fd, 2);
      }
      std::vector<char*> args;
      for (auto& a : argv_) args.push_back(a.data());
      args.push_back(nullptr);
      execv(args[0], args.data());
      _exit(127);
    }
  }
  void stop(int sig = SIGTERM) {
    if (pid_ <= 0) return;
    kill(pid_, sig);
    for (int i = 0; i < 100; ++i) {
      int st = 0;
      if (waitpid(pid_, &st, WNOHANG) == pid_) {
        pid_ = -1;
        return;
      }
      std::this_thread::sleep_for(30ms);
    }
    kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
    pid_ = -1;
  }
  bool alive() {
    if (pid_ <= 0) return false;
    int st = 0;
    if (waitpid(pid_, &st, WNOHANG) == pid_) {
      pid_ = -1;
      return false;
    }
    return true;
  }
  const std::string& name() const { return name_; }
  ~Process() { stop(); }

 private:
  std::string name_;
  std::vector<std::string> argv_;
  fs::path log_;
  pid_t pid_ = -1;
};

std::uint16_t free_port() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  socklen_t len = sizeof a;
  if (bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
      getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) != 0) {
    close(fd);
    throw std::runtime_error("cannot find a free TCP port");
  }
  close(fd);
  return ntohs(a.sin_port);
}

std::string read_file(const fs::path& p) {
  std::ifstream in(p);
  if (!in) throw std::runtime_error("cannot read " + p.string());
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

fs::path resolve(const fs::path& p, const fs::path& base) {
  if (p.is_absolute()) return p;
  for (fs::path dir = base; !dir.empty(); dir = dir.parent_path()) {
    if (fs::exists(dir / p)) return dir / p;
    if (dir == dir.parent_path()) break;
  }
  return fs::absolute(p);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"meridian-scenario: run a scripted scenario over real processes"};
  std::string scenario_path, out_dir;
  int domain = -1;
  std::string mode_override;
  double noise_override = -1.0;
  app.add_option("scenario", scenario_path, "scenario file (deploy/scenarios/*.pbtxt)")->required();
  app.add_option("--track-mode", mode_override,
                 "the mode timeline entries \"TRACK\" stand for (compare_modes runs)");
  app.add_option("--receiver-noise-mrad", noise_override,
                 "overrides the receiver noise (compare_modes runs)");
  app.add_option("--out", out_dir, "output folder")->required();
  app.add_option("--domain", domain, "DDS domain (default: derived from the pid, 100..199)");
  CLI11_PARSE(app, argc, argv);
  meridian::dds::install_stop_handlers();
  const auto wall_start = std::chrono::steady_clock::now();
  try {
    meridian::scenario::Scenario sc;
    meridian::config::TextProtoFile file(scenario_path, sc);
    if (!(sc.duration_s() > 0)) throw file.error("duration_s", "must be > 0");
    if (sc.station().empty()) throw file.error("station", "missing");
    if (sc.clock() == meridian::scenario::CLOCK_UNSET) throw file.error("clock", "LOCKSTEP or REALTIME");
    const fs::path station_path = resolve(sc.station(), fs::absolute(scenario_path).parent_path());
    const auto station = meridian::config::load_station(station_path.string());
    const std::string antenna = station.station.name();
    const bool lockstep = sc.clock() == meridian::scenario::LOCKSTEP;
    const double rate_hz = sc.servo_rate_hz() > 0 ? sc.servo_rate_hz() : station.station.servo().rate_hz();
    const fs::path scenario_dir = fs::absolute(scenario_path).parent_path();
    std::string epoch_utc = sc.has_start_utc() ? sc.start_utc() : kEpoch;
    meridian::time::TaiNs epoch_tai = 0;
    try {
      epoch_tai = meridian::time::parse_iso_utc(epoch_utc);
    } catch (const std::exception& e) {
      throw file.error("start_utc", e.what());
    }
    if (sc.clock() == meridian::scenario::REALTIME) {
      // Real time: scenario time 0 is now (the sim runs on the system clock), whole seconds, a little
      // ahead so that the predicts and the plan are ready before it.
      const auto now = meridian::time::RealClock().now();
      epoch_tai = (now / meridian::time::kNsPerSecond + 15) * meridian::time::kNsPerSecond;
      epoch_utc = meridian::time::iso_utc(epoch_tai);
      if (sc.has_start_utc())
        spdlog::warn("start_utc is ignored in real time: scenario time 0 is {}", epoch_utc);
    }
    // A target with its files read in, checked to name exactly one kind.
    auto inline_target = [&](meridian::scenario::Target t, const std::string& where) {
      try {
        if (t.has_tle_file()) t.set_tle(read_file(resolve(t.tle_file(), scenario_dir)));
        if (t.has_env_file()) t.set_env(read_file(resolve(t.env_file(), scenario_dir)));
      } catch (const std::exception& e) {
        throw file.error(where, e.what());
      }
      t.clear_tle_file();
      t.clear_env_file();
      const int kinds = (t.has_tle() ? 1 : 0) + (t.has_ra_deg() || t.has_dec_deg() ? 1 : 0) +
                        (t.has_circular() ? 1 : 0) + (t.has_env() ? 1 : 0);
      if (kinds != 1)
        throw file.error(where, "exactly one of tle(_file), ra_deg/dec_deg, circular, env(_file)");
      return t;
    };
    const bool tracking = sc.has_target();
    meridian::scenario::Target target;
    if (tracking) target = inline_target(sc.target(), "target");
    std::map<const meridian::scenario::Command*, meridian::scenario::Target> retargets;
    struct Timed {
      double at_s;
      const meridian::scenario::Command* cmd;
    };
    std::vector<Timed> timeline;
    for (int i = 0; i < sc.timeline_size(); ++i) {
      const auto& c = sc.timeline(i);
      const std::string where = "timeline[" + std::to_string(i) + "]";
      if (!(c.at_s() >= 0 && c.at_s() <= sc.duration_s()))
        throw file.error(where + ".at_s", "must be within [0, duration_s]");
      meridian::servo::ServoMode m;
      if (c.has_mode() && c.mode() == "TRACK") {
        if (mode_override.empty() && sc.compare_modes_size() == 0)
          throw file.error(where + ".mode", "TRACK stands for each of compare_modes; none given");
        if (!mode_override.empty()) sc.mutable_timeline(i)->set_mode(mode_override);
      }
      if (c.has_mode() && c.mode() != "TRACK" && !meridian::servo::parse_mode(c.mode().c_str(), m))
        throw file.error(where + ".mode", "unknown mode '" + c.mode() + "'");
      if (c.has_acquire() && c.acquire() != "AUTOTRACK" && c.acquire() != "AUGMENT")
        throw file.error(where + ".acquire", "AUTOTRACK or AUGMENT");
      if (!c.has_mode() && !c.has_kill() && !c.has_restart() && !c.has_retarget() && !c.has_pointing() &&
          !c.has_label() && !c.has_acquire())
        throw file.error(where, "needs mode, kill, restart, retarget, pointing or a label");
      if ((c.has_retarget() || c.has_pointing()) && !tracking)
        throw file.error(where, "retarget and pointing commands need a scenario target");
      if (c.has_retarget()) retargets[&c] = inline_target(c.retarget(), where + ".retarget");
      static const char* kActions[] = {"FOLLOW",        "RELEASE",    "TIME_BIAS",
                                       "POSITION_BIAS", "SCAN_START", "SCAN_STOP"};
      if (c.has_pointing() &&
          std::find(std::begin(kActions), std::end(kActions), c.pointing()) == std::end(kActions))
        throw file.error(where + ".pointing",
                         "one of FOLLOW, RELEASE, TIME_BIAS, POSITION_BIAS, SCAN_START, SCAN_STOP");
      timeline.push_back({c.at_s(), &c});
    }
    std::stable_sort(timeline.begin(), timeline.end(),
                     [](const Timed& a, const Timed& b) { return a.at_s < b.at_s; });

    fs::create_directories(out_dir);
    const std::uint32_t dom =
        domain >= 0 ? static_cast<std::uint32_t>(domain) : 100 + static_cast<std::uint32_t>(getpid() % 100);
    const std::uint16_t port = free_port();
    const fs::path bin = fs::canonical("/proc/self/exe").parent_path();
    if (sc.compare_modes_size() > 0 && mode_override.empty()) {
      // The comparison: every mode with the receiver noise and without it, one run each on its own domain.
      json cmp = {{"scenario", sc.name()}, {"segment", "track"}, {"modes", json::object()}};
      int k = 0;
      for (const auto& m : sc.compare_modes()) {
        json entry;
        for (const bool noiseless : {false, true}) {
          const std::string sub = m + (noiseless ? "-noiseless" : "");
          std::string cmd = (bin / "meridian-scenario").string() + " " +
                            fs::absolute(scenario_path).string() + " --out " +
                            (fs::path(out_dir) / sub).string() + " --domain " + std::to_string(dom + k++) +
                            " --track-mode " + m + (noiseless ? " --receiver-noise-mrad 0" : "") + " > " +
                            (fs::path(out_dir) / (sub + ".log")).string() + " 2>&1";
          spdlog::info("compare: {} {}", m, noiseless ? "without receiver noise" : "with receiver noise");
          if (std::system(cmd.c_str()) != 0)
            throw std::runtime_error("compare run " + sub + " failed; see " + out_dir + "/" + sub + ".log");
          std::ifstream in(fs::path(out_dir) / sub / "summary.json");
          const json r = json::parse(in);
          for (const auto& seg : r["segments"]) {
            if (seg["label"] != "track") continue;
            entry[noiseless ? "noiseless" : "measured"] = seg;
          }
        }
        if (!entry.contains("measured") || !entry.contains("noiseless"))
          throw std::runtime_error("compare: the scenario needs a segment labelled \"track\"");
        const auto& a = entry["measured"];
        const auto& b = entry["noiseless"];
        auto part = [](double total, double rest) {
          return std::sqrt(std::max(0.0, total * total - rest * rest));
        };
        entry["tracking_error_rms_mrad"] = a["tracking_error_rms_mrad"];
        entry["tracking_error_max_mrad"] = a["tracking_error_max_mrad"];
        entry["parts"] = {
            {"servo_lag_rms_mrad", b["servo_error_rms_mrad"]},
            {"predict_error_rms_mrad", a.at("predict_error_rms_mrad")},
            {"predict_error_max_mrad", a.at("predict_error_max_mrad")},
            {"without_receiver_noise_rms_mrad", b["tracking_error_rms_mrad"]},
            {"receiver_noise_response_rms_mrad",
             part(a["tracking_error_rms_mrad"].get<double>(), b["tracking_error_rms_mrad"].get<double>())}};
        cmp["modes"][m] = entry;
      }
      std::ofstream(fs::path(out_dir) / "summary.json") << cmp.dump(2) << "\n";
      std::printf("%-10s %10s %10s %10s %10s %10s\n", "mode", "track_rms", "track_max", "noise_rms",
                  "nonoise_rms", "servo_rms");
      for (const auto& [m, e] : cmp["modes"].items())
        std::printf("%-10s %10.4f %10.4f %10.4f %10.4f %10.4f\n", m.c_str(),
                    e["tracking_error_rms_mrad"].get<double>(), e["tracking_error_max_mrad"].get<double>(),
                    e["parts"]["receiver_noise_response_rms_mrad"].get<double>(),
                    e["parts"]["without_receiver_noise_rms_mrad"].get<double>(),
                    e["parts"]["servo_lag_rms_mrad"].get<double>());
      std::printf("(mrad, segment \"track\") -> %s/summary.json\n", out_dir.c_str());
      return 0;
    }
    const std::string clock = lockstep ? "sim" : "real";
    const std::string rate = std::to_string(rate_hz);
    std::vector<std::string> initial = {"0", "0"};
    if (sc.initial().axis_deg_size() == 2)
      initial = {std::to_string(sc.initial().axis_deg(0)), std::to_string(sc.initial().axis_deg(1))};
    const std::vector<std::string> common = {"--station", station_path.string(), "--domain",
                                             std::to_string(dom)};
    auto args = [&](const std::string& exe, std::vector<std::string> extra) {
      std::vector<std::string> a = {(bin / exe).string()};
      a.insert(a.end(), common.begin(), common.end());
      a.insert(a.end(), extra.begin(), extra.end());
      return a;
    };
    std::map<std::string, std::unique_ptr<Process>> procs;
    std::vector<std::string> sim_args = {
        "--clock",      clock,         "--port",  std::to_string(port), "--rate-hz", rate,
        "--wait-start", "--start-utc", epoch_utc, "--initial-deg",      initial[0],  initial[1]};
    meridian::scenario::TruthSpec spec;
    if (tracking) {
      // The truth the sim computes tracking errors against, independent of the predicts.
      *spec.mutable_target() = target;
      *spec.mutable_truth() = sc.truth();
      if (noise_override >= 0) spec.mutable_truth()->set_receiver_noise_mrad(noise_override);
      spec.set_epoch_utc(epoch_utc);
      std::string text;
      google::protobuf::TextFormat::PrintToString(spec, &text);
      const fs::path truth_path = fs::absolute(fs::path(out_dir) / "true_target.pbtxt");
      std::ofstream(truth_path) << text;
      sim_args.push_back("--truth");
      sim_args.push_back(truth_path.string());
      procs["meridian-predict"] = std::make_unique<Process>("meridian-predict", args("meridian-predict", {}),
                                                            fs::path(out_dir) / "meridian-predict.log");
      bool receiver = !mode_override.empty();
      for (const auto& t : timeline) {
        receiver = receiver || t.cmd->has_acquire() ||
                   (t.cmd->has_mode() && (t.cmd->mode() == "AUTOTRACK" || t.cmd->mode() == "AUGMENT"));
      }
      if (receiver) {
        procs["meridian-autotrack"] =
            std::make_unique<Process>("meridian-autotrack", args("meridian-autotrack", {}),
                                      fs::path(out_dir) / "meridian-autotrack.log");
        procs["meridian-augment"] =
            std::make_unique<Process>("meridian-augment", args("meridian-augment", {"--rate-hz", rate}),
                                      fs::path(out_dir) / "meridian-augment.log");
      }
      procs["meridian-pointing"] = std::make_unique<Process>(
          "meridian-pointing", args("meridian-pointing", {"--clock", clock, "--rate-hz", rate}),
          fs::path(out_dir) / "meridian-pointing.log");
    }
    procs["meridian-sim"] = std::make_unique<Process>("meridian-sim", args("meridian-sim", sim_args),
                                                      fs::path(out_dir) / "meridian-sim.log");
    procs["meridian-gateway"] = std::make_unique<Process>(
        "meridian-gateway", args("meridian-gateway", {"--port", std::to_string(port)}),
        fs::path(out_dir) / "meridian-gateway.log");
    procs["meridian-servo"] = std::make_unique<Process>(
        "meridian-servo",
        args("meridian-servo",
             sc.has_feed_forward()
                 ? std::vector<std::string>{"--clock", clock, "--rate-hz", rate, "--feed-forward",
                                            sc.feed_forward() ? "on" : "off"}
                 : std::vector<std::string>{"--clock", clock, "--rate-hz", rate}),
        fs::path(out_dir) / "meridian-servo.log");

    meridian::dds::Participant p(station.profiles_path, dom, "meridian-scenario");
    auto states = p.reader<msg::ServiceStatePubSubType>(topic::kServiceState, QosClass::kState);
    auto status = p.reader<msg::ServoStatusPubSubType>(topic::kServoStatus, QosClass::kRecordTelemetry);
    auto clock_reader = p.reader<msg::ClockTickPubSubType>(topic::kClock, QosClass::kControl);
    auto truth_reader = p.reader<msg::SimTruthPubSubType>(topic::kSimTruth, QosClass::kRecordControl);
    auto acks = p.reader<msg::CommandAckPubSubType>(topic::kServoAck, QosClass::kCommand);
    auto mode_writer = p.writer<msg::ModeCommandPubSubType>(topic::kServoMode, QosClass::kCommand);
    auto sim_writer = p.writer<msg::SimCommandPubSubType>(topic::kSimCommand, QosClass::kCommand);
    auto predict_writer = p.writer<msg::TargetRequestPubSubType>(topic::kPredictRequest, QosClass::kCommand);
    auto predict_acks = p.reader<msg::CommandAckPubSubType>(topic::kPredictAck, QosClass::kCommand);
    auto pointing_writer =
        p.writer<msg::PointingRequestPubSubType>(topic::kPointingRequest, QosClass::kCommand);
    auto pointing_acks = p.reader<msg::CommandAckPubSubType>(topic::kPointingAck, QosClass::kCommand);
    auto pointing_state = p.reader<msg::PointingStatePubSubType>(topic::kPointingState, QosClass::kState);
    auto pointing_cmds =
        p.reader<msg::AxisCommandPubSubType>(topic::kPointingCommand, QosClass::kRecordControl);
    auto alarms = p.reader<msg::AlarmPubSubType>(topic::kAlarm, QosClass::kState);
    auto acquire_writer =
        p.writer<msg::AcquireRequestPubSubType>(topic::kAutotrackRequest, QosClass::kCommand);
    auto acquire_acks = p.reader<msg::CommandAckPubSubType>(topic::kAutotrackAck, QosClass::kCommand);
    auto autotrack_state = p.reader<msg::AutotrackStatePubSubType>(topic::kAutotrackState, QosClass::kState);
    for (auto& [n, proc] : procs) proc->start();

    // Every process up and every command path matched before time starts.
    std::map<std::string, std::string> seen;
    bool ready = false;
    const auto ready_by = std::chrono::steady_clock::now() + 30s;
    while (std::chrono::steady_clock::now() < ready_by) {
      msg::ServiceState s;
      while (states.take(s)) seen[s.service()] = meridian::tools::state_text(s.state());
      // Ready: the sim has its gateway, the servo has matched its encoder, drive and clock paths, and this
      // runner hears the topics it records and commands.
      ready = seen["meridian-sim"] == "ENABLED" && seen.count("meridian-gateway") &&
              seen.count("meridian-servo") && seen["meridian-servo"] != "STARTING" &&
              mode_writer.matched() > 0 && sim_writer.matched() > 0 && status.matched() > 0 &&
              truth_reader.matched() > 0 && acks.matched() > 0 &&
              (!tracking ||
               (seen.count("meridian-predict") && seen.count("meridian-pointing") &&
                predict_writer.matched() > 0 && predict_acks.matched() > 0 && pointing_writer.matched() > 0 &&
                pointing_state.matched() > 0 && pointing_cmds.matched() > 0));
      for (const auto& [n, proc] : procs) ready = ready && seen.count(n);
      if (procs.count("meridian-autotrack")) ready = ready && acquire_writer.matched() > 0;
      if (ready) break;
      for (auto& [n, proc] : procs) {
        if (!proc->alive())
          throw std::runtime_error(n + " exited during start-up; see " + out_dir + "/" + n + ".log");
      }
      std::this_thread::sleep_for(20ms);
    }
    if (!ready) {
      std::string states_seen;
      for (const auto& [k, v] : seen) states_seen += " " + k + "=" + v;
      throw std::runtime_error("processes did not come up within 30 s (states:" + states_seen + ")");
    }
    std::this_thread::sleep_for(300ms);  // the ack path

    const meridian::time::TaiNs epoch = epoch_tai;
    std::uint64_t cmd_seq = 1000;
    std::vector<json> ack_log;
    std::vector<json> alarm_log;
    std::vector<json> autotrack_log;
    json plan_json;
    std::uint64_t predict_seq = 0;
    auto request_target = [&](const meridian::scenario::Target& t) {
      msg::TargetRequest r;
      r.antenna(antenna);
      r.tai_ns(epoch);
      r.seq(++predict_seq);
      r.name(t.name());
      if (t.has_tle()) {
        r.kind(msg::TARGET_TLE);
        r.text(t.tle());
      } else if (t.has_env()) {
        r.kind(msg::TARGET_ENV);
        r.text(t.env());
      } else if (t.has_circular()) {
        r.kind(msg::TARGET_CIRCULAR);
        r.circular_height_km(t.circular().height_km());
        r.circular_cross_track_km(t.circular().cross_track_km());
        r.circular_track_az_rad(t.circular().track_az_deg() * meridian::config::kDegToRad);
        r.circular_tca_tai_ns(epoch + meridian::time::nanoseconds(t.circular().tca_s()));
      } else {
        r.kind(msg::TARGET_STAR);
        r.ra_rad(t.ra_deg() * meridian::config::kDegToRad);
        r.dec_rad(t.dec_deg() * meridian::config::kDegToRad);
      }
      r.from_tai_ns(epoch + meridian::time::nanoseconds(sc.predict_from_s()));
      r.to_tai_ns(sc.predict_to_s() > 0 ? epoch + meridian::time::nanoseconds(sc.predict_to_s()) : 0);
      predict_writer.write(r);
      return r.seq();
    };
    auto take_pointing_state = [&] {
      msg::PointingState ps;
      bool got = false;
      while (pointing_state.take(ps)) {
        if (ps.antenna() != antenna) continue;
        plan_json = meridian::tools::to_json(ps);
        got = true;
      }
      return got;
    };
    if (tracking) {
      // Predicts first, then the plan: both exist before time starts, so a lockstep run repeats exactly.
      const std::uint64_t seq = request_target(target);
      std::string outcome;
      const auto until = std::chrono::steady_clock::now() + 60s;
      while (outcome.empty() && std::chrono::steady_clock::now() < until) {
        predict_acks.wait(50ms);
        msg::CommandAck a;
        while (predict_acks.take(a)) {
          ack_log.push_back(meridian::tools::to_json(a));
          if (a.command_seq() != seq) continue;
          if (a.status() == msg::ACK_REJECTED)
            throw std::runtime_error("predict service refused the target: " + a.reason());
          if (a.status() == msg::ACK_DONE) outcome = a.reason();
        }
      }
      if (outcome.empty())
        throw std::runtime_error("the predict service did not answer the target request in 60 s");
      spdlog::info("predicts: {}", outcome);
      const auto plan_by = std::chrono::steady_clock::now() + 20s;
      bool planned = false;
      while (!planned && std::chrono::steady_clock::now() < plan_by) {
        pointing_state.wait(50ms);
        if (take_pointing_state())
          planned = plan_json["table_request_seq"].get<std::uint64_t>() == seq &&
                    !plan_json["target"].get<std::string>().empty();
      }
      if (!planned)
        throw std::runtime_error("the pointing service did not plan the predict table within 20 s");
      spdlog::info("plan: {} ({})", plan_json["strategy"].get<std::string>(), plan_json["events"].dump());
    }
    std::map<std::uint64_t, std::string> pending_acks;
    auto send_mode = [&](const meridian::scenario::Command& c, meridian::time::TaiNs t0) {
      meridian::servo::ServoMode m;
      meridian::servo::parse_mode(c.mode().c_str(), m);
      msg::ModeCommand mc;
      mc.antenna(antenna);
      mc.seq(++cmd_seq);
      mc.tai_ns(t0);
      mc.mode(static_cast<msg::ServoMode>(static_cast<int>(m)));
      for (int i = 0; i < 2 && i < c.value_deg_size(); ++i)
        mc.value()[static_cast<std::size_t>(i)] = c.value_deg(i) * meridian::config::kDegToRad;
      mc.at_tai_ns(t0 + meridian::time::nanoseconds(c.at_s()));
      mc.source("meridian-scenario");
      mode_writer.write(mc);
      pending_acks[mc.seq()] = c.mode();
    };
    auto drain_acks = [&] {
      msg::CommandAck a;
      while (acks.take(a)) {
        ack_log.push_back(meridian::tools::to_json(a));
        if (a.status() != msg::ACK_DONE) pending_acks.erase(a.command_seq());
        if (a.status() == msg::ACK_REJECTED)
          spdlog::warn("command {} refused: {}", a.command_seq(), a.reason());
      }
      while (pointing_acks.take(a)) {
        ack_log.push_back(meridian::tools::to_json(a));
        if (a.status() == msg::ACK_REJECTED)
          spdlog::warn("pointing request {} refused: {}", a.command_seq(), a.reason());
      }
      while (predict_acks.take(a)) {
        ack_log.push_back(meridian::tools::to_json(a));
        if (a.status() == msg::ACK_REJECTED)
          spdlog::warn("target request {} refused: {}", a.command_seq(), a.reason());
      }
      while (acquire_acks.take(a)) {
        ack_log.push_back(meridian::tools::to_json(a));
        spdlog::info("acquisition {}: {}", meridian::tools::ack_text(a.status()), a.reason());
      }
      msg::AutotrackState as;
      while (autotrack_state.take(as)) {
        autotrack_log.push_back({{"tai_ns", as.tai_ns()}, {"phase", as.phase()}, {"text", as.text()}});
      }
      msg::Alarm al;
      while (alarms.take(al)) alarm_log.push_back(meridian::tools::to_json(al));
      take_pointing_state();
    };
    // Pointing requests and acquisitions, scheduled in station time (at = 0: at once).
    auto send_pointing = [&](const meridian::scenario::Command& c, meridian::time::TaiNs at) {
      msg::PointingRequest r;
      r.antenna(antenna);
      r.seq(++cmd_seq);
      const std::string& a = c.pointing();
      r.action(a == "FOLLOW"          ? msg::POINTING_FOLLOW
               : a == "RELEASE"       ? msg::POINTING_RELEASE
               : a == "TIME_BIAS"     ? msg::POINTING_TIME_BIAS
               : a == "POSITION_BIAS" ? msg::POINTING_POSITION_BIAS
               : a == "SCAN_START"    ? msg::POINTING_SCAN_START
                                      : msg::POINTING_SCAN_STOP);
      for (int i = 0; i < 2 && i < c.pointing_value_size(); ++i) {
        const double v = c.pointing_value(i);
        r.value()[static_cast<std::size_t>(i)] = a == "TIME_BIAS" ? v : v * meridian::config::kDegToRad;
      }
      r.at_tai_ns(at);
      pointing_writer.write(r);
    };
    auto send_acquire = [&](const meridian::scenario::Command& c, meridian::time::TaiNs at) {
      msg::AcquireRequest r;
      r.antenna(antenna);
      r.seq(++cmd_seq);
      r.action(msg::ACQUIRE_START);
      r.then_mode(c.acquire() == "AUTOTRACK" ? 4 : 5);
      if (c.pointing_value_size() == 2) {
        r.scan_velocity_rad_s(c.pointing_value(0) * meridian::config::kDegToRad);
        r.scan_radius_rad(c.pointing_value(1) * meridian::config::kDegToRad);
      }
      r.at_tai_ns(at);
      acquire_writer.write(r);
    };
    meridian::time::TaiNs t0 = epoch;
    // A tracking scenario in real time also counts from its epoch (the predicts were asked for it).
    const bool fixed_epoch = lockstep || tracking;
    if (fixed_epoch) {
      // Every timed command is scheduled in station time before time starts (lockstep: a run repeats
      // exactly).
      for (const auto& t : timeline) {
        if (t.cmd->has_mode()) send_mode(*t.cmd, t0);
        if (t.cmd->has_pointing()) send_pointing(*t.cmd, t0 + meridian::time::nanoseconds(t.at_s));
        if (t.cmd->has_acquire()) send_acquire(*t.cmd, t0 + meridian::time::nanoseconds(t.at_s));
      }
      const auto until = std::chrono::steady_clock::now() + 10s;
      while (!pending_acks.empty() && std::chrono::steady_clock::now() < until) {
        acks.wait(50ms);
        drain_acks();
      }
      if (!pending_acks.empty())
        throw std::runtime_error("the servo did not acknowledge the scenario's commands");
    }
    msg::SimCommand start;
    start.antenna(antenna);
    start.seq(1);
    start.action(msg::SIM_START);
    sim_writer.write(start);

    std::vector<meridian::tools::Record> records;
    std::size_t next_event = 0;
    bool have_t0 = fixed_epoch;
    double sim_s = 0.0;
    std::ofstream csv(fs::path(out_dir) / "servo_status.csv");
    csv << "tick,t_s,mode,cmd1_rad,angle1_rad,err1_rad,drive1_ma,cmd2_rad,angle2_rad,err2_rad,drive2_ma\n";
    csv.precision(12);
    std::ofstream truth_csv(fs::path(out_dir) / "truth.csv");
    truth_csv << "tick,t_s,angle1_rad,rate1_rad_s,brake1,angle2_rad,rate2_rad_s,brake2,watchdog,link_up,"
                 "target_valid,target_az_rad,target_el_rad,rf_az_rad,rf_el_rad,pointing_error_rad\n";
    truth_csv.precision(12);
    std::vector<meridian::tools::TruthRecord> truth_records;
    std::vector<std::uint64_t> truth_ticks;
    std::map<std::uint64_t, std::array<double, 2>> commands;  // pointing command per tick
    std::ofstream pointing_csv;
    if (tracking) {
      pointing_csv.open(fs::path(out_dir) / "pointing.csv");
      pointing_csv << "tick,t_s,valid,tracking,scanning,limited,pos1_rad,vel1_rad_s,acc1_rad_s2,pos2_rad,"
                      "vel2_rad_s,acc2_rad_s2,target\n";
      pointing_csv.precision(12);
    }
    while (!meridian::dds::stop_requested() && sim_s < sc.duration_s()) {
      msg::ClockTick tk;
      while (clock_reader.take(tk)) {
        if (tk.antenna() != antenna) continue;
        if (!have_t0) {
          t0 = tk.tai_ns();
          have_t0 = true;
          for (const auto& t : timeline) {
            if (t.cmd->has_mode()) send_mode(*t.cmd, t0);
          }
        }
        sim_s = meridian::time::seconds(tk.tai_ns() - t0);
      }
      while (next_event < timeline.size() && timeline[next_event].at_s <= sim_s) {
        const auto* c = timeline[next_event].cmd;
        if (c->has_kill() && procs.count(c->kill())) {
          spdlog::info("t={:.2f} s: killing {}", sim_s, c->kill());
          procs[c->kill()]->stop(SIGKILL);
        }
        if (c->has_restart() && procs.count(c->restart())) {
          spdlog::info("t={:.2f} s: restarting {}", sim_s, c->restart());
          procs[c->restart()]->start();
        }
        if (c->has_retarget()) {
          spdlog::info("t={:.2f} s: new target {}", sim_s, retargets[c].name());
          request_target(retargets[c]);
        }
        if (!fixed_epoch && c->has_acquire()) send_acquire(*c, 0);
        if (!fixed_epoch && c->has_pointing()) send_pointing(*c, 0);
        ++next_event;
      }
      msg::ServoStatus s;
      while (status.take(s)) {
        if (!have_t0) continue;
        meridian::tools::Record r;
        r.tick = s.tick();
        r.t_s = meridian::time::seconds(s.tai_ns() - t0);
        r.mode = meridian::tools::mode_text(s.mode());
        for (std::size_t i = 0; i < 2; ++i) {
          r.command_rad[i] = s.axis()[i].command_rad();
          r.angle_rad[i] = s.axis()[i].angle_rad();
          r.error_rad[i] = s.axis()[i].error_rad();
          r.drive_ma[i] = s.axis()[i].drive_ma();
        }
        csv << r.tick << ',' << r.t_s << ',' << r.mode << ',' << r.command_rad[0] << ',' << r.angle_rad[0]
            << ',' << r.error_rad[0] << ',' << r.drive_ma[0] << ',' << r.command_rad[1] << ','
            << r.angle_rad[1] << ',' << r.error_rad[1] << ',' << r.drive_ma[1] << '\n';
        records.push_back(r);
      }
      msg::SimTruth tr;
      while (truth_reader.take(tr)) {
        if (!have_t0) continue;
        truth_csv << tr.tick() << ',' << meridian::time::seconds(tr.tai_ns() - t0);
        for (const auto& a : tr.axis())
          truth_csv << ',' << a.angle_rad() << ',' << a.rate_rad_s() << ',' << a.brake_level();
        truth_csv << ',' << tr.watchdog_tripped() << ',' << tr.link_up() << ',' << tr.target_valid() << ','
                  << tr.target_az_rad() << ',' << tr.target_el_rad() << ',' << tr.rf_az_rad() << ','
                  << tr.rf_el_rad() << ',' << tr.pointing_error_rad() << '\n';
        truth_records.push_back({meridian::time::seconds(tr.tai_ns() - t0), tr.target_valid(),
                                 tr.target_az_rad(), tr.target_el_rad(), tr.pointing_error_rad()});
        truth_ticks.push_back(tr.tick());
      }
      msg::AxisCommand pc;
      while (pointing_cmds.take(pc)) {
        if (!have_t0 || !pointing_csv.is_open()) continue;
        if (pc.valid()) commands[pc.tick()] = {pc.axis()[0].position_rad(), pc.axis()[1].position_rad()};
        pointing_csv << pc.tick() << ',' << meridian::time::seconds(pc.tai_ns() - t0) << ',' << pc.valid()
                     << ',' << pc.tracking() << ',' << pc.scanning() << ',' << pc.limited();
        for (const auto& a : pc.axis())
          pointing_csv << ',' << a.position_rad() << ',' << a.velocity_rad_s() << ',' << a.accel_rad_s2();
        pointing_csv << ',' << pc.target() << '\n';
      }
      drain_acks();
      if (!procs["meridian-sim"]->alive())
        throw std::runtime_error("meridian-sim exited; see " + out_dir + "/meridian-sim.log");
      status.wait(5ms);
    }
    {
      msg::SimCommand stop;
      stop.antenna(antenna);
      stop.seq(2);
      stop.action(msg::SIM_STOP);
      sim_writer.write(stop);
    }
    for (auto& [n, proc] : procs) proc->stop();
    drain_acks();
    csv.close();
    truth_csv.close();
    if (pointing_csv.is_open()) pointing_csv.close();

    if (tracking) {
      // The predict error: the RF axis the pointing command alone would give (through the sim's own model
      // of the mount and RF axis) against the true target.
      const meridian::sim::TrueTarget sky(spec, station.station);
      for (std::size_t i = 0; i < truth_records.size() && i < truth_ticks.size(); ++i) {
        auto& r = truth_records[i];
        const auto it = commands.find(truth_ticks[i]);
        if (!r.target_valid || it == commands.end()) continue;
        const auto rf = sky.rf_axis(it->second[0], it->second[1]);
        r.predict_error_rad = meridian::pointing::separation(
            rf, meridian::pointing::direction_from_azel(r.target_az_rad, r.target_el_rad));
      }
    }

    // Segments: each labelled command starts one, which runs to the next labelled command or the end.
    std::vector<meridian::tools::Segment> segments;
    for (const auto& t : timeline) {
      if (!t.cmd->has_label()) continue;
      if (!segments.empty()) segments.back().t1_s = t.at_s;
      meridian::tools::Segment seg;
      seg.label = t.cmd->label();
      seg.mode = t.cmd->has_mode()      ? t.cmd->mode()
                 : t.cmd->has_acquire() ? "ACQUIRE_" + t.cmd->acquire()
                                        : (segments.empty() ? "STANDBY" : segments.back().mode);
      seg.t0_s = t.at_s;
      seg.t1_s = sc.duration_s();
      seg.step = seg.mode == "TEST" || seg.mode == "MANUAL_POSITION";
      seg.target_rad = {NAN, NAN};
      segments.push_back(seg);
    }
    json summary = {
        {"scenario", sc.name().empty() ? fs::path(scenario_path).stem().string() : sc.name()},
        {"station", antenna},
        {"clock", lockstep ? "lockstep" : "realtime"},
        {"servo_rate_hz", rate_hz},
        {"feed_forward",
         sc.has_feed_forward() ? json(sc.feed_forward()) : json(station.station.servo().rate_feed_forward())},
        {"domain", dom},
        {"sim_seconds", sim_s},
        {"wall_seconds",
         std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count()},
        {"samples", records.size()},
        {"segments", json::array()},
        {"acks", ack_log}};
    if (tracking) {
      summary["target"] = target.name();
      summary["epoch_utc"] = epoch_utc;
      summary["epoch_tai_ns"] = epoch;
      summary["truth"] = {
          {"time_error_s", sc.truth().time_error_s()},
          {"rf_misalignment_deg", std::vector<double>(sc.truth().rf_misalignment_deg().begin(),
                                                      sc.truth().rf_misalignment_deg().end())}};
      summary["plan"] = plan_json;
      summary["alarms"] = alarm_log;
      summary["autotrack"] = autotrack_log;
    }
    for (const auto& seg : segments) {
      auto f = meridian::tools::segment_figures(records, seg);
      meridian::tools::add_tracking(truth_records, seg, f);
      summary["segments"].push_back(meridian::tools::segment_json(seg, f));
    }
    std::ofstream(fs::path(out_dir) / "summary.json") << summary.dump(2) << "\n";
    std::printf("%-16s %-16s %7s %7s %10s %10s %10s %10s %8s %7s %8s %6s\n", "segment", "mode", "t0_s",
                "t1_s", "servo_rms", "servo_max", "track_rms", "track_max", "OS_pct", "rise_s", "settle_s",
                "PPI");
    for (const auto& s : summary["segments"]) {
      std::printf("%-16s %-16s %7.2f %7.2f %10.4f %10.4f", s["label"].get<std::string>().c_str(),
                  s["mode"].get<std::string>().c_str(), s["t0_s"].get<double>(), s["t1_s"].get<double>(),
                  s["servo_error_rms_mrad"].get<double>(), s["servo_error_max_mrad"].get<double>());
      if (s.contains("tracking_error_rms_mrad")) {
        std::printf(" %10.4f %10.4f", s["tracking_error_rms_mrad"].get<double>(),
                    s["tracking_error_max_mrad"].get<double>());
      } else {
        std::printf(" %10s %10s", "-", "-");
      }
      if (s.contains("step")) {
        std::printf(" %8.1f %7.3f %8.3f %6.3f", s["step"]["overshoot_pct"].get<double>(),
                    s["step"]["rise_s"].get<double>(), s["step"]["settling_s"].get<double>(),
                    s["step"]["ppi"].get<double>());
      }
      std::printf("\n");
    }
    std::printf("(servo and tracking errors in mrad)\n");
    if (tracking && !truth_records.empty() && !records.empty()) {
      // The tracking table: every 30 s of the run while the target is up.
      std::printf("\n%-24s %8s %8s %8s %9s %9s %10s %10s\n", "utc", "t_s", "az_deg", "el_deg", "axis1_deg",
                  "axis2_deg", "servo_mrad", "track_mrad");
      std::size_t j = 0;
      double next = 0.0;
      for (const auto& tr : truth_records) {
        if (tr.t_s + 1e-9 < next) continue;
        next = std::floor(tr.t_s / 30.0 + 1e-9) * 30.0 + 30.0;
        if (!tr.target_valid || tr.target_el_rad < 0) continue;
        while (j + 1 < records.size() && records[j + 1].t_s <= tr.t_s + 1e-9) ++j;
        const auto& r = records[j];
        std::printf("%-24s %8.1f %8.3f %8.3f %9.3f %9.3f %10.4f %10.4f\n",
                    meridian::time::iso_utc(epoch + meridian::time::nanoseconds(tr.t_s)).c_str(), tr.t_s,
                    std::fmod(tr.target_az_rad * meridian::config::kRadToDeg + 360.0, 360.0),
                    tr.target_el_rad * meridian::config::kRadToDeg,
                    r.angle_rad[0] * meridian::config::kRadToDeg,
                    r.angle_rad[1] * meridian::config::kRadToDeg,
                    std::hypot(r.error_rad[0], r.error_rad[1]) * 1e3, tr.pointing_error_rad * 1e3);
      }
      if (plan_json.contains("strategy"))
        std::printf("plan: %s, %s\n", plan_json["target"].get<std::string>().c_str(),
                    plan_json["strategy"].get<std::string>().c_str());
      for (const auto& e : plan_json.value("events", json::array()))
        std::printf("  %-8s %-10s %s\n", e["severity"].get<std::string>().c_str(),
                    e["code"].get<std::string>().c_str(), e["text"].get<std::string>().c_str());
    }
    std::printf("sim %.1f s in %.1f s wall (%.1f sim s per wall s), %zu samples -> %s/summary.json\n", sim_s,
                summary["wall_seconds"].get<double>(), sim_s / summary["wall_seconds"].get<double>(),
                records.size(), out_dir.c_str());
    return 0;
  } catch (const std::exception& e) {
    spdlog::error("meridian-scenario: {}", e.what());
    return 1;
  }
}
