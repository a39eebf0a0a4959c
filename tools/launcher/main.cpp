// meridian-launcher: one per machine of a deployed station (`./meridian up --station FILE [--host NAME]`).
// Starts the processes the station file places on this host, in the station's start order, each with its
// own log file; supervises them (a process that ends is started again after a back-off that doubles; a
// crash loop is an alarm and its restarts stop; one frozen is killed and started again; with DDS Security,
// one that lacks an input whose writer runs is started again); publishes its own ServiceState; and stops them
// all, last started first, on SIGINT or SIGTERM (`./meridian down`). Its processes die with it, even when it
// is killed (parent-death signal, libs/launch).
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "config/station.hpp"
#include "launch/launcher.hpp"
#include "node/freeze_watch.hpp"
#include "node/main.hpp"
#include "node/stop.hpp"
#include "supervisor.hpp"

namespace fs = std::filesystem;
namespace ml = meridian::launcher;
namespace msg = meridian::msg;

namespace {

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

/// Where the alarms about one process go: its antenna's writer; for a station-wide process of a station of
/// several antennas (the recorder, which records them all), every antenna's, so that each antenna's
/// monitor holds it.
struct AlarmsOf {
  std::vector<meridian::node::AlarmWriter*> to;
  template <class... A>
  void set(const A&... a) {
    for (auto* w : to) w->set(a...);
  }
  template <class... A>
  void raise(const A&... a) {
    for (auto* w : to) w->raise(a...);
  }
};

struct Supervised {
  meridian::launch::Process* proc = nullptr;
  std::string service;  // its binary's name, as its ServiceState names it
  AlarmsOf alarms;
  ml::RestartPolicy policy;
  ml::Watchdog dog;
  bool frozen = false;  // killed by the watchdog: its alarm clears once the next instance has run a while
  std::optional<double> heard_again;  // when the next instance was first heard
  double started = 0;
  std::optional<double> restart_at;  // when it is to start again
  bool given_up = false;
  ml::StartRepair repair;           // with DDS Security: an input its live writer never matched
  std::vector<std::string> inputs;  // of the running instance, as its ServiceState says
  std::string antenna_heard;        // its ServiceState's antenna (the partition it reads)
  bool heard = false;               // the running instance has been heard
  bool unmatched = false;           // its launch.unmatched alarm is raised
};

/// One instance of a station process as heard on the domain (any host): for the start repair's "alive".
struct HeardInstance {
  long pid = 0;
  double first = 0, last = 0;
};

/// A launcher alarm's code for a process: launch.<what>.servo for meridian-servo.
std::string launch_code(const std::string& what, const std::string& process) {
  const std::string prefix = "meridian-";
  return "launch." + what + "." + (process.rfind(prefix, 0) == 0 ? process.substr(prefix.size()) : process);
}
/// The alarm of a crash loop (launch.crash_loop.servo) and of a frozen process (launch.frozen.monitor).
std::string crash_code(const std::string& process) { return launch_code("crash_loop", process); }
std::string frozen_code(const std::string& process) { return launch_code("frozen", process); }
/// The alarm of a process the secure-start repair could not cure (launch.unmatched.servo).
std::string unmatched_code(const std::string& process) { return launch_code("unmatched", process); }

/// The directory of this executable: the station's other binaries sit beside it.
fs::path own_dir() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::current_path() : self.parent_path();
}

}  // namespace

int main(int argc, char** argv) {
  meridian::node::Main m(meridian::node::per_host_name("meridian-launcher", argc, argv),
                         "starts, supervises and stops the station's processes placed on this host",
                         {.station_wide = true, .restart_after_freeze = false});
  std::string bin_dir, log_dir, run_dir = "/tmp/meridian-run";
  m.cli().add_option("--bin-dir", bin_dir, "where the station's binaries are (default: beside this one)");
  m.cli().add_option("--log-dir", log_dir, "one log file per process (default: /tmp/meridian-STATION-HOST)");
  m.cli().add_option("--run-dir", run_dir, "its pid file, STATION.HOST.pid, while it runs (./meridian down)");
  return m.run(argc, argv, [&](meridian::node::Node& node) {
    // Its children know they are supervised: one stopped beyond its DDS lease exits to be started afresh
    // (node/freeze_watch.hpp).
    setenv("MERIDIAN_SUPERVISED", "1", 1);
    const auto& st = node.station();
    char hn[256] = {};
    gethostname(hn, sizeof hn - 1);
    const auto& host = ml::pick_host(st, node.host(), ml::local_ipv4_addresses(), hn);
    const fs::path station_path = fs::absolute(node.station_file().path);
    const auto plan = ml::plan_host(st, host.name(), station_path.string(), node.domain());
    const fs::path bins = bin_dir.empty() ? own_dir() : fs::path(bin_dir);
    const fs::path logs = log_dir.empty()
                              ? fs::temp_directory_path() / ("meridian-" + st.name() + "-" + host.name())
                              : fs::path(log_dir);
    fs::create_directories(logs);
    fs::create_directories(run_dir);
    const fs::path pid_file = fs::path(run_dir) / (station_path.stem().string() + "." + host.name() + ".pid");
    if (std::ifstream in(pid_file); in) {
      pid_t other = 0;
      if (in >> other && other > 0 && other != getpid() && kill(other, 0) == 0)
        throw std::runtime_error("a launcher of host " + host.name() + " of this station runs already (pid " +
                                 std::to_string(other) + ", " + pid_file.string() + ")");
    }
    std::ofstream(pid_file) << getpid() << "\n";
    // The alarms about a process are its antenna's: keyed by it (by the station's name for the station's
    // own processes and for a station of one antenna).
    std::map<std::string, std::unique_ptr<meridian::node::AlarmWriter>> alarm_writers;
    auto alarms_of = [&](const std::string& antenna) -> meridian::node::AlarmWriter& {
      auto& w = alarm_writers[antenna];
      if (!w)
        w = std::make_unique<meridian::node::AlarmWriter>(
            node.participant(), antenna.empty() ? node.antenna() : antenna, "meridian-launcher");
      return *w;
    };

    meridian::launch::Launcher launcher;
    std::vector<Supervised> sup;
    for (const auto& p : plan) {
      const fs::path exe = bins / p.process;
      if (!fs::exists(exe))
        throw std::runtime_error(exe.string() + ": no such binary (build first: ./meridian build)");
      meridian::launch::ProcessSpec spec;
      spec.name = p.name();
      spec.argv.push_back(exe.string());
      spec.argv.insert(spec.argv.end(), p.args.begin(), p.args.end());
      spec.log = logs / (p.name() + ".log");
      AlarmsOf to;
      if (!p.antenna.empty() || st.antenna_size() == 0)
        to.to.push_back(&alarms_of(p.antenna));
      else
        for (const auto& a : st.antenna()) to.to.push_back(&alarms_of(a.name()));
      Supervised one{&launcher.add(spec),
                     p.process,
                     to,
                     ml::RestartPolicy(st.supervision()),
                     ml::Watchdog(st.supervision().watchdog_s()),
                     false,
                     std::nullopt,
                     0,
                     std::nullopt,
                     false,
                     ml::StartRepair(15.0, 3),
                     {},
                     "",
                     false};
      sup.push_back(std::move(one));
    }
    auto describe = [&] {
      std::string running, stopped;
      for (auto& s : sup) {
        std::string& to = s.proc->alive() ? running : stopped;
        to += (to.empty() ? "" : ", ") + s.proc->name();
      }
      return "host " + host.name() + " (" + host.address() + "): running " +
             (running.empty() ? "nothing" : running) + (stopped.empty() ? "" : "; not running " + stopped) +
             "; logs in " + logs.string();
    };
    spdlog::info("host {} ({}): {} processes placed here, logs in {}", host.name(), host.address(),
                 plan.size(), logs.string());
    // Every process's heartbeat (its ServiceState, state class), for the watchdog.
    auto states = node.participant().reader<meridian::dds::topic::ServiceState>();
    for (auto& s : sup) {  // a crash loop of an earlier launcher is over once this one starts the process
      s.alarms.set(crash_code(s.service), false, msg::SEVERITY_SERIOUS,
                   "started again by the launcher of host " + host.name(), node.clock().now());
      s.alarms.set(frozen_code(s.service), false, msg::SEVERITY_SERIOUS,
                   "started again by the launcher of host " + host.name(), node.clock().now());
      s.proc->start();
      s.started = now_s();
      spdlog::info("started {} (pid {})", s.proc->name(), s.proc->pid());
      // With DDS Security, a second apart: Fast DDS 2.9.1 with a station's participants authenticating all
      // at once now and then never delivers one pair's endpoint discovery (docs/security.md).
      if (node.participant().secure() && &s != &sup.back())
        std::this_thread::sleep_for(std::chrono::seconds(1));
    }
    node.state().set(plan.empty() ? msg::SERVICE_STANDBY : msg::SERVICE_ENABLED,
                     plan.empty() ? "host " + host.name() + ": no process is placed here" : describe());
    std::map<std::pair<std::string, std::string>, HeardInstance> instances;  // by (antenna, service)
    const bool secure = node.participant().secure();
    constexpr double kRepairApartS = 15.0;
    std::optional<double> last_repair;
    // A new instance of a supervised process: every judgement of the one before starts again.
    auto start_again = [](Supervised& s, double t) {
      s.proc->start();
      s.dog.started();
      s.repair.started();
      s.heard = false;
      s.inputs.clear();
      s.started = t;
    };
    while (!meridian::node::stop_requested()) {
      bool changed = false;
      const double t = now_s();
      msg::ServiceState heard;
      while (states.take(heard)) {
        auto& one = instances[{heard.antenna(), heard.service()}];
        if (one.pid != heard.pid()) one = {heard.pid(), t, t};
        one.last = t;
        for (auto& s : sup)
          if (s.proc->alive() && heard.service() == s.service && heard.pid() == s.proc->pid()) {
            s.dog.heard(t);
            if (s.frozen && !s.heard_again) s.heard_again = t;
            s.inputs.assign(heard.inputs().begin(), heard.inputs().end());
            s.antenna_heard = heard.antenna();
            s.heard = true;
          }
      }
      // With DDS Security: a process lacking an input whose writer of its antenna has run (been heard) for
      // 10 s is started again once it has lacked it for 15 s (ml::StartRepair, docs/security.md), one
      // process at a time, 15 s apart: a start unmatches its peers for a while, and on a loaded machine a
      // handshake can take seconds, so repairing everyone at once would restart processes only slow.
      for (auto& s : sup) {
        if (!secure || !s.heard || !s.proc->alive() || s.given_up || s.restart_at) continue;
        std::vector<std::string> live;
        for (const auto& [key, one] : instances)
          if (key.first == s.antenna_heard && one.pid > 0 && t - one.last < 3.0 && t - one.first >= 10.0)
            live.push_back(key.second);
        const auto lacking = ml::unmatched_inputs(s.service, s.inputs, live);
        if (s.unmatched && lacking.empty()) {
          s.unmatched = false;
          s.alarms.set(unmatched_code(s.service), false, msg::SEVERITY_SERIOUS,
                       s.proc->name() + " (pid " + std::to_string(s.proc->pid()) + ") has every input",
                       node.clock().now());
        }
        const bool quiet = last_repair && t - *last_repair < kRepairApartS;
        if (quiet && !lacking.empty()) continue;  // judged once the last repair is 15 s old
        const bool repair = s.repair.judge(t, !lacking.empty());
        std::string what;
        for (const auto& l : lacking) what += (what.empty() ? "" : ", ") + l;
        if (!s.unmatched && s.repair.exhausted(t)) {
          // The tries are spent: told once, and the process left running (what it still reads, it serves).
          s.unmatched = true;
          const std::string why = fmt::format(
              "{} (pid {}) on host {} has had no writer of {} for {:.0f} s while its writers run, after {} "
              "starts again: its discovery does not complete (DDS Security: check its certificate and "
              "permissions; docs/security.md)",
              s.proc->name(), s.proc->pid(), host.name(), what, s.repair.after_s(), s.repair.tries());
          spdlog::error("{}", why);
          s.alarms.raise(unmatched_code(s.service), msg::SEVERITY_SERIOUS, why, node.clock().now());
        }
        if (!repair) continue;
        last_repair = t;
        spdlog::warn(
            "{} (pid {}) has had no writer of {} for {:.0f} s while its writers run: Fast DDS 2.9.1's "
            "secure discovery missed a pair (docs/security.md); starting it again (repair {} of {})",
            s.proc->name(), s.proc->pid(), what, s.repair.after_s(), s.repair.repairs(), s.repair.tries());
        s.proc->stop();
        start_again(s, t);
        spdlog::info("started {} again (pid {})", s.proc->name(), s.proc->pid());
        changed = true;
      }
      // A frozen process's alarm clears once its next instance has been heard for a while (at least 5 s):
      // long enough for a restarted monitor to have taken the raise before the clear.
      for (auto& s : sup)
        if (s.frozen && s.heard_again && t - *s.heard_again >= std::max(5.0, st.supervision().watchdog_s())) {
          s.frozen = false;
          s.heard_again.reset();
          s.alarms.set(frozen_code(s.service), false, msg::SEVERITY_SERIOUS,
                       "running again (pid " + std::to_string(s.proc->pid()) + ")", node.clock().now());
        }
      for (auto& s : sup) {
        if (s.given_up) continue;
        if (s.restart_at) {
          if (t < *s.restart_at) continue;
          s.restart_at.reset();
          start_again(s, t);
          spdlog::warn("restarted {} (pid {}, start {})", s.proc->name(), s.proc->pid(), s.proc->starts());
          changed = true;
          continue;
        }
        if (s.proc->alive() && s.dog.frozen(t)) {
          // Stopped or stuck whole: a SIGKILL reaches it either way, and the exit path below restarts it.
          char why[320];
          std::snprintf(why, sizeof why,
                        "%s (pid %d) on host %s is alive but silent for %.1f s (no heartbeat; "
                        "supervision.watchdog_s %.1f): frozen; killed, to be started again",
                        s.proc->name().c_str(), static_cast<int>(s.proc->pid()), host.name().c_str(),
                        s.dog.silent_s(t), st.supervision().watchdog_s());
          spdlog::error("{}", why);
          s.alarms.raise(frozen_code(s.service), msg::SEVERITY_SERIOUS, why, node.clock().now());
          s.frozen = true;
          s.heard_again.reset();
          s.dog.started();
          ::kill(s.proc->pid(), SIGKILL);
          continue;
        }
        if (s.proc->alive()) continue;
        const std::string how = s.proc->exit() ? s.proc->exit()->text() : "ended";
        changed = true;
        if (s.proc->exit() && s.proc->exit()->exited &&
            s.proc->exit()->code == meridian::node::kExitRestart) {
          s.restart_at = s.policy.afresh(t);
          spdlog::warn(
              "{} {}: it asks to be started afresh (stopped beyond its DDS lease); restart in {:.1f} s",
              s.proc->name(), how, *s.restart_at - t);
          continue;
        }
        s.restart_at = s.policy.ended(s.started, t);
        const std::string code = crash_code(s.service);
        if (!s.restart_at) {
          s.given_up = true;
          const std::string why = s.proc->name() + " on host " + host.name() + " " + how + ": " +
                                  s.policy.why() + ", restarts stopped (see " + s.proc->spec().log.string() +
                                  ")";
          spdlog::error("{}", why);
          s.alarms.raise(code, msg::SEVERITY_SERIOUS, why, node.clock().now());
        } else {
          spdlog::warn("{} {}: restart in {:.1f} s", s.proc->name(), how, s.policy.delay());
        }
      }
      if (changed) {
        bool any_given_up = false;
        for (const auto& s : sup) any_given_up = any_given_up || s.given_up;
        node.state().set(any_given_up ? msg::SERVICE_DEGRADED : msg::SERVICE_ENABLED, describe());
      }
      node.between_waits();
      meridian::node::sleep_for(std::chrono::milliseconds(100));
    }
    node.state().set(msg::SERVICE_STANDBY, "stopping the processes of host " + host.name());
    launcher.stop_all();
    spdlog::info("host {}: every process stopped", host.name());
    fs::remove(pid_file);
    return 0;
  });
}
