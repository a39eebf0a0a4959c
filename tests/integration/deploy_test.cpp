// The per-host launcher (./meridian up): a station file with hosts and placements, its processes started,
// supervised (a killed one started again, a crash loop stopped and reported) and stopped with nothing left
// behind, by SIGTERM or by ./meridian down.
#include "harness.hpp"

namespace {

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
  std::map<std::string, pid_t> out;
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream in(e.path() / "cmdline");
    std::string cmd((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (cmd.find(station.string()) == std::string::npos) continue;
    const std::string exe = cmd.substr(0, cmd.find('\0'));
    const std::string base = fs::path(exe).filename();
    if (base == "meridian-launcher") continue;
    std::ifstream stat(e.path() / "stat");
    std::string s((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
    if (s.find(") Z") != std::string::npos) continue;  // a zombie: gone
    out[base] = std::stoi(name);
  }
  return out;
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

TEST(Deploy, TheLauncherStartsWhatIsPlacedRestartsAKilledProcessAndStopsAFailingOne) {
  meridian::launch::DomainLease lease = meridian::launch::DomainLease::acquire();
  const fs::path dir = out_dir("deploy_launcher");
  const std::string port = std::to_string(meridian::launch::free_tcp_port());
  // meridian-predict is given an option it does not know: it exits at once, every time.
  const fs::path st =
      placed_station(dir, port,
                     "placement { process: \"meridian-sim\" host: \"local\" }\n"
                     "placement { process: \"meridian-gateway\" host: \"local\" }\n"
                     "placement { process: \"meridian-servo\" host: \"local\" }\n"
                     "placement { process: \"meridian-predict\" host: \"local\" arg: \"--no-such-option\" }\n"
                     "supervision { restart_min_s: 0.2 crash_loop_exits: 3 crash_loop_window_s: 60 }\n");
  meridian::launch::Launcher procs;
  auto& launcher = start_launcher(procs, st, dir, lease.domain());
  const std::string ctl =
      kBin + "/meridianctl --station " + st.string() + " --domain " + std::to_string(lease.domain()) + " ";

  // Found by its address (127.0.0.1 is this machine's), the three placed loops run, each with its log.
  ASSERT_TRUE(eventually(20, [&] {
    const auto c = children_of(st);
    return c.count("meridian-sim") && c.count("meridian-gateway") && c.count("meridian-servo");
  })) << read_text(dir / "launcher.log");
  EXPECT_TRUE(fs::exists(dir / "run" / "placed.local.pid"));
  CmdResult s;
  ASSERT_TRUE(eventually(30, [&] {
    s = run(ctl + "status --json --wait 1");
    return s.rc == 0 && s.out.find("\"meridian-launcher@local\"") != std::string::npos &&
           s.out.find("\"meridian-gateway\"") != std::string::npos &&
           s.out.find("MODE_STANDBY") != std::string::npos;
  })) << s.out;
  for (const char* p : {"meridian-sim", "meridian-gateway", "meridian-servo"})
    EXPECT_TRUE(fs::exists(dir / "logs" / (std::string(p) + ".log"))) << p;

  // The predict that cannot start: three exits within the window, then no more restarts and an alarm.
  ASSERT_TRUE(eventually(20, [&] {
    return read_text(dir / "launcher.log").find("restarts stopped") != std::string::npos;
  })) << read_text(dir / "launcher.log");
  const std::string log = read_text(dir / "launcher.log");
  EXPECT_EQ(count_of(log, "restarted meridian-predict"), 2u) << log;
  EXPECT_NE(log.find("3 exits within 60 s"), std::string::npos) << log;
  ASSERT_TRUE(eventually(15, [&] {
    s = run(ctl + "status --json --wait 1");
    return s.out.find("SERVICE_DEGRADED") != std::string::npos;
  })) << s.out;
  const CmdResult alarm = run(ctl + "echo meridian/alarm --count 1 --json");
  EXPECT_NE(alarm.out.find("launch.crash_loop.predict"), std::string::npos) << alarm.out;

  // The servo killed: started again (a new pid) by the launcher.
  const pid_t servo = children_of(st).at("meridian-servo");
  kill(servo, SIGKILL);
  ASSERT_TRUE(eventually(10, [&] {
    const auto c = children_of(st);
    return c.count("meridian-servo") && c.at("meridian-servo") != servo;
  })) << read_text(dir / "launcher.log");
  EXPECT_NE(read_text(dir / "launcher.log").find("restarted meridian-servo"), std::string::npos);

  // ./meridian down stops the launcher, which stops its processes: nothing is left, the pid file gone.
  const CmdResult down = run("bash " + kSrc + "/meridian down --station " + st.string() + " --run-dir " +
                             (dir / "run").string());
  EXPECT_EQ(down.rc, 0) << down.out;
  EXPECT_TRUE(eventually(15, [&] { return !launcher.alive(); }));
  EXPECT_TRUE(children_of(st).empty());
  EXPECT_FALSE(fs::exists(dir / "run" / "placed.local.pid"));
  EXPECT_NE(read_text(dir / "launcher.log").find("every process stopped"), std::string::npos);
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

/// Network namespaces for a multi-host test: a switch (a bridge in a namespace of its own) and one
/// namespace per host, each with a veth to the switch and an address of its own; all removed when it goes.
struct Hosts {
  std::string tag = "mt" + std::to_string(getpid() % 100000);
  std::string subnet;  // "10.213.N."
  std::vector<std::string> names;
  bool ok = false;
  std::string why;
  static bool sh(const std::string& c, std::string* out = nullptr) {
    const CmdResult r = run(c);
    if (out) *out = r.out;
    return r.rc == 0;
  }
  std::string ns(const std::string& host) const { return tag + "_" + host; }
  std::string address(std::size_t i) const { return subnet + std::to_string(i + 1); }
  explicit Hosts(std::vector<std::string> hosts) : names(std::move(hosts)) {
    subnet = "10.213." + std::to_string(getpid() % 250) + ".";
    const std::string sw = tag + "_sw";
    if (geteuid() != 0) {
      why = "not root: network namespaces cannot be made";
      return;
    }
    if (!fs::exists("/usr/sbin/ip")) {
      why = "no /usr/sbin/ip (iproute2)";
      return;
    }
    if (!sh("ip netns add " + sw, &why) || !sh("ip -n " + sw + " link add br0 type bridge", &why) ||
        !sh("ip -n " + sw + " link set br0 up", &why))
      return;
    for (std::size_t i = 0; i < names.size(); ++i) {
      const std::string n = ns(names[i]), a = "v" + std::to_string(i) + "a",
                        b = "v" + std::to_string(i) + "b";
      const std::string cmds[] = {
          "ip netns add " + n,
          "ip -n " + sw + " link add " + a + " type veth peer name " + b + " netns " + n,
          "ip -n " + sw + " link set " + a + " master br0",
          "ip -n " + sw + " link set " + a + " up",
          "ip -n " + n + " link set lo up",
          "ip -n " + n + " addr add " + address(i) + "/24 dev " + b,
          "ip -n " + n + " link set " + b + " up",
          "ip -n " + n + " route add 224.0.0.0/4 dev " + b};
      for (const auto& c : cmds)
        if (!sh(c, &why)) {
          why = c + ": " + why;
          return;
        }
    }
    ok = true;
  }
  ~Hosts() {
    for (const auto& h : names) sh("ip netns del " + ns(h) + " 2>/dev/null");
    sh("ip netns del " + tag + "_sw 2>/dev/null");
  }
  /// The command line that runs `cmd` on `host`.
  std::vector<std::string> on(const std::string& host, std::vector<std::string> cmd) const {
    std::vector<std::string> v = {"/usr/sbin/ip", "netns", "exec", ns(host)};
    v.insert(v.end(), cmd.begin(), cmd.end());
    return v;
  }
};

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
  for (const char* h : {"antenna", "ops"}) {
    meridian::launch::ProcessSpec spec;
    spec.name = std::string("launcher-") + h;
    // Each finds its host by its namespace's address: no --host.
    spec.argv = hosts.on(
        h, {kBin + "/meridian-launcher", "--station", st.string(), "--domain", std::to_string(lease.domain()),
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
  for (auto& p : procs.processes()) p->signal(SIGTERM);
  EXPECT_TRUE(eventually(15, [&] {
    for (auto& p : procs.processes())
      if (p->alive()) return false;
    return true;
  }));
  EXPECT_TRUE(children_of(st).empty());
}

}  // namespace
