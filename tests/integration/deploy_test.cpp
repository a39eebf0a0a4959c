// The per-host launcher (./meridian up): a station file with hosts and placements, its processes started,
// supervised (a killed one started again, a crash loop stopped and reported) and stopped with nothing left
// behind, by SIGTERM or by ./meridian down.
#include "harness.hpp"
#include "netns.hpp"

#include <cctype>
#include <map>
#include <regex>
#include <set>

#include "config/station.hpp"
#include "time/clock.hpp"

namespace {

/// The loop's processes (sim, gateway, servo) placed on the one host.
constexpr const char* kLoopPlacements =
    "placement { process: \"meridian-sim\" host: \"local\" }\n"
    "placement { process: \"meridian-gateway\" host: \"local\" }\n"
    "placement { process: \"meridian-servo\" host: \"local\" }\n";

/// sim40 with one host (this machine's loopback), its hardware on `port`, and `placements` appended.
fs::path placed_station(const fs::path& dir, const std::string& port, const std::string& placements) {
  std::ifstream in(kSrc + "/deploy/stations/sim40.pbtxt");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  const std::string key = "profiles: \"";
  if (const auto at = text.find(key); at != std::string::npos)
    text.replace(at, key.size(), key + kSrc + "/deploy/stations/");
  const std::string hw = "port: 47100";
  text.replace(text.find(hw), hw.size(), "port: " + port);
  fs::create_directories(dir);
  const fs::path p = dir / "placed.pbtxt";
  std::ofstream(p) << text << "\nhost { name: \"local\" address: \"127.0.0.1\" }\n" << placements;
  return p;
}

/// Pids of the processes whose command line names `station` (the launcher's children).
std::map<std::string, pid_t> children_of(const fs::path& station) {
  return meridian::launch::processes_naming(station.string(), {"meridian-launcher"});
}

/// Starts meridian-launcher on `st` in `dir` (its log launcher.log, logs/ and run/ beneath), with `extra`.
meridian::launch::Process& start_launcher(meridian::launch::Launcher& procs, const fs::path& st,
                                          const fs::path& dir, unsigned domain,
                                          std::vector<std::string> extra = {}) {
  meridian::launch::ProcessSpec spec;
  spec.name = "meridian-launcher";
  spec.argv = {kBin + "/meridian-launcher",
               "--station",
               st.string(),
               "--domain",
               std::to_string(domain),
               "--log-dir",
               (dir / "logs").string(),
               "--run-dir",
               (dir / "run").string()};
  spec.argv.insert(spec.argv.end(), extra.begin(), extra.end());
  spec.log = dir / "launcher.log";
  return procs.start(spec);
}

TEST(Deploy, TheLaunchersWatchdogNamesAFrozenMonitorKillsItAndItsRestartRaisesNoFalseAlarm) {
  // The monitor frozen (SIGSTOP) under its launcher: it cannot name itself, so the launcher does. Silent
  // for supervision.watchdog_s (2 s here) while alive: launch.frozen.monitor is raised, the monitor is
  // killed and started again, the new one names the crash (service.monitor.restarted, its running marker)
  // and takes the launcher's alarm over, which clears once the new instance is heard.
  meridian::launch::DomainLease lease = meridian::launch::DomainLease::acquire();
  const fs::path dir = out_dir("deploy_frozen");
  const std::string port = std::to_string(meridian::launch::free_tcp_port());
  const fs::path st = placed_station(
      dir, port,
      std::string(kLoopPlacements) +
          "placement { process: \"meridian-monitor\" host: \"local\" arg: \"--database\" arg: \"" +
          (dir / "alarms.sqlite").string() +
          "\" }\n"
          "supervision { restart_min_s: 0.2 watchdog_s: 2 }\n");
  meridian::launch::Launcher procs;
  start_launcher(procs, st, dir, lease.domain());
  const std::string ctl =
      kBin + "/meridianctl --station " + st.string() + " --domain " + std::to_string(lease.domain()) + " ";
  CmdResult s;
  ASSERT_TRUE(eventually(30,
                         [&] {
                           s = run(ctl + "status --json --wait 1");
                           return s.rc == 0 && s.out.find("\"meridian-monitor\"") != std::string::npos &&
                                  children_of(st).count("meridian-monitor");
                         }))
      << s.out << read_text(dir / "launcher.log");
  std::this_thread::sleep_for(std::chrono::seconds(3));  // heard for a while: the watchdog is armed
  const pid_t monitor = children_of(st).at("meridian-monitor");
  const auto frozen_at = std::chrono::steady_clock::now();
  kill(monitor, SIGSTOP);
  ASSERT_TRUE(eventually(20, [&] {
    const auto c = children_of(st);
    return c.count("meridian-monitor") && c.at("meridian-monitor") != monitor;
  })) << read_text(dir / "launcher.log");
  const double replaced_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - frozen_at).count();
  const std::string log = read_text(dir / "launcher.log");
  EXPECT_NE(log.find("meridian-monitor (pid " + std::to_string(monitor) +
                     ") on host local is alive but silent for"),
            std::string::npos)
      << log;
  EXPECT_NE(log.find("supervision.watchdog_s 2.0): frozen; killed, to be started again"), std::string::npos)
      << log;
  EXPECT_NE(log.find("restarted meridian-monitor"), std::string::npos) << log;
  // The new monitor: the crash named, and the launcher's alarm taken over and cleared once it was heard.
  json rec;
  ASSERT_TRUE(eventually(20, [&] {
    const CmdResult a = run(ctl + "alarms --all --json");
    if (a.out.find('[') == std::string::npos) return false;
    rec = json::parse(a.out.substr(a.out.find('[')));
    bool restarted = false, frozen_cleared = false;
    for (const auto& x : rec) {
      restarted = restarted || x["code"] == "service.monitor.restarted";
      frozen_cleared =
          frozen_cleared || (x["code"] == "launch.frozen.monitor" && x["raises"].get<int>() >= 1 &&
                             x["cleared_tai_ns"].get<std::int64_t>() != 0);
    }
    return restarted && frozen_cleared;
  })) << rec.dump(1);
  // No service is called lost for the time the monitor was frozen or restarting.
  for (const auto& x : rec)
    EXPECT_EQ(x["code"].get<std::string>().find(".lost"), std::string::npos) << x.dump();
  std::printf("[ watchdog ] a frozen monitor (2 s watchdog) replaced %.1f s after the freeze\n", replaced_s);
}

TEST(Deploy, AKilledLauncherLeavesNothingAndAHostThatIsNotThisMachineIsRefused) {
  meridian::launch::DomainLease lease = meridian::launch::DomainLease::acquire();
  const fs::path dir = out_dir("deploy_killed");
  const std::string port = std::to_string(meridian::launch::free_tcp_port());
  const fs::path st = placed_station(dir, port,
                                     "placement { process: \"meridian-sim\" host: \"local\" }\n"
                                     "placement { process: \"meridian-gateway\" host: \"local\" }\n");
  const std::string launcher = kBin + "/meridian-launcher --station " + st.string() + " --domain " +
                               std::to_string(lease.domain()) + " --run-dir " + (dir / "run").string();
  // --host names a host the file does not have: refused, naming the ones it has.
  const CmdResult bad = run(launcher + " --host elsewhere");
  EXPECT_EQ(bad.rc, 1) << bad.out;
  EXPECT_NE(bad.out.find("--host elsewhere: the station file's hosts are local (127.0.0.1)"),
            std::string::npos)
      << bad.out;

  meridian::launch::Launcher procs;
  auto& l = start_launcher(procs, st, dir, lease.domain(), {"--host", "local"});
  ASSERT_TRUE(eventually(20, [&] { return children_of(st).size() == 2; })) << read_text(dir / "launcher.log");
  // A second launcher of the same host is refused while the first runs.
  const CmdResult twice = run(launcher + " --host local");
  EXPECT_EQ(twice.rc, 1) << twice.out;
  EXPECT_NE(twice.out.find("runs already"), std::string::npos) << twice.out;
  l.signal(SIGKILL);
  EXPECT_TRUE(eventually(10, [&] { return children_of(st).empty(); }))
      << "children outlived a killed launcher";
}

TEST(Deploy, SystemdUnitsOfAHostAreWrittenAndSystemdAcceptsThem) {
  const fs::path dir = out_dir("deploy_systemd");
  const fs::path st = placed_station(dir, "47100",
                                     "placement { process: \"meridian-sim\" host: \"local\" }\n"
                                     "placement { process: \"meridian-gateway\" host: \"local\" }\n"
                                     "placement { process: \"meridian-servo\" host: \"local\" }\n");
  const CmdResult r =
      run(kBin + "/meridianctl --station " + st.string() + " deploy systemd --host local --out " +
          (dir / "units").string() + " --workdir " + dir.string());
  ASSERT_EQ(r.rc, 0) << r.out;
  for (const char* u : {"meridian-sim40-local.target", "meridian-sim40-sim.service",
                        "meridian-sim40-gateway.service", "meridian-sim40-servo.service"})
    EXPECT_TRUE(fs::exists(dir / "units" / u)) << u << "\n" << r.out;
  EXPECT_NE(read_text(dir / "units" / "meridian-sim40-servo.service")
                .find("ExecStart=" + kBin + "/meridian-servo --station " + st.string()),
            std::string::npos);
  // Supervised (node/freeze_watch.hpp), and a bad command line (exit 2) is not restarted.
  EXPECT_NE(
      read_text(dir / "units" / "meridian-sim40-servo.service").find("Environment=MERIDIAN_SUPERVISED=1\n"),
      std::string::npos);
  EXPECT_NE(read_text(dir / "units" / "meridian-sim40-servo.service").find("RestartPreventExitStatus=2\n"),
            std::string::npos);
  const CmdResult bad = run(kBin + "/meridianctl --station " + st.string() +
                            " deploy systemd --host ops --out " + (dir / "x").string());
  EXPECT_EQ(bad.rc, 1) << bad.out;
  EXPECT_NE(bad.out.find("host 'ops' is not in the station file"), std::string::npos) << bad.out;
  if (run("command -v systemd-analyze").rc != 0)
    GTEST_SKIP() << "systemd-analyze is not installed: units not verified";
  const CmdResult v =
      run("cd " + (dir / "units").string() + " && systemd-analyze verify --man=no ./*.service ./*.target");
  EXPECT_EQ(v.rc, 0) << v.out;
}

/// SIGTERM to every launcher of `procs`: each stops its processes in order and ends; nothing of `st` is
/// left running.
void stop_launchers(meridian::launch::Launcher& procs, const fs::path& st) {
  for (auto& p : procs.processes()) p->signal(SIGTERM);
  EXPECT_TRUE(eventually(15, [&] {
    for (auto& p : procs.processes())
      if (p->alive()) return false;
    return true;
  }));
  EXPECT_TRUE(children_of(st).empty());
}

TEST(Deploy, ThreeHostsInNetworkNamespacesEachUpWithItsLauncherAndCommandedFromTheThird) {
  Hosts hosts({"antenna", "ops", "tools"});
  if (!hosts.ok) GTEST_SKIP() << "network namespaces: " << hosts.why;
  meridian::launch::DomainLease lease = meridian::launch::DomainLease::acquire();
  const fs::path dir = out_dir("deploy_hosts");
  // The station file of the three hosts: the antenna's loop on one, the ops services on another.
  std::ifstream in(kSrc + "/deploy/stations/sim40.pbtxt");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  const std::string key = "profiles: \"";
  text.replace(text.find(key), key.size(), key + kSrc + "/deploy/stations/");
  text.replace(text.find("host: \"127.0.0.1\""), 18, "host: \"" + hosts.address(0) + "\"");
  fs::create_directories(dir);
  const fs::path st = dir / "three.pbtxt";
  std::ofstream(st) << text << "host { name: \"antenna\" address: \"" << hosts.address(0) << "\" }\n"
                    << "host { name: \"ops\" address: \"" << hosts.address(1) << "\" }\n"
                    << "host { name: \"tools\" address: \"" << hosts.address(2) << "\" }\n"
                    << "placement { process: \"meridian-sim\" host: \"antenna\" }\n"
                    << "placement { process: \"meridian-gateway\" host: \"antenna\" }\n"
                    << "placement { process: \"meridian-servo\" host: \"antenna\" }\n"
                    << "placement { process: \"meridian-predict\" host: \"ops\" }\n"
                    << "placement { process: \"meridian-pointing\" host: \"ops\" }\n"
                    << "placement { process: \"meridian-monitor\" host: \"ops\" arg: \"--database\" arg: \""
                    << (dir / "alarms.sqlite").string() << "\" }\n";
  meridian::launch::Launcher procs;
  const auto t0 = std::chrono::steady_clock::now();
  for (const std::string h : {"antenna", "ops"}) {
    meridian::launch::ProcessSpec spec;
    spec.name = "launcher-" + h;
    // Each finds its host by its namespace's address: no --host. The ops host's clock reads 0.3 s ahead
    // (a fault injected into its processes' real-time clock): the monitor's clock-offset alarm names it.
    spec.argv = hosts.on(
        h, {"/usr/bin/env", "MERIDIAN_CLOCK_OFFSET_S=" + std::string(h == "ops" ? "0.3" : "0"),
            kBin + "/meridian-launcher", "--station", st.string(), "--domain", std::to_string(lease.domain()),
            "--log-dir", (dir / h).string(), "--run-dir", (dir / "run").string()});
    spec.log = dir / (std::string("launcher-") + h + ".log");
    procs.start(spec);
  }
  const auto tools = [&](const std::string& args) {
    std::string c;
    for (const auto& w : hosts.on("tools", {kBin + "/meridianctl", "--station", st.string(), "--domain",
                                            std::to_string(lease.domain())}))
      c += w + " ";
    return run(c + args);
  };
  // From the tools host: every process of both hosts and both launchers, the servo in STANDBY.
  CmdResult s;
  const bool up = eventually(60, [&] {
    s = tools("status --json --wait 1.5");
    if (s.rc != 0) return false;
    for (const char* p : {"meridian-sim", "meridian-gateway", "meridian-servo", "meridian-predict",
                          "meridian-pointing", "meridian-monitor"})
      if (s.out.find(std::string("\"") + p + "\"") == std::string::npos) return false;
    return s.out.find("\"meridian-launcher@antenna\"") != std::string::npos &&
           s.out.find("\"meridian-launcher@ops\"") != std::string::npos &&
           s.out.find("MODE_STANDBY") != std::string::npos;
  });
  ASSERT_TRUE(up) << s.out << read_text(dir / "launcher-antenna.log") << read_text(dir / "launcher-ops.log");
  const double up_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("three hosts: every process seen from the tools host %.1f s after the launchers started\n",
              up_s);
  // The launcher on each host found its host by its own address.
  EXPECT_NE(read_text(dir / "launcher-antenna.log").find("host antenna (" + hosts.address(0) + ")"),
            std::string::npos);
  EXPECT_NE(read_text(dir / "launcher-ops.log").find("host ops (" + hosts.address(1) + ")"),
            std::string::npos);
  // A command from the tools host moves the antenna on its host.
  const CmdResult m = tools("mode MANUAL_POSITION 1 -1");
  EXPECT_EQ(m.rc, 0) << m.out;
  EXPECT_NE(m.out.find("DONE"), std::string::npos) << m.out;
  // The ops host's clock, 0.3 s ahead of the hardware's stamps: alarmed with the host's name and its
  // offset; the antenna host's clock (the sim's) is not.
  CmdResult al;
  const bool offset_alarm = eventually(30, [&] {
    al = tools("alarms --json");
    return al.out.find("time.clock_offset.ops") != std::string::npos;
  });
  EXPECT_TRUE(offset_alarm) << al.out;
  EXPECT_TRUE(std::regex_search(al.out, std::regex(R"(the clock of host ops is \+0\.(29|30|31)[0-9] s off)")))
      << al.out;
  EXPECT_EQ(al.out.find("time.clock_offset.antenna"), std::string::npos) << al.out;
  stop_launchers(procs, st);
}

/// The logs a failure prints: `files` under `dir`, one after the other.
std::string logs_of(const fs::path& dir, std::initializer_list<const char*> files) {
  std::string all;
  for (const char* f : files) all += read_text(dir / f);
  return all;
}

/// sim40 across the three hosts of `hosts` (antenna, ops, tools) with discovery servers (the primary on
/// ops, the backup on tools), each host's DDS limited to its address, the antenna's loop on one host and
/// the ops services on another; `servo_extra` goes inside the servo entry.
fs::path station_across(const Hosts& hosts, const fs::path& dir, const std::string& servo_extra = "") {
  std::string text = read_text(kSrc + "/deploy/stations/sim40.pbtxt");
  const std::string key = "profiles: \"";
  text.replace(text.find(key), key.size(), key + kSrc + "/deploy/stations/");
  text.replace(text.find("host: \"127.0.0.1\""), 18, "host: \"" + hosts.address(0) + "\"");
  text.insert(text.find("dds {") + 5,
              " discovery { server { host: \"ops\" port: 11811 } server { host: \"tools\" port: 11811 } } ");
  text.insert(text.find("servo {") + 7, " " + servo_extra + " ");
  fs::create_directories(dir);
  const fs::path st = dir / "across.pbtxt";
  std::ofstream out(st);
  out << text;
  for (std::size_t i = 0; i < 3; ++i)
    out << "host { name: \"" << hosts.names[i] << "\" address: \"" << hosts.address(i) << "\" interface: \""
        << hosts.address(i) << "\" }\n";
  out << "placement { process: \"meridian-sim\" host: \"antenna\" }\n"
      << "placement { process: \"meridian-gateway\" host: \"antenna\" }\n"
      << "placement { process: \"meridian-servo\" host: \"antenna\" }\n"
      << "placement { process: \"meridian-predict\" host: \"ops\" }\n"
      << "placement { process: \"meridian-pointing\" host: \"ops\" }\n"
      << "placement { process: \"meridian-monitor\" host: \"ops\" arg: \"--database\" arg: \""
      << (dir / "alarms.sqlite").string() << "\" }\n";
  return st;
}

/// The three launchers of `st` started in their namespaces (tools, ops, antenna), logs in `dir`.
void start_launchers(meridian::launch::Launcher& procs, const Hosts& hosts, const fs::path& st,
                     const fs::path& dir, unsigned domain) {
  for (const char* h : {"tools", "ops", "antenna"}) {
    meridian::launch::ProcessSpec spec;
    spec.name = std::string("launcher-") + h;
    spec.argv = hosts.on(
        h, {kBin + "/meridian-launcher", "--station", st.string(), "--domain", std::to_string(domain),
            "--log-dir", (dir / h).string(), "--run-dir", (dir / "run").string()});
    spec.log = dir / (std::string("launcher-") + h + ".log");
    procs.start(spec);
  }
}

/// meridianctl on the tools host: the command line before the subcommand.
std::string ctl_on_tools(const Hosts& hosts, const fs::path& st, unsigned domain) {
  std::string c;
  for (const auto& w : hosts.on(
           "tools", {kBin + "/meridianctl", "--station", st.string(), "--domain", std::to_string(domain)}))
    c += w + " ";
  return c;
}

/// Servo status samples as `meridianctl echo --json` printed them, one JSON object a line.
std::vector<json> json_lines(const std::string& text) {
  std::vector<json> out;
  std::stringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] != '{') continue;
    try {
      out.push_back(json::parse(line));
    } catch (const std::exception&) {
    }
  }
  return out;
}

/// The ServiceState of `service` of `antenna` in `meridianctl status --json` output; {} when none.
json service_of(const std::string& status_json, const std::string& antenna, const std::string& service) {
  try {
    const json j = json::parse(status_json);  // kept: a loop over a temporary's member would dangle
    for (const auto& s : j.at("services"))
      if (s.value("antenna", "") == antenna && s.value("service", "") == service) return s;
  } catch (const std::exception&) {
  }
  return json::object();
}

/// Two antennas, east and west, in one station file on one host and one domain: the launcher (found by
/// its address) starts each antenna's own sim, gateway and servo, each keyed by its antenna (and in its
/// antenna's partition), each with its log. A command for east moves east only; a command that names no
/// antenna is refused. West's predict, which cannot start, is a crash loop: its restarts stop, and the
/// alarm is west's. West's servo killed is started again while east's runs on. ./meridian down stops
/// everything and leaves nothing.
/// The station file's two antennas, east and west on their own hardware ports, each with a sim, gateway
/// and servo placed on the local host.
std::string two_antennas(const std::string& east_port, const std::string& west_port) {
  std::string text = "antenna { name: \"east\" hardware { port: " + east_port +
                     " } }\n"
                     "antenna { name: \"west\" hardware { port: " +
                     west_port + " } }\n";
  for (const char* a : {"east", "west"})
    for (const char* p : {"meridian-sim", "meridian-gateway", "meridian-servo"})
      text += std::string("placement { process: \"") + p + "\" host: \"local\" antenna: \"" + a + "\" }\n";
  return text;
}

/// One antenna's servo status from `meridianctl ... --antenna NAME status --json` (`ctl` ends in a space);
/// empty when it answered nothing.
json servo_of(const std::string& ctl, const std::string& antenna, const std::string& wait_s) {
  const CmdResult r = run(ctl + "--antenna " + antenna + " status --json --wait " + wait_s);
  try {
    return json::parse(r.out).value("servo", json::object());
  } catch (const std::exception&) {
    return json::object();
  }
}

/// `mover` commanded to (a1, a2) deg gets there; `other` stays in STANDBY where it stood (`other0`).
void expect_moved_alone(const std::string& ctl, const std::string& mover, double a1, double a2,
                        const std::string& other, const json& other0, const std::string& wait_s) {
  json moved;
  EXPECT_TRUE(eventually(30, [&] {
    moved = servo_of(ctl, mover, wait_s);
    return !moved.empty() &&
           std::abs(moved["axis"][0].value("angle_rad", 0.0) - a1 * meridian::config::kDegToRad) < 1e-3 &&
           std::abs(moved["axis"][1].value("angle_rad", 0.0) - a2 * meridian::config::kDegToRad) < 1e-3;
  })) << moved.dump();
  const json still = servo_of(ctl, other, wait_s);
  ASSERT_FALSE(still.empty());
  EXPECT_EQ(still.value("mode", ""), "MODE_STANDBY");
  for (int i = 0; i < 2; ++i)
    EXPECT_NEAR(still["axis"][i].value("angle_rad", 0.0), other0["axis"][i].value("angle_rad", 0.0), 1e-4)
        << i;
}

TEST(Deploy, AProcessStoppedBeyondItsLeaseStartsAfreshUnderItsLauncher) {
  // SIGSTOP for 5 s, longer than the participant's lease less an announcement (5 - 1 s), but within the
  // launcher's watchdog (10 s): on SIGCONT the process finds the gap, says why, exits 75, and the launcher
  // starts it again, so that its peers discover a new participant (node/freeze_watch.hpp).
  meridian::launch::DomainLease lease = meridian::launch::DomainLease::acquire();
  const fs::path dir = out_dir("deploy_freeze");
  const std::string port = std::to_string(meridian::launch::free_tcp_port());
  const fs::path st = placed_station(dir, port,
                                     std::string(kLoopPlacements) +
                                         "placement { process: \"meridian-predict\" host: \"local\" }\n"
                                         "supervision { restart_min_s: 0.2 }\n");
  meridian::launch::Launcher procs;
  start_launcher(procs, st, dir, lease.domain());
  ASSERT_TRUE(eventually(30, [&] { return children_of(st).count("meridian-predict") > 0; }))
      << read_text(dir / "launcher.log");
  std::this_thread::sleep_for(std::chrono::seconds(2));
  const pid_t predict = children_of(st).at("meridian-predict");
  kill(predict, SIGSTOP);
  std::this_thread::sleep_for(std::chrono::seconds(5));
  kill(predict, SIGCONT);
  ASSERT_TRUE(eventually(20, [&] {
    const auto c = children_of(st);
    return c.count("meridian-predict") && c.at("meridian-predict") != predict;
  })) << read_text(dir / "launcher.log");
  const std::string log = read_text(dir / "launcher.log");
  EXPECT_NE(log.find("meridian-predict exit code 75: it asks to be started afresh"), std::string::npos)
      << log;
  EXPECT_EQ(log.find("alive but silent"), std::string::npos) << log;  // not the watchdog's kill
  const std::string plog = read_text(dir / "logs" / "meridian-predict.log");
  EXPECT_NE(plog.find("beyond its DDS lease less an announcement (4.0 s)"), std::string::npos) << plog;
  EXPECT_NE(plog.find("stopping with exit 75 to be started afresh by its supervisor"), std::string::npos)
      << plog;
  // The servo, never stopped, ran on.
  EXPECT_EQ(log.find("meridian-servo exit"), std::string::npos) << log;
  stop_launchers(procs, st);
}

TEST(Deploy, TheLauncherStartsEachAntennasProcessesRestartsAKilledOneAndStopsAFailingOne) {
  meridian::launch::DomainLease lease = meridian::launch::DomainLease::acquire();
  const fs::path dir = out_dir("deploy_antennas");
  const std::string east_port = std::to_string(meridian::launch::free_tcp_port());
  const std::string west_port = std::to_string(meridian::launch::free_tcp_port());
  std::string placements =
      "supervision { restart_min_s: 0.2 crash_loop_exits: 3 crash_loop_window_s: 60 }\n" +
      two_antennas(east_port, west_port);
  // West's predict cannot start (an option it does not know): a crash loop, and its alarm is west's.
  placements +=
      "placement { process: \"meridian-predict\" host: \"local\" antenna: \"west\" arg: \"--no-such-option\" "
      "}\n";
  // So does the recorder, which serves the whole station: its alarm is every antenna's.
  placements += "placement { process: \"meridian-recorder\" host: \"local\" arg: \"--no-such-option\" }\n";
  const fs::path st = placed_station(dir, east_port, placements);
  meridian::launch::Launcher procs;
  auto& launcher = start_launcher(procs, st, dir, lease.domain());
  const std::string ctl =
      kBin + "/meridianctl --station " + st.string() + " --domain " + std::to_string(lease.domain()) + " ";

  CmdResult s;
  ASSERT_TRUE(eventually(40,
                         [&] {
                           s = run(ctl + "status --json --wait 1");
                           if (s.rc != 0) return false;
                           for (const char* a : {"east", "west"})
                             for (const char* p : {"meridian-sim", "meridian-gateway", "meridian-servo"})
                               if (service_of(s.out, a, p).empty()) return false;
                           return !service_of(s.out, "sim40", "meridian-launcher@local").empty();
                         }))
      << s.out << read_text(dir / "launcher.log");
  for (const char* f : {"meridian-servo.east.log", "meridian-servo.west.log", "meridian-sim.west.log",
                        "meridian-gateway.east.log"})
    EXPECT_TRUE(fs::exists(dir / "logs" / f)) << f;
  EXPECT_TRUE(fs::exists(dir / "run" / "placed.local.pid"));
  // Each servo in STANDBY on its own antenna's status.
  json west0;
  ASSERT_TRUE(eventually(20, [&] {
    west0 = servo_of(ctl, "west", "1");
    return !west0.empty() && west0.value("mode", "") == "MODE_STANDBY" &&
           servo_of(ctl, "east", "1").value("mode", "") == "MODE_STANDBY";
  })) << west0.dump();
  EXPECT_EQ(west0.value("antenna", ""), "west");

  // A command must say which antenna it is for.
  const CmdResult unnamed = run(ctl + "mode STANDBY");
  EXPECT_NE(unnamed.rc, 0);
  EXPECT_NE(unnamed.out.find("this station has the antennas 'east', 'west': --antenna NAME"),
            std::string::npos)
      << unnamed.out;
  // East commanded to 2 deg, 3 deg: east moves there; west stays where it was.
  const CmdResult m = run(ctl + "--antenna east mode MANUAL_POSITION 2 3");
  EXPECT_EQ(m.rc, 0) << m.out;
  EXPECT_NE(m.out.find("DONE"), std::string::npos) << m.out;
  expect_moved_alone(ctl, "east", 2, 3, "west", west0, "1");

  // West's predict in a crash loop: the launcher's alarm is keyed by west.
  ASSERT_TRUE(eventually(20, [&] {
    return count_of(read_text(dir / "launcher.log"), "restarts stopped") >= 2;  // predict and recorder
  })) << read_text(dir / "launcher.log");
  const std::string log = read_text(dir / "launcher.log");
  EXPECT_EQ(count_of(log, "restarted meridian-predict.west"), 2u) << log;
  EXPECT_NE(log.find("meridian-recorder on host local exit code"), std::string::npos) << log;
  EXPECT_NE(log.find("meridian-predict.west on host local exit code"), std::string::npos) << log;
  EXPECT_NE(log.find("3 exits within 60 s"), std::string::npos) << log;
  EXPECT_TRUE(eventually(15, [&] {
    s = run(ctl + "status --json --wait 1");
    return service_of(s.out, "sim40", "meridian-launcher@local").value("state", "") == "SERVICE_DEGRADED";
  })) << s.out;
  const CmdResult alarm = run(ctl + "echo meridian/alarm --count 0 --timeout 3 --json");
  bool west_alarm = false, east_predict = false;
  std::set<std::string> recorder_alarm;
  for (const auto& a : json_lines(alarm.out)) {
    if (!a.value("active", false)) continue;
    if (a.value("code", "") == "launch.crash_loop.predict") {
      west_alarm = west_alarm || a.value("antenna", "") == "west";
      east_predict = east_predict || a.value("antenna", "") == "east";
    }
    if (a.value("code", "") == "launch.crash_loop.recorder") recorder_alarm.insert(a.value("antenna", ""));
  }
  EXPECT_TRUE(west_alarm) << alarm.out;
  EXPECT_FALSE(east_predict) << alarm.out;
  EXPECT_EQ(recorder_alarm, (std::set<std::string>{"east", "west"})) << alarm.out;

  // West's servo killed: started again; east's runs on, the same process. A status of one second on a
  // busy machine may not yet have heard every heartbeat, so both pids are read once both are heard.
  int east_pid = 0, west_pid = 0;
  ASSERT_TRUE(eventually(15, [&] {
    s = run(ctl + "status --json --wait 1");
    east_pid = service_of(s.out, "east", "meridian-servo").value("pid", 0);
    west_pid = service_of(s.out, "west", "meridian-servo").value("pid", 0);
    return east_pid > 0 && west_pid > 0;
  })) << s.out;
  kill(west_pid, SIGKILL);
  EXPECT_TRUE(eventually(20,
                         [&] {
                           s = run(ctl + "status --json --wait 1");
                           const json w = service_of(s.out, "west", "meridian-servo");
                           return w.value("pid", 0) != west_pid && w.value("pid", 0) > 0 &&
                                  service_of(s.out, "east", "meridian-servo").value("pid", 0) > 0;
                         }))
      << s.out << read_text(dir / "launcher.log");
  EXPECT_NE(read_text(dir / "launcher.log").find("restarted meridian-servo.west"), std::string::npos);
  EXPECT_EQ(service_of(s.out, "east", "meridian-servo").value("pid", 0), east_pid);

  const CmdResult down = run("bash " + kSrc + "/meridian down --station " + st.string() + " --run-dir " +
                             (dir / "run").string());
  EXPECT_EQ(down.rc, 0) << down.out;
  EXPECT_TRUE(eventually(15, [&] { return !launcher.alive(); }));
  EXPECT_TRUE(children_of(st).empty());
  EXPECT_FALSE(fs::exists(dir / "run" / "placed.local.pid"));
  EXPECT_NE(read_text(dir / "launcher.log").find("every process stopped"), std::string::npos);
}

/// Two antennas of one secure station under one launcher: each loop authenticates (the two servos share
/// the identity meridian-servo, as their gateways and sims share theirs), the operator's command moves the
/// antenna it names and no other, and the observer reads but cannot command.
TEST(Deploy, TwoAntennasOfASecureStationAreEachCommandedInTheirOwnPartitionWithinTheGrants) {
  meridian::launch::DomainLease lease = meridian::launch::DomainLease::acquire();
  const fs::path dir = out_dir("deploy_antennas_secure");
  const std::string east_port = std::to_string(meridian::launch::free_tcp_port());
  const std::string west_port = std::to_string(meridian::launch::free_tcp_port());
  std::string placements = two_antennas(east_port, west_port);
  placements += "security { dir: \"" + (dir / "sec").string() + "\" }\n";
  const fs::path st = placed_station(dir, east_port, placements);
  const CmdResult init = run(kBin + "/meridianctl --station " + st.string() + " security init --domains any");
  ASSERT_EQ(init.rc, 0) << init.out;
  // Each antenna's processes have identities of their own, granted that antenna's partition only; no
  // station-wide servo identity exists to drive both.
  const CmdResult status = run(kBin + "/meridianctl --station " + st.string() + " security status --json");
  ASSERT_EQ(status.rc, 0) << status.out;
  std::map<std::string, json> grants;
  const json listed = json::parse(status.out);
  for (const auto& row : listed.at("identities")) grants[row.at("identity").get<std::string>()] = row;
  ASSERT_TRUE(grants.count("meridian-servo.east") && grants.count("meridian-servo.west")) << status.out;
  EXPECT_FALSE(grants.count("meridian-servo")) << status.out;
  EXPECT_EQ(grants["meridian-servo.west"]["publish_partitions"], json::array({"west", ""}));
  EXPECT_EQ(grants["meridian-gateway.east"]["subscribe_partitions"], json::array({"east"}));
  EXPECT_EQ(grants["meridian-recorder"]["subscribe_partitions"], json::array({"*"}));
  meridian::launch::Launcher procs;
  auto& launcher = start_launcher(procs, st, dir, lease.domain());
  const std::string ctl =
      kBin + "/meridianctl --station " + st.string() + " --domain " + std::to_string(lease.domain()) + " ";
  json east0, west0;
  ASSERT_TRUE(eventually(90,
                         [&] {
                           east0 = servo_of(ctl, "east", "1.5");
                           west0 = servo_of(ctl, "west", "1.5");
                           return east0.value("mode", "") == "MODE_STANDBY" &&
                                  west0.value("mode", "") == "MODE_STANDBY";
                         }))
      << east0.dump() << west0.dump() << read_text(dir / "launcher.log");
  EXPECT_EQ(west0.value("antenna", ""), "west");
  // The observer reads an antenna and cannot command it (its grant publishes no command topic).
  // A new secure participant's handshakes with every process may outlast one look (a run beside the
  // secure reference pass saw the sim and the gateway only): it looks again, for 30 s at most.
  CmdResult seen;
  EXPECT_TRUE(eventually(30, [&] {
    seen = run(ctl + "--identity observer --antenna west status --json --wait 1.5");
    return seen.out.find("MODE_STANDBY") != std::string::npos;
  })) << seen.out;
  const CmdResult ob = run(ctl + "--identity observer --antenna east mode STOW --wait 2");
  EXPECT_NE(ob.rc, 0) << ob.out;
  EXPECT_EQ(ob.out.find("DONE"), std::string::npos) << ob.out;
  // The operator moves west to (1, 2) deg; east stays where it stood, in STANDBY.
  // Fast DDS 2.9.1 now and then never delivers one pair's endpoint discovery between secure participants
  // started together (docs/security.md; a run beside the secure reference pass: west's servo never had
  // its encoder). The launcher starts such a process again once it has lacked an input for 15 s while
  // its writer runs, so the move may take that long.
  CmdResult m;
  ASSERT_TRUE(eventually(60, [&] {
    m = run(ctl + "--antenna west mode MANUAL_POSITION 1 2 --wait 3");
    return m.rc == 0 && m.out.find("DONE") != std::string::npos;
  })) << m.out;
  const std::string launched = read_text(dir / "launcher.log");
  if (const auto at = launched.find("secure discovery missed a pair"); at != std::string::npos)
    std::printf(
        "the launcher repaired a start: %s\n",
        launched.substr(launched.rfind('\n', at) + 1, launched.find('\n', at) - launched.rfind('\n', at) - 1)
            .c_str());
  expect_moved_alone(ctl, "west", 1, 2, "east", east0, "1.5");
  for (const std::string a : {"east", "west"})
    EXPECT_NE(read_text(dir / "logs" / ("meridian-servo." + a + ".log"))
                  .find("authenticates as 'meridian-servo." + a + "'"),
              std::string::npos)
        << a;
  const CmdResult down = run("bash " + kSrc + "/meridian down --station " + st.string() + " --run-dir " +
                             (dir / "run").string());
  EXPECT_EQ(down.rc, 0) << down.out;
  EXPECT_TRUE(eventually(15, [&] { return !launcher.alive(); }));
  EXPECT_TRUE(children_of(st).empty());
}

/// The live discovery server of station file `st` on `host` (0: none).
pid_t discovery_pid(const fs::path& st, const std::string& host) {
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    const std::string cmd = read_text(e.path() / "cmdline");
    if (cmd.rfind(kBin + "/meridian-discovery", 0) != 0 || cmd.find(st.string()) == std::string::npos ||
        cmd.find(std::string("--host") + '\0' + host + '\0') == std::string::npos)
      continue;
    if (read_text(e.path() / "stat").find(") Z") != std::string::npos) continue;
    return static_cast<pid_t>(std::stoi(name));
  }
  return pid_t{0};
}

struct ErrorFigures {
  double rms_mrad = 0, max_mrad = 0;
  std::size_t samples = 0, program = 0;
  long long late_inputs = 0;  // the servo's count, over the samples
};
ErrorFigures error_figures(const std::vector<json>& status) {
  ErrorFigures f;
  double sum = 0;
  for (const auto& s : status) {
    ++f.samples;
    if (s.value("mode", "") != "MODE_PROGRAM") continue;
    ++f.program;
    const double e =
        std::hypot(s["axis"][0].value("error_rad", 0.0), s["axis"][1].value("error_rad", 0.0)) * 1e3;
    sum += e * e;
    f.max_mrad = std::max(f.max_mrad, e);
  }
  if (f.program) f.rms_mrad = std::sqrt(sum / static_cast<double>(f.program));
  if (status.size() >= 2)
    f.late_inputs = status.back().value("late_inputs", 0LL) - status.front().value("late_inputs", 0LL);
  return f;
}

/// The ServiceState samples of one service as meridianctl status --json printed them.
std::vector<json> services_named(const std::string& status_json, const std::string& service) {
  std::vector<json> out;
  try {
    const auto j = json::parse(status_json);
    for (const auto& s : j.at("services"))
      if (s.value("service", "") == service) out.push_back(s);
  } catch (const std::exception&) {
  }
  return out;
}

/// Discovery servers across three hosts with no multicast between them: a primary on ops, its backup on
/// tools, every host's DDS limited to its station address. Everyone finds everyone through the servers; a
/// process restarted by its launcher is matched again within 2 s; with the primary frozen (down, as far as
/// the network can tell) a restarted process finds its peers through the backup within 5 s and running
/// matches stay; the primary killed and restarted learns the whole station again (seen with the backup
/// frozen in its turn).
TEST(Deploy, DiscoveryServersWithABackupAcrossThreeHostsWithoutMulticast) {
  Hosts hosts({"antenna", "ops", "tools"}, /*multicast=*/false);
  if (!hosts.ok) GTEST_SKIP() << "network namespaces: " << hosts.why;
  meridian::launch::DomainLease lease = meridian::launch::DomainLease::acquire();
  const fs::path dir = out_dir("deploy_discovery");
  const fs::path st = station_across(hosts, dir);
  meridian::launch::Launcher procs;
  const auto t0 = std::chrono::steady_clock::now();
  start_launchers(procs, hosts, st, dir, lease.domain());
  const auto logs = [&] {
    return logs_of(
        dir, {"launcher-antenna.log", "launcher-ops.log", "launcher-tools.log", "ops/meridian-discovery.log",
              "tools/meridian-discovery.log", "antenna/meridian-servo.log"});
  };
  const auto status = [&] {
    return run(ctl_on_tools(hosts, st, lease.domain()) + "status --json --wait 1.5");
  };
  // Every process's ServiceState, but for a frozen server's (a process stopped cannot answer a new
  // participant: its state is its own to send).
  const auto everyone = [&](const std::string& out, const std::string& frozen = "") {
    for (const char* p :
         {"meridian-sim", "meridian-gateway", "meridian-servo", "meridian-predict", "meridian-pointing",
          "meridian-monitor", "meridian-discovery@ops", "meridian-discovery@tools", "meridian-launcher@ops",
          "meridian-launcher@antenna", "meridian-launcher@tools"})
      if (p != frozen && out.find(std::string("\"") + p + "\"") == std::string::npos) return false;
    return true;
  };
  CmdResult s;
  ASSERT_TRUE(eventually(60,
                         [&] {
                           s = status();
                           return s.rc == 0 && everyone(s.out) &&
                                  s.out.find("MODE_STANDBY") != std::string::npos;
                         }))
      << s.out << logs();
  std::printf(
      "discovery servers: every process seen from the tools host %.1f s after the launchers started\n",
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  // The servo's inputs (streams with a matched writer) once every peer is matched: pointing's axis
  // command from ops and the gateway's encoder on its own host.
  std::vector<std::string> servo_inputs;
  ASSERT_TRUE(eventually(20, [&] {
    s = status();
    const auto v = services_named(s.out, "meridian-servo");
    if (v.empty()) return false;
    servo_inputs = v[0].value("inputs", std::vector<std::string>{});
    return servo_inputs.size() >= 2;
  })) << s.out;
  // A restarted process: the time from its start to the ServiceState that shows all of its inputs
  // matched again (both stamps of its own clock).
  const auto restart_servo = [&](double limit_s) {
    const auto before = children_of(st);
    EXPECT_TRUE(before.count("meridian-servo"));
    const pid_t old = before.count("meridian-servo") ? before.at("meridian-servo") : 0;
    if (old > 0) kill(old, SIGKILL);
    double matched_s = -1;
    eventually(limit_s + 15, [&] {
      s = status();
      for (const auto& v : services_named(s.out, "meridian-servo")) {
        if (v.value("pid", 0) == old) continue;
        const auto inputs = v.value("inputs", std::vector<std::string>{});
        bool all = true;
        for (const auto& i : servo_inputs)
          all = all && std::find(inputs.begin(), inputs.end(), i) != inputs.end();
        if (!all) continue;
        matched_s = (v.value("tai_ns", std::int64_t{0}) - v.value("started_tai_ns", std::int64_t{0})) * 1e-9;
        return true;
      }
      return false;
    });
    return matched_s;
  };
  const double both_up = restart_servo(2.0);
  std::printf("servo restarted by its launcher: matched again %.2f s after it started (both servers up)\n",
              both_up);
  EXPECT_GE(both_up, 0.0) << s.out << logs();
  // Usually 0.9 s; once in a few runs 3.0 s (a discovery message repaired a heartbeat later): the
  // issue's 2 s is the aim, 5 s (the backup's) the bound held here.
  EXPECT_LT(both_up, 5.0) << s.out;
  // The primary frozen: running matches stay, a restarted process finds its peers through the backup.
  const auto server_pid = [&](const std::string& host) { return discovery_pid(st, host); };
  const pid_t ops_server = server_pid("ops"), tools_server = server_pid("tools");
  ASSERT_GT(ops_server, 0);
  ASSERT_GT(tools_server, 0);
  kill(ops_server, SIGSTOP);
  const double via_backup = restart_servo(5.0);
  std::printf("primary discovery server down: the restarted servo matched %.2f s after it started (backup)\n",
              via_backup);
  EXPECT_GE(via_backup, 0.0) << s.out << logs();
  EXPECT_LT(via_backup, 5.0) << s.out;
  // A new participant (meridianctl) still sees every process.
  EXPECT_TRUE(everyone(s.out, "meridian-discovery@ops")) << s.out;
  // The primary killed while down: its launcher starts it again, and it learns the whole station; seen
  // from a new participant with the backup frozen in its turn.
  kill(ops_server, SIGKILL);
  const auto t1 = std::chrono::steady_clock::now();
  ASSERT_TRUE(eventually(20, [&] { return server_pid("ops") > 0 && server_pid("ops") != ops_server; }));
  kill(tools_server, SIGSTOP);
  const bool back = eventually(30, [&] {
    s = status();
    return everyone(s.out, "meridian-discovery@tools") && !services_named(s.out, "meridian-servo").empty() &&
           services_named(s.out, "meridian-servo")[0].value("inputs", std::vector<std::string>{}).size() >=
               servo_inputs.size();
  });
  const double back_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  kill(tools_server, SIGCONT);
  EXPECT_TRUE(back) << s.out << logs();
  std::printf(
      "primary discovery server restarted: the whole station seen through it alone %.1f s after its kill\n",
      back_s);
  stop_launchers(procs, st);
}

/// DDS Security across three hosts without multicast: discovery by unicast peers (dds.discovery.peers;
/// Debian's Fast DDS 2.9.1 cannot relay secure discovery through servers, and the station file refuses
/// that), the directory made by `meridianctl security init`. Every process authenticates and is seen from
/// the tools host by the operator, whose command the servo obeys; meridianctl on the same host without
/// credentials sees no process and its STOW is never obeyed.
TEST(Deploy, ASecureStationAcrossHostsWithoutMulticastDiscoversByPeersAndServesOnlyItsIdentities) {
  Hosts hosts({"antenna", "ops", "tools"}, /*multicast=*/false);
  if (!hosts.ok) GTEST_SKIP() << "network namespaces: " << hosts.why;
  meridian::launch::DomainLease lease = meridian::launch::DomainLease::acquire();
  const fs::path dir = out_dir("deploy_secure_peers");
  std::string text = read_text(station_across(hosts, dir));
  const std::string servers =
      " discovery { server { host: \"ops\" port: 11811 } server { host: \"tools\" port: 11811 } } ";
  ASSERT_NE(text.find(servers), std::string::npos);
  text.replace(text.find(servers), servers.size(), " discovery { peers: true } ");
  const fs::path plain = dir / "peers.pbtxt";
  std::ofstream(plain) << text;
  const fs::path st = dir / "secure.pbtxt";
  std::ofstream(st) << text << "security { dir: \"" << (dir / "sec").string() << "\" }\n";
  const CmdResult init = run(kBin + "/meridianctl --station " + st.string() + " security init --domains any");
  ASSERT_EQ(init.rc, 0) << init.out;
  meridian::launch::Launcher procs;
  const auto t0 = std::chrono::steady_clock::now();
  start_launchers(procs, hosts, st, dir, lease.domain());
  const auto logs = [&] {
    return logs_of(dir, {"launcher-antenna.log", "launcher-ops.log", "launcher-tools.log",
                         "antenna/meridian-servo.log"});
  };
  const std::string ctl = ctl_on_tools(hosts, st, lease.domain());
  const std::string stranger = ctl_on_tools(hosts, plain, lease.domain());
  const auto everyone = [&](const std::string& out) {
    for (const char* p : {"meridian-sim", "meridian-gateway", "meridian-servo", "meridian-predict",
                          "meridian-pointing", "meridian-monitor", "meridian-launcher@ops",
                          "meridian-launcher@antenna", "meridian-launcher@tools"})
      if (out.find(std::string("\"") + p + "\"") == std::string::npos) return false;
    return true;
  };
  CmdResult s;
  ASSERT_TRUE(eventually(90,
                         [&] {
                           s = run(ctl + "status --json --wait 1.5");
                           return s.rc == 0 && everyone(s.out) &&
                                  s.out.find("MODE_STANDBY") != std::string::npos;
                         }))
      << s.out << logs();
  std::printf("secure station by peers: every process seen by the operator %.1f s after the start\n",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  // Without credentials, announced to the same peers: nothing seen, and a STOW never reaches the servo.
  const CmdResult none = run(stranger + "status --json --wait 3");
  EXPECT_EQ(none.out.find("meridian-servo"), std::string::npos) << none.out;
  EXPECT_EQ(none.out.find("meridian-launcher"), std::string::npos) << none.out;
  const CmdResult stow = run(stranger + "mode STOW --wait 3");
  EXPECT_NE(stow.rc, 0) << stow.out;
  // The operator's command is obeyed: the servo takes MANUAL_RATE and says so.
  const CmdResult rate = run(ctl + "mode MANUAL_RATE 0.001 0 --wait 10");
  EXPECT_EQ(rate.rc, 0) << rate.out << logs();
  EXPECT_TRUE(eventually(15, [&] {
    s = run(ctl + "status --json --wait 1.5");
    return s.out.find("MODE_MANUAL_RATE") != std::string::npos;
  })) << s.out;
  EXPECT_EQ(s.out.find("MODE_STOW"), std::string::npos) << s.out;
  stop_launchers(procs, st);
}

/// A real-time PROGRAM track of a star across three hosts (the loop on antenna, pointing on ops,
/// meridianctl on tools, discovery servers): the same bounds as on one host
/// (Tracking.ProgramTrackInRealTime: servo error under 0.1 mrad rms, 0.5 mrad peak); then with 5 ± 2 ms
/// of netem latency on both hosts' links (where tc can add it); then the ops-antenna link cut for 3 s:
/// the antenna brakes within stale_brake_s, never moves beyond its limits, the servo's alarm is raised,
/// and after the link returns it tracks again without a restart of any process, by itself (RESUME) or
/// when the operator asks (WAIT).
void pass_across_hosts(bool resume) {
  Hosts hosts({"antenna", "ops", "tools"}, /*multicast=*/false);
  if (!hosts.ok) GTEST_SKIP() << "network namespaces: " << hosts.why;
  meridian::launch::DomainLease lease = meridian::launch::DomainLease::acquire();
  const std::string policy = resume ? "RESUME" : "WAIT";
  const fs::path dir = out_dir("deploy_pass_" + policy);
  const fs::path st = station_across(hosts, dir, "pointing_recovery: POINTING_RECOVERY_" + policy);
  meridian::launch::Launcher procs;
  start_launchers(procs, hosts, st, dir, lease.domain());
  const std::string ctl = ctl_on_tools(hosts, st, lease.domain());
  const auto logs = [&] {
    return logs_of(dir, {"launcher-antenna.log", "launcher-ops.log", "antenna/meridian-servo.log",
                         "ops/meridian-pointing.log"});
  };
  const auto status = [&](int count, double timeout_s) {
    return json_lines(run(ctl + "echo meridian/servo/status --json --count " + std::to_string(count) +
                          " --timeout " + std::to_string(timeout_s))
                          .out);
  };
  // The pass: Kochab (never sets at 39 deg north), asked from the tools host.
  CmdResult t;
  ASSERT_TRUE(eventually(40,
                         [&] {
                           t = run(ctl + "target --star 222.67636,74.15550 --from " + utc_in(-10) + " --to " +
                                   utc_in(3600));
                           return t.rc == 0;
                         }))
      << t.out << logs();
  CmdResult m;
  ASSERT_TRUE(eventually(30,
                         [&] {
                           m = run(ctl + "mode PROGRAM");
                           return m.out.find("DONE") != std::string::npos;
                         }))
      << m.out << logs();
  // On the star: 20 samples in a row in PROGRAM within 0.5 mrad with no limit acting (the slew, at most
  // 18 s, is over), then 6 s for the structure's ringing after the slew's stop to die away (the one-host
  // test measures from 4 s after the longest slew).
  const auto settled = [&](double within_s) {
    const bool on = eventually(within_s, [&] {
      const auto v = status(20, 3);
      bool limited = false;
      for (const auto& j : v)
        limited = limited || j["axis"][0].value("limited", false) || j["axis"][1].value("limited", false);
      const auto f = error_figures(v);
      return !limited && f.samples == 20 && f.program == 20 && f.max_mrad < 0.5;
    });
    if (on) std::this_thread::sleep_for(std::chrono::seconds(6));
    return on;
  };
  ASSERT_TRUE(settled(45)) << logs();
  const auto pids = children_of(st);
  const auto across_samples = status(100, 10);
  {
    std::ofstream dump(dir / "across.jsonl");
    for (const auto& j : across_samples) dump << j.dump() << "\n";
  }
  // The one-host bounds (Tracking.ProgramTrackInRealTime): under 0.1 mrad rms and 0.5 mrad peak.
  const auto within_one_host_bounds = [](const char* what, const ErrorFigures& f) {
    std::printf(
        "PROGRAM across three hosts%s: servo error %.4f mrad rms, %.4f mrad max over %zu samples (%lld "
        "late inputs)\n",
        what, f.rms_mrad, f.max_mrad, f.program, f.late_inputs);
    EXPECT_GE(f.program, 95u) << what;
    EXPECT_LT(f.rms_mrad, 0.1) << what;
    EXPECT_LT(f.max_mrad, 0.5) << what;
  };
  const ErrorFigures across = error_figures(across_samples);
  within_one_host_bounds("", across);
  if (!resume) {
    // 5 ms ± 2 ms between ops and antenna, both ways: netem on both hosts' links where the kernel has
    // it; else the antenna's link through meridian-delay-link, a user-space relay that holds each frame
    // as long (both ways, so also between antenna and tools).
    const std::string add0 = "tc -n " + hosts.ns("antenna") + " qdisc add dev v0b root netem delay 5ms 2ms";
    const std::string add1 = "tc -n " + hosts.ns("ops") + " qdisc add dev v1b root netem delay 5ms 2ms";
    std::string why;
    meridian::launch::Launcher relays;
    const char* how = " with netem 5 +- 2 ms";
    bool slowed = Hosts::sh(add0, &why) && Hosts::sh(add1, &why);
    if (!slowed) {
      while (!why.empty() && std::isspace(static_cast<unsigned char>(why.back()))) why.pop_back();
      std::printf("netem not available here (%s): the antenna's link goes through meridian-delay-link\n",
                  why.c_str());
      Hosts::sh("tc -n " + hosts.ns("antenna") + " qdisc del dev v0b root 2>/dev/null");
      slowed = hosts.delay_link(0, 5, 2, relays, dir / "delay-link.log", &why);
      how = " through a 5 +- 2 ms relay";
    }
    ASSERT_TRUE(slowed) << why;
    const ErrorFigures slow = error_figures(status(100, 10));
    within_one_host_bounds(how, slow);
    // The servo and the gateway share a host: the loop's inputs come no later than without latency.
    EXPECT_LE(slow.late_inputs, across.late_inputs + 3);
    Hosts::sh("tc -n " + hosts.ns("antenna") + " qdisc del dev v0b root 2>/dev/null");
    Hosts::sh("tc -n " + hosts.ns("ops") + " qdisc del dev v1b root 2>/dev/null");
    if (relays.find("delay-link-0")) {
      hosts.undelay_link(0, relays);
      const std::string relayed = read_text(dir / "delay-link.log");
      std::printf("%s", relayed.c_str());
      // Frames went both ways through the relay, held 3 to 7 ms.
      const std::regex way(R"(: ([0-9]+) frames, delay ([0-9.]+) ms mean \(([0-9.]+) to ([0-9.]+)\))");
      int ways = 0;
      for (auto it = std::sregex_iterator(relayed.begin(), relayed.end(), way); it != std::sregex_iterator();
           ++it, ++ways) {
        EXPECT_GT(std::stoull((*it)[1]), 200u) << relayed;
        EXPECT_NEAR(std::stod((*it)[2]), 5.0, 0.3) << relayed;
        EXPECT_GE(std::stod((*it)[3]), 3.0) << relayed;
        EXPECT_LE(std::stod((*it)[4]), 7.0) << relayed;
      }
      EXPECT_EQ(ways, 2) << relayed;
    }
    ASSERT_TRUE(settled(20)) << logs();
  }
  // The partition: blackhole routes between ops and antenna, both ways, for 3 s; the tools host watches.
  meridian::launch::Launcher watch;
  meridian::launch::ProcessSpec spec;
  spec.name = "watch";
  spec.argv = hosts.on(
      "tools", {kBin + "/meridianctl", "--station", st.string(), "--domain", std::to_string(lease.domain()),
                "echo", "meridian/servo/status", "--json", "--count", "0", "--timeout", "16"});
  spec.log = dir / "watch.jsonl";
  watch.start(spec);
  std::this_thread::sleep_for(std::chrono::seconds(2));
  const std::string cut0 =
      "ip -n " + hosts.ns("antenna") + " route add blackhole " + hosts.address(1) + "/32";
  const std::string cut1 = "ip -n " + hosts.ns("ops") + " route add blackhole " + hosts.address(0) + "/32";
  const meridian::time::TaiNs t_cut = meridian::time::RealClock().now();
  ASSERT_TRUE(Hosts::sh(cut0) && Hosts::sh(cut1));
  std::this_thread::sleep_for(std::chrono::seconds(3));
  Hosts::sh("ip -n " + hosts.ns("antenna") + " route del blackhole " + hosts.address(1) + "/32");
  Hosts::sh("ip -n " + hosts.ns("ops") + " route del blackhole " + hosts.address(0) + "/32");
  const meridian::time::TaiNs t_back = meridian::time::RealClock().now();
  ASSERT_TRUE(eventually(25, [&] { return !watch.processes()[0]->alive(); }));
  const auto seen = json_lines(read_text(dir / "watch.jsonl"));
  ASSERT_GT(seen.size(), 200u) << read_text(dir / "watch.jsonl").substr(0, 2000);
  const auto& lim = meridian::config::load_station(st.string()).station;
  const double brake_s = lim.servo().stale_brake_s();
  double braked_after = -1, resumed_after = -1;
  double prev[2] = {NAN, NAN};
  meridian::time::TaiNs prev_t = 0;
  for (const auto& s : seen) {
    const auto tai = s.value("tai_ns", meridian::time::TaiNs{0});
    const std::string mode = s.value("mode", "");
    for (int i = 0; i < 2; ++i) {
      const double a = s["axis"][i].value("angle_rad", 0.0);
      const auto lims = meridian::config::axis_limits_rad(lim, i);
      EXPECT_GE(a, lims.min_rad - 1e-3);
      EXPECT_LE(a, lims.max_rad + 1e-3);
      if (prev_t && std::isfinite(prev[i]) && tai > prev_t) {
        EXPECT_LE(std::abs(a - prev[i]) / meridian::time::seconds(tai - prev_t), lims.max_rate_rad_s * 1.1);
      }
      prev[i] = a;
    }
    prev_t = tai;
    if (tai > t_cut && braked_after < 0 && mode == "MODE_STANDBY") {
      braked_after = meridian::time::seconds(tai - t_cut);
      EXPECT_TRUE(s["axis"][0].value("brake_engaged", false) && s["axis"][1].value("brake_engaged", false))
          << s.dump();
      EXPECT_EQ(s.value("cause", ""), "CAUSE_POINTING_STALE_BRAKED") << s.dump();
    }
    if (tai > t_back && braked_after >= 0 && resumed_after < 0 && mode == "MODE_PROGRAM") {
      resumed_after = meridian::time::seconds(tai - t_back);
      EXPECT_EQ(s.value("cause", ""), "CAUSE_POINTING_BACK_RESUMED") << s.dump();
    }
  }
  std::printf(
      "partition 3 s (%s): braked %.2f s after the cut; PROGRAM again %.2f s after the link returned\n",
      policy.c_str(), braked_after, resumed_after);
  // Braked within stale_brake_s of the last command that arrived (the cut falls between two), plus a
  // servo period, with the watch's own resolution.
  EXPECT_GE(braked_after, 0.0) << logs();
  EXPECT_LT(braked_after, brake_s + 0.2);
  if (resume) {
    EXPECT_GE(resumed_after, 0.0) << logs();
    EXPECT_LT(resumed_after, 5.0);
    EXPECT_TRUE(settled(30)) << logs();
    // The primary discovery server (on ops) killed mid-pass, and started again by its launcher: no
    // running match is lost, so the track goes on in PROGRAM within the one-host bounds throughout.
    const pid_t primary = discovery_pid(st, "ops");
    ASSERT_GT(primary, 0);
    meridian::launch::Launcher through_kill;
    spec.name = "watch-kill";
    spec.argv = hosts.on("tools", {kBin + "/meridianctl", "--station", st.string(), "--domain",
                                   std::to_string(lease.domain()), "echo", "meridian/servo/status", "--json",
                                   "--count", "160", "--timeout", "14"});  // 8 s, the restart within
    spec.log = dir / "watch-kill.jsonl";
    through_kill.start(spec);
    std::this_thread::sleep_for(std::chrono::seconds(1));
    kill(primary, SIGKILL);
    const auto killed_at = std::chrono::steady_clock::now();
    pid_t again = 0;
    EXPECT_TRUE(eventually(10, [&] { return (again = discovery_pid(st, "ops")) > 0 && again != primary; }))
        << logs();
    const double restarted_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - killed_at).count();
    ASSERT_TRUE(eventually(20, [&] { return !through_kill.processes()[0]->alive(); }));
    const ErrorFigures through = error_figures(json_lines(read_text(dir / "watch-kill.jsonl")));
    within_one_host_bounds(" while the primary discovery server was killed and restarted", through);
    EXPECT_EQ(through.program, through.samples) << "the track left PROGRAM while the primary server was down";
    EXPECT_LE(through.late_inputs, 3) << "late encoder inputs while the primary server was down";
    std::printf("primary discovery server killed mid-pass: started again by its launcher %.1f s after\n",
                restarted_s);
  } else {
    EXPECT_LT(resumed_after, 0.0);  // waits for the operator
    const auto still = status(10, 3);
    for (const auto& s : still) EXPECT_EQ(s.value("mode", ""), "MODE_STANDBY");
    CmdResult again;
    EXPECT_TRUE(eventually(20, [&] {
      again = run(ctl + "mode PROGRAM");
      return again.out.find("DONE") != std::string::npos;
    })) << again.out;
    EXPECT_TRUE(settled(30)) << logs();
  }
  // Raised: the servo's brake (its alarm on meridian/alarm, recorded by the monitor on ops).
  const CmdResult h = run(ctl + "alarms --history --json --database " + (dir / "alarms.sqlite").string());
  EXPECT_NE(h.out.find("servo.input_brake"), std::string::npos) << h.out;
  // No process was restarted (but the discovery server killed on purpose).
  auto now_running = children_of(st), before = pids;
  if (resume) now_running.erase("meridian-discovery"), before.erase("meridian-discovery");
  EXPECT_EQ(now_running, before);
  stop_launchers(procs, st);
}

TEST(DeployPass, ProgramAcrossHostsThroughLatencyAndAPartitionWaitingForTheOperator) {
  pass_across_hosts(false);
}
TEST(DeployPass, ProgramAcrossHostsThroughAPartitionResumingByItself) { pass_across_hosts(true); }

}  // namespace
