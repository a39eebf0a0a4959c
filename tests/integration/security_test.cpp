// DDS Security over real processes: a station with security on tracks the reference pass with the same
// figures in lockstep and tracks in real time; a participant without credentials, one from another CA, the
// observer and the operator are each held to what they may do; bad credentials stop a process with the
// reason; the recorder records a secure pass, encrypted topics included; and a capture between two hosts
// holds no plaintext of an encrypted topic.
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>

#include <cstring>
#include <thread>

#include "config/station.hpp"
#include "dds/participant.hpp"
#include "harness.hpp"
#include "netns.hpp"
#include "security/security.hpp"

namespace {

namespace md = meridian::dds;
namespace ms = meridian::security;
namespace msg = meridian::msg;

const std::string kProfiles = kSrc + "/deploy/profiles/meridian.xml";

/// A shipped scenario on another station file.
fs::path on_station(const std::string& shipped, const fs::path& station, const fs::path& dir,
                    const std::string& extra = "") {
  std::string text = read_text(kSrc + "/deploy/scenarios/" + shipped);
  const std::string key = "station: \"deploy/stations/sim40.pbtxt\"";
  EXPECT_NE(text.find(key), std::string::npos);
  text.replace(text.find(key), key.size(), "station: \"" + station.string() + "\"");
  const fs::path p = dir / shipped;
  std::ofstream(p) << text << extra;
  return p;
}

std::unique_ptr<md::Participant> stranger(unsigned domain, const std::string& name) {
  return std::make_unique<md::Participant>(kProfiles, domain, name);
}
std::unique_ptr<md::Participant> as(const fs::path& sec, const std::string& id, unsigned domain) {
  return std::make_unique<md::Participant>(kProfiles, domain, "test-" + id, "", "",
                                           ms::participant_properties(sec, id));
}

/// Readers of a few topics of every class, counting what arrives.
struct Ears {
  md::Reader<msg::ServoStatus> status;
  md::Reader<msg::Encoder> encoder;
  md::Reader<msg::ClockTick> clock;
  md::Reader<msg::ServiceState> state;
  md::Reader<msg::AxisCommand> pointing;
  std::size_t heard = 0;
  explicit Ears(md::Participant& p)
      : status(p.reader<md::topic::ServoStatus>()),
        encoder(p.reader<md::topic::Encoder>()),
        clock(p.reader<md::topic::Clock>()),
        state(p.reader<md::topic::ServiceState>()),
        pointing(p.reader<md::topic::PointingCommand>()) {}
  void listen() {
    msg::ServoStatus s;
    msg::Encoder e;
    msg::ClockTick c;
    msg::ServiceState st;
    msg::AxisCommand a;
    while (status.take(s)) ++heard;
    while (encoder.take(e)) ++heard;
    while (clock.take(c)) ++heard;
    while (state.take(st)) ++heard;
    while (pointing.take(a)) ++heard;
  }
};

msg::ModeCommand stow(std::uint64_t seq) {
  msg::ModeCommand c;
  c.antenna("sim40");
  c.tai_ns(0);
  c.seq(seq);
  c.mode(msg::MODE_STOW);
  c.source("intruder");
  return c;
}

TEST(Security, TheReferencePassWithSecurityHasTheSameFiguresAndStrangersNeitherHearNorAreHeard) {
  const fs::path dir = out_dir("sec-lockstep");
  const fs::path st = secure_station(dir);
  const fs::path other = dir / "other";  // another station's CAs
  secure_station(other);
  const json plain = scenario(kSrc + "/deploy/scenarios/reference_pass_1972.pbtxt", dir / "plain", 0, true);

  const auto lease = meridian::launch::DomainLease::acquire();
  const unsigned dom = lease.domain();
  meridian::launch::Launcher procs;
  meridian::launch::ProcessSpec spec;
  spec.name = "meridian-scenario";
  spec.argv = {kBin + "/meridian-scenario",
               on_station("reference_pass_1972.pbtxt", st, dir).string(),
               "--out",
               (dir / "secure").string(),
               "--domain",
               std::to_string(dom)};
  spec.log = dir / "scenario.log";

  // Without credentials; with another CA's operator; the observer; the operator; the pointing service.
  // They join before the station, so that its start is not also theirs (secure handshakes in one burst).
  auto none = stranger(dom, "stranger");
  auto foreign = as(other / "sec", ms::kOperator, dom);
  auto observer = as(dir / "sec", ms::kObserver, dom);
  auto observer_joined = std::chrono::steady_clock::now();
  int observer_joins = 1;
  auto op = as(dir / "sec", ms::kOperator, dom);
  auto pointing = as(dir / "sec", "meridian-pointing", dom);
  Ears none_ears(*none), foreign_ears(*foreign);
  auto none_mode = none->writer<md::topic::ServoMode>();
  auto none_drive = none->writer<md::topic::Drive>();
  auto foreign_mode = foreign->writer<md::topic::ServoMode>();
  auto observer_status = observer->reader<md::topic::ServoStatus>();
  std::size_t observer_matched = 0;
  // What the grants forbid cannot even be created.
  EXPECT_THROW(observer->writer<md::topic::ServoMode>(), md::DdsError);
  EXPECT_THROW(observer->writer<md::topic::PointingRequest>(), md::DdsError);
  EXPECT_THROW(observer->writer<md::topic::Drive>(), md::DdsError);
  EXPECT_THROW(op->writer<md::topic::Drive>(), md::DdsError);
  EXPECT_THROW(pointing->writer<md::topic::Drive>(), md::DdsError);

  auto& run_secure = procs.start(spec);
  observer_joined = std::chrono::steady_clock::now();

  std::size_t observed = 0, matched = 0;
  std::uint64_t seq = 1000000;
  while (run_secure.alive()) {
    none_ears.listen();
    foreign_ears.listen();
    msg::ServoStatus s;
    while (observer_status.take(s)) ++observed;
    observer_matched = std::max(observer_matched, observer_status.matched());
    // Fast DDS 2.9.1 now and then never delivers the endpoint discovery between secure participants that
    // start together (docs/security.md): an observer that has matched no servo 8 s after it joined joins
    // again, as the runner's own processes do, twice at most. Refusals are judged whatever the joins.
    if (observer_matched == 0 && observer_joins < 3 &&
        std::chrono::steady_clock::now() - observer_joined > std::chrono::seconds(8)) {
      observer_status = {};
      observer.reset();
      observer = as(dir / "sec", ms::kObserver, dom);
      observer_status = observer->reader<md::topic::ServoStatus>();
      observer_joined = std::chrono::steady_clock::now();
      ++observer_joins;
    }
    auto c = stow(++seq);
    none_mode.write(c);
    foreign_mode.write(c);
    msg::DriveCommand d;
    d.antenna("sim40");
    d.seq(seq);
    d.valve_ma()[0] = d.valve_ma()[1] = 5.0;
    d.enable()[0] = d.enable()[1] = true;
    none_drive.write(d);
    matched = std::max({matched, none_mode.matched(), none_drive.matched(), foreign_mode.matched()});
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_TRUE(run_secure.exit() && run_secure.exit()->exited && run_secure.exit()->code == 0)
      << log_tail(spec.log);
  EXPECT_EQ(none_ears.heard, 0u) << "a participant without credentials read samples";
  EXPECT_EQ(foreign_ears.heard, 0u) << "a participant of another CA read samples";
  EXPECT_EQ(matched, 0u) << "a reader matched a writer without credentials";
  // It looks every 50 ms at a best-effort keep-last-1 reader: about 14 a second however fast the run.
  EXPECT_GT(observed, 20u) << "the observer reads servo status (it joined " << observer_joins
                           << " times, matched at most " << observer_matched << " writers)";
  std::printf(
      "stranger and foreign operator: %zu samples heard, %zu readers matched, %llu STOW commands "
      "and drives refused; observer read %zu servo status samples\n",
      none_ears.heard + foreign_ears.heard, matched, static_cast<unsigned long long>(seq - 1000000),
      observed);

  std::ifstream in(dir / "secure" / "summary.json");
  ASSERT_TRUE(in);
  const json secure = json::parse(in);
  // Lockstep: the same figures, segment by segment, and no command but the scenario's own was obeyed.
  ASSERT_EQ(secure["segments"].size(), plain["segments"].size());
  for (std::size_t i = 0; i < plain["segments"].size(); ++i)
    EXPECT_EQ(secure["segments"][i], plain["segments"][i]) << i;
  // Before time starts the runner may restart predict and pointing and ask for the target again (the
  // repair of a secure start, docs/security.md): the predict request's acks then repeat, for the same
  // table. Every other command is acknowledged alike in both runs.
  auto acks = [](const json& s, bool predict) {
    json out = json::array();
    for (const auto& a : s["acks"])
      if ((a["command_topic"] == "meridian/predict/request") == predict)
        out.push_back({a["command_topic"], a["command_seq"], a["status"], a["reason"],
                       predict ? json(0) : a["tai_ns"]});
    return out;
  };
  EXPECT_EQ(acks(secure, false), acks(plain, false));
  ASSERT_FALSE(acks(plain, true).empty());
  EXPECT_EQ(acks(secure, true).back()[3], acks(plain, true).back()[3]);  // the same table, last asked
  EXPECT_EQ(secure["alarms"], plain["alarms"]);
  // Both runs recorded: the secure recorder (its own identity, granted every topic) holds the encrypted
  // command and control topics decrypted, and as many samples of each tick-locked topic as the plain one.
  // Before time starts the runner may start the recorder again (the repair of a secure start, as for the
  // other processes): its last start's counters and file are the run's.
  auto last_start = [](const fs::path& run_dir) {
    int last = 0;
    for (const auto& e : fs::directory_iterator(run_dir)) {
      const std::string n = e.path().filename().string();
      if (n.rfind("meridian-recorder.", 0) == 0 && n.find(".stats.json") != std::string::npos)
        last = std::max(last, std::stoi(n.substr(std::string("meridian-recorder.").size())));
    }
    return last;
  };
  auto recorded = [&](const fs::path& run_dir) {
    const int n = last_start(run_dir);
    EXPECT_GT(n, 0) << "no recorder statistics in " << run_dir;
    const std::string text = read_text(run_dir / ("meridian-recorder." + std::to_string(n) + ".stats.json"));
    return text.empty() ? json::object() : json::parse(text)["topics"];
  };
  const json rec_plain = recorded(dir / "plain"), rec_secure = recorded(dir / "secure");
  auto count = [](const json& topics, const char* t, const char* what) {
    return topics.contains(t) ? topics.at(t).value(what, std::uint64_t{0}) : std::uint64_t{0};
  };
  for (const char* t : {"meridian/clock", "meridian/hw/drive", "meridian/servo/status",
                        "meridian/pointing/command", "meridian/sim/truth"}) {
    EXPECT_GT(count(rec_secure, t, "received"), 4000u) << t;
    EXPECT_EQ(count(rec_secure, t, "received"), count(rec_plain, t, "received")) << t;
  }
  for (const char* t : {"meridian/servo/mode", "meridian/predict/request", "meridian/sim/command"})
    EXPECT_GT(count(rec_secure, t, "received"), 0u) << t;
  for (const auto& [t, c] : rec_secure.items()) EXPECT_EQ(c.value("missed", std::uint64_t{0}), 0u) << t;
  // The encrypted mode command, read back from the file: the scenario's PROGRAM.
  std::vector<fs::path> files;  // one per start of the recorder, named by their start's UTC
  for (const auto& e : fs::directory_iterator(dir / "secure" / "recording")) files.push_back(e.path());
  ASSERT_EQ(files.size(), static_cast<std::size_t>(last_start(dir / "secure")));
  std::sort(files.begin(), files.end());
  const CmdResult ex = run(kBin + "/meridianctl export " + files.back().string() + " --csv " +
                           (dir / "secure" / "csv").string() + " --topics meridian/servo/mode");
  ASSERT_EQ(ex.rc, 0) << ex.out;
  const Csv modes = read_csv(dir / "secure" / "csv" / "meridian_servo_mode.csv");
  ASSERT_FALSE(modes.rows.empty());
  EXPECT_EQ(modes.rows.back()[modes.col.at("mode")], "MODE_PROGRAM");
  const double ratio = secure["wall_seconds"].get<double>() / plain["wall_seconds"].get<double>();
  std::printf("reference pass in lockstep: %.1f s wall with security, %.1f s without (x%.2f)\n",
              secure["wall_seconds"].get<double>(), plain["wall_seconds"].get<double>(), ratio);
}

TEST(Security, ACertificateRevokedIsRefusedByEveryParticipantThatHoldsTheList) {
  // The observer's key and certificate leak (a copy of the directory taken before the revocation, so its
  // holder's own checks pass); the operator revokes the certificate. A station participant started after
  // the revocation refuses the leaked identity: it reads nothing and is never matched. The station's own
  // operator reads the same writer, and a process given the revoked identity stops with the reason.
  const fs::path dir = out_dir("sec-revoke");
  const fs::path st = secure_station(dir);
  const fs::path sec = dir / "sec", leaked = dir / "leaked";
  fs::remove_all(leaked);
  fs::copy(sec, leaked, fs::copy_options::recursive);
  const CmdResult rv = run(kBin + "/meridianctl --station " + st.string() + " security revoke observer");
  ASSERT_EQ(rv.rc, 0) << rv.out;
  EXPECT_NE(rv.out.find("was revoked on"), std::string::npos) << rv.out;
  const CmdResult status = run(kBin + "/meridianctl --station " + st.string() + " security status");
  EXPECT_NE(status.rc, 0) << status.out;  // an identity is refused
  EXPECT_NE(status.out.find("observer: REFUSED"), std::string::npos) << status.out;
  EXPECT_NE(status.out.find("revocation list"), std::string::npos) << status.out;

  const auto lease = meridian::launch::DomainLease::acquire();
  const unsigned dom = lease.domain();
  // The leaked identity from its copy (no list): its own checks pass, as an attacker's would.
  ms::check_identity(leaked, ms::kObserver);
  auto thief = as(leaked, ms::kObserver, dom);
  auto thief_status = thief->reader<md::topic::ServoStatus>();
  auto servo = as(sec, "meridian-servo", dom);
  auto status_writer = servo->writer<md::topic::ServoStatus>();
  auto op = as(sec, ms::kOperator, dom);
  auto op_status = op->reader<md::topic::ServoStatus>();
  std::size_t thief_heard = 0, op_heard = 0, thief_matched = 0;
  auto op_joined = std::chrono::steady_clock::now();
  int op_joins = 1;
  // Until the operator has read 20 samples (60 s at most), and 3 s more for the thief.
  auto enough = std::chrono::steady_clock::time_point::max();
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  std::uint64_t seq = 0;
  while (std::chrono::steady_clock::now() < std::min(enough, give_up)) {
    msg::ServoStatus s;
    s.antenna("sim40");
    s.seq(++seq);
    status_writer.write(s);
    while (thief_status.take(s)) ++thief_heard;
    while (op_status.take(s)) ++op_heard;
    thief_matched = std::max(thief_matched, static_cast<std::size_t>(thief_status.matched()));
    if (op_heard >= 20 && enough == std::chrono::steady_clock::time_point::max())
      enough = std::chrono::steady_clock::now() + std::chrono::seconds(3);
    // Secure participants started together now and then never complete their endpoint discovery
    // (docs/security.md): the operator joins again after 8 s without a match, twice at most.
    if (op_status.matched() == 0 && op_joins < 3 &&
        std::chrono::steady_clock::now() - op_joined > std::chrono::seconds(8)) {
      op_status = {};
      op.reset();
      op = as(sec, ms::kOperator, dom);
      op_status = op->reader<md::topic::ServoStatus>();
      op_joined = std::chrono::steady_clock::now();
      ++op_joins;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_GE(op_heard, 20u) << "the operator reads the servo's status (joined " << op_joins << " times)";
  EXPECT_EQ(thief_heard, 0u) << "the revoked observer read samples";
  EXPECT_EQ(thief_matched, 0u) << "the revoked observer was matched";
  std::printf("revoked observer: %zu samples heard, %zu matched; operator: %zu samples\n", thief_heard,
              thief_matched, op_heard);
  // A process given the revoked identity is refused before it opens anything, saying why.
  const CmdResult ob = run(kBin + "/meridianctl --station " + st.string() + " --domain " +
                           std::to_string(dom) + " --identity observer status");
  EXPECT_NE(ob.rc, 0) << ob.out;
  EXPECT_NE(ob.out.find("was revoked on"), std::string::npos) << ob.out;
}

TEST(Security, BadCredentialsStopAProcessWithTheReason) {
  const fs::path dir = out_dir("sec-refused");
  const fs::path st = secure_station(dir);
  const fs::path other = dir / "other";
  secure_station(other);
  const ms::Layout l(dir / "sec"), o(other / "sec");
  const auto lease = meridian::launch::DomainLease::acquire();
  const std::string args = " --station " + st.string() + " --domain " + std::to_string(lease.domain());
  // The servo's certificate and key from another station's CA.
  fs::copy_file(o.cert("meridian-servo"), l.cert("meridian-servo"), fs::copy_options::overwrite_existing);
  fs::copy_file(o.key("meridian-servo"), l.key("meridian-servo"), fs::copy_options::overwrite_existing);
  // The gateway's identity expired yesterday.
  const std::time_t now = std::time(nullptr);
  ms::issue_identity(dir / "sec", "meridian-gateway", now - 30 * 86400, now - 86400);
  // The pointing service's permissions given the drive after signing.
  std::string p7 = read_text(l.permissions("meridian-pointing"));
  const std::string from = "<topic>meridian/pointing/command</topic>";
  ASSERT_NE(p7.find(from), std::string::npos);
  p7.replace(p7.find(from), from.size(), "<topic>meridian/hw/drive</topic>");
  std::ofstream(l.permissions("meridian-pointing")) << p7;

  struct Case {
    std::string cmd, says;
  };
  for (const Case& c : {Case{"meridian-servo --clock real", "not issued by this station's identity CA"},
                        Case{"meridian-gateway", "expired"},
                        Case{"meridian-pointing", "signature does not verify against the permissions CA"}}) {
    const CmdResult r = run("timeout 30 " + kBin + "/" + c.cmd + args);
    EXPECT_NE(r.rc, 0) << c.cmd << ": " << r.out;
    EXPECT_NE(r.out.find(c.says), std::string::npos) << c.cmd << ": " << r.out;
    EXPECT_NE(r.out.find("security.dir"), std::string::npos) << c.cmd << ": " << r.out;
    std::printf("%s: %s", c.cmd.c_str(), r.out.substr(r.out.rfind("security.dir")).c_str());
  }
  // Untouched identities still start: the predict service runs until told to stop.
  meridian::launch::Launcher procs;
  meridian::launch::ProcessSpec p;
  p.name = "meridian-predict";
  p.argv = {kBin + "/meridian-predict", "--station", st.string(), "--domain", std::to_string(lease.domain())};
  p.log = dir / "predict.log";
  auto& predict = procs.start(p);
  EXPECT_TRUE(eventually(10, [&] {
    return read_text(p.log).find("domain " + std::to_string(lease.domain())) != std::string::npos;
  })) << read_text(p.log);
  std::this_thread::sleep_for(std::chrono::seconds(2));
  EXPECT_TRUE(predict.alive()) << read_text(p.log);
  // The observer's command line cannot command the servo.
  const CmdResult ob = run(kBin + "/meridianctl --identity observer" + args + " mode STOW --wait 2");
  EXPECT_NE(ob.rc, 0) << ob.out;
}

TEST(Security, ProgramTrackInRealTimeWithSecurityOn) {
  const fs::path dir = out_dir("sec-rt");
  const fs::path st = secure_station(dir);
  std::ofstream(dir / "rt.pbtxt") << "name: \"rt_star_secure\"\nstation: \"" << st.string()
                                  << "\"\nclock: REALTIME\nduration_s: 28\n"
                                     "target { name: \"Kochab\" ra_deg: 222.67636 dec_deg: 74.15550 }\n"
                                     "predict_from_s: 0\npredict_to_s: 100\n"
                                     "timeline { at_s: 0 label: \"preposition\" mode: \"PROGRAM\" }\n"
                                     "timeline { at_s: 22 label: \"track\" }\n";
  // A busy two-core machine has stopped the encoder's secure stream for seconds (a clean-clone CI run:
  // 7.6 s without a sample while every frame was answered at the sim). The servo then brakes, as it must,
  // and its status says so before the run ends: such a run is made again, at most twice; any other run
  // is judged.
  json s;
  for (int attempt = 1;; ++attempt) {
    const fs::path run_dir = dir / ("run" + std::to_string(attempt));
    s = scenario((dir / "rt.pbtxt").string(), run_dir);
    // A brake for a stale encoder before the run's end (at its end the sim stops first, and the servo
    // brakes as it must).
    bool starved = false;
    const Csv status = read_csv(run_dir / "servo_status.csv");
    for (std::size_t r = 0; r < status.rows.size(); ++r)
      starved =
          starved || (status.str(r, "cause") == "CAUSE_ENCODER_STALE_BRAKED" && status.num(r, "t_s") < 27.0);
    if (!starved || attempt == 3) break;
    std::printf(
        "attempt %d: the servo's encoder stream stopped beyond stale_brake_s (the machine or the "
        "transport stalled): run again\n",
        attempt);
  }
  const json* t = segment(s, "track");
  ASSERT_TRUE(t);
  EXPECT_GT((*t)["tracking_samples"].get<int>(), 100);
  EXPECT_LT((*t)["tracking_error_rms_mrad"].get<double>(), 0.1);
  EXPECT_LT((*t)["tracking_error_max_mrad"].get<double>(), 0.5);
  std::printf("real time with security: tracking error %.4f mrad rms, %.4f max over %d samples\n",
              (*t)["tracking_error_rms_mrad"].get<double>(), (*t)["tracking_error_max_mrad"].get<double>(),
              (*t)["tracking_samples"].get<int>());
}

/// The servo, gateway and sim on host "antenna"; meridianctl on "ops" commands MANUAL_POSITION with a value
/// the test knows, while tcpdump captures the switch side of ops's veth. Returns whether the command's
/// value (its 8 bytes, as CDR carries it) is in the capture.
bool value_on_the_wire(bool secure, const fs::path& dir, const Hosts& hosts, unsigned domain) {
  const fs::path st = secure ? secure_station(dir) : [&] {
    std::string text = read_text(kSrc + "/deploy/stations/sim40.pbtxt");
    const std::string key = "profiles: \"";
    text.replace(text.find(key), key.size(), key + kSrc + "/deploy/stations/");
    fs::create_directories(dir);
    std::ofstream(dir / "plain.pbtxt") << text;
    return dir / "plain.pbtxt";
  }();
  const std::string port = std::to_string(meridian::launch::free_tcp_port());
  meridian::launch::Launcher procs;
  const auto start = [&](const std::string& name, std::vector<std::string> cmd) {
    meridian::launch::ProcessSpec spec;
    spec.name = name;
    spec.argv = cmd;
    spec.log = dir / (name + ".log");
    return &procs.start(spec);
  };
  const std::string d = std::to_string(domain);
  start("meridian-sim", hosts.on("antenna", {kBin + "/meridian-sim", "--station", st.string(), "--domain", d,
                                             "--clock", "real", "--port", port}));
  std::this_thread::sleep_for(std::chrono::seconds(1));  // one at a time, as the launcher starts them
  start("meridian-gateway", hosts.on("antenna", {kBin + "/meridian-gateway", "--station", st.string(),
                                                 "--domain", d, "--port", port}));
  std::this_thread::sleep_for(std::chrono::seconds(1));
  start("meridian-servo", hosts.on("antenna", {kBin + "/meridian-servo", "--station", st.string(), "--domain",
                                               d, "--clock", "real"}));
  const fs::path pcap = dir / "ops.pcap";
  auto* dump = start("tcpdump", {"/usr/sbin/ip", "netns", "exec", hosts.tag + "_sw", "tcpdump", "-i", "v1a",
                                 "-U", "-n", "-w", pcap.string(), "udp"});
  std::string ctl;
  for (const auto& w : hosts.on("ops", {kBin + "/meridianctl", "--station", st.string(), "--domain", d}))
    ctl += w + " ";
  // 12.3456789 and 5.4321 degrees: their radians as the command carries them.
  // Accepted or refused, an answer means the command crossed the veth.
  CmdResult r;
  EXPECT_TRUE(eventually(30, [&] {
    r = run(ctl + "mode MANUAL_POSITION 12.3456789 5.4321 --wait 3");
    return r.rc == 0 || r.rc == 4;
  })) << r.out;
  std::this_thread::sleep_for(std::chrono::seconds(1));
  dump->signal(SIGINT);
  EXPECT_TRUE(eventually(10, [&] { return !dump->alive(); }));
  for (auto& p : procs.processes()) p->signal(SIGTERM);
  EXPECT_TRUE(eventually(15, [&] {
    for (auto& p : procs.processes())
      if (p->alive()) return false;
    return true;
  }));
  const std::string bytes = read_text(pcap);
  EXPECT_GT(bytes.size(), 10000u) << "the capture holds the station's traffic";
  const double v = 12.3456789 * meridian::config::kDegToRad;
  char pattern[8];
  std::memcpy(pattern, &v, sizeof pattern);
  const bool found = bytes.find(std::string(pattern, sizeof pattern)) != std::string::npos;
  std::printf("security %s: %zu bytes captured on ops's veth, the command's value %s\n",
              secure ? "on" : "off", bytes.size(), found ? "FOUND" : "not found");
  return found;
}

TEST(SecurityWire, ACaptureBetweenTwoHostsHoldsNoPlaintextOfAnEncryptedTopic) {
  if (!fs::exists("/usr/sbin/tcpdump") && !fs::exists("/usr/bin/tcpdump")) GTEST_SKIP() << "no tcpdump";
  Hosts hosts({"antenna", "ops"});
  if (!hosts.ok) GTEST_SKIP() << "network namespaces: " << hosts.why;
  const auto lease = meridian::launch::DomainLease::acquire();
  const fs::path dir = out_dir("sec-wire");
  EXPECT_TRUE(value_on_the_wire(false, dir / "off", hosts, lease.domain()))
      << "without security the mode command's value is on the wire (the capture works)";
  EXPECT_FALSE(value_on_the_wire(true, dir / "on", hosts, lease.domain()))
      << "with security on, meridian/servo/mode's payload is encrypted";
}

}  // namespace
