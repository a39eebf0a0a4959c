// The station treated as a hostile user and a failing machine would treat it: a hardware peer that lies
// or misbehaves, an encoder that freezes or goes non-finite, a second gateway and a second servo for one
// antenna. Real processes over real DDS; the hardware is the test's own peer or meridian-sim.
#include "harness.hpp"

#include <signal.h>

#include "fake_hardware.hpp"

using meridian::testing::FakeHardware;

namespace {

/// The newest servo status as JSON (empty when none within the timeout).
json servo_status(const LocalStation& st) {
  const CmdResult r = run(st.ctl() + "echo meridian/servo/status --count 1 --json --timeout 5");
  const auto at = r.out.find('{');
  return at == std::string::npos ? json::object() : json::parse(r.out.substr(at, r.out.find('\n', at) - at));
}

/// Every alarm sample on meridian/alarm within a second or two (the state class replays them).
std::vector<json> alarms(const LocalStation& st) {
  const CmdResult r = run(st.ctl() + "echo meridian/alarm --count 20 --json --timeout 2");
  std::vector<json> out;
  std::stringstream lines(r.out);
  std::string line;
  while (std::getline(lines, line))
    if (!line.empty() && line[0] == '{') out.push_back(json::parse(line));
  return out;
}

bool alarm_active(const std::vector<json>& all, const std::string& code) {
  bool active = false;
  for (const auto& a : all)
    if (a["code"] == code) active = a["active"].get<bool>();
  return active;
}

}  // namespace

TEST(Safety, TheHardwareHandshakeIsCheckedAndARefusingPeerIsBackedOffFrom) {
  // Five hostile peers at once, each with its own gateway: no Hello (a frame first), a silent peer, a
  // foreign protocol version, an absurd frame period, garbage bytes.
  struct Case {
    std::string name;
    FakeHardware::Behaviour b;
    std::string reason;
  };
  std::vector<Case> cases;
  {
    FakeHardware::Behaviour b;
    b.send_hello = false;
    cases.push_back({"frame_first", b, "sent a message before its Hello"});
  }
  {
    FakeHardware::Behaviour b;
    b.send_hello = false;
    b.frames = false;
    cases.push_back({"silent", b, "no Hello from the hardware within hello_timeout_s"});
  }
  {
    FakeHardware::Behaviour b;
    b.hello = FakeHardware::hello("sim40", 0.05, 99);
    cases.push_back({"version", b, "protocol version 99"});
  }
  {
    FakeHardware::Behaviour b;
    b.hello = FakeHardware::hello("sim40", 1e7);
    cases.push_back({"period", b, "implausible frame period"});
  }
  {
    FakeHardware::Behaviour b;
    b.garbage = std::string("\xff\xff\xff\xff\xff\xff\xff\xff\xff\xff garbage", 19);
    cases.push_back({"garbage", b, "malformed message from hardware"});
  }
  // Each gateway on a station (domain) of its own: on one, they would be two gateways of one antenna.
  std::vector<std::unique_ptr<LocalStation>> stations;
  std::vector<std::unique_ptr<FakeHardware>> peers;
  for (const auto& c : cases) {
    const auto port = meridian::launch::free_tcp_port();
    peers.push_back(std::make_unique<FakeHardware>(
        port, c.b, [](std::uint64_t, meridian::hw::Frame&, const FakeHardware::Drive&) {}));
    stations.push_back(std::make_unique<LocalStation>("handshake-" + c.name));
    stations.back()->start("meridian-gateway", {"--port", std::to_string(port)});
  }
  const auto t0 = std::chrono::steady_clock::now();
  std::this_thread::sleep_for(std::chrono::seconds(8));
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (auto& st : stations) st->procs.stop_all();
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const std::string log = read_text(stations[i]->dir / "meridian-gateway.log");
    EXPECT_NE(log.find(cases[i].reason), std::string::npos) << cases[i].name << ":\n" << log;
    EXPECT_EQ(log.find("link up"), std::string::npos) << cases[i].name << ":\n" << log;
    // Back-off from 0.1 s doubling to 2 s: about eight tries in eight seconds (the silent peer holds each
    // try for its 2 s Hello timeout), never the seventeen a second of a gateway that retries at once.
    EXPECT_GE(peers[i]->connections(), 1) << cases[i].name;
    EXPECT_LE(peers[i]->connections(), 3 + static_cast<int>(seconds / 2.0) + 3) << cases[i].name;
    // A repeated cause is logged once, then counted.
    EXPECT_LE(count_of(log, cases[i].reason), 3u) << cases[i].name << ":\n" << log;
  }
}

TEST(Safety, ANonFiniteAxisBrakesBothAxesAndTheyStayBraked) {
  LocalStation station("nan-axis");
  const auto port = meridian::launch::free_tcp_port();
  std::atomic<std::uint64_t> nan_from{UINT64_MAX};
  FakeHardware::Behaviour b;
  b.hello = FakeHardware::hello("sim40");
  FakeHardware hw(port, b, [&](std::uint64_t k, meridian::hw::Frame& f, const FakeHardware::Drive&) {
    f.mutable_axis(0)->set_encoder_rad(0.1);
    f.mutable_axis(1)->set_encoder_rad(k >= nan_from.load() ? NAN : 0.2);
  });
  station.start("meridian-gateway", {"--port", std::to_string(port)});
  station.start("meridian-servo", {"--clock", "real"});
  CmdResult ok;
  ASSERT_TRUE(eventually(15, [&] {
    ok = run(station.ctl() + "mode MANUAL_POSITION 5.7296 11.4592");
    return ok.rc == 0;
  })) << ok.out;
  std::this_thread::sleep_for(std::chrono::seconds(1));
  const auto drives_before = hw.drives();
  ASSERT_FALSE(drives_before.empty());
  EXPECT_TRUE(drives_before.back().brake_release[0] && drives_before.back().brake_release[1]);
  const std::uint64_t from = drives_before.back().tick + 1;
  nan_from = from;
  std::this_thread::sleep_for(std::chrono::seconds(4));  // seconds, not ticks
  const auto drives = hw.drives();
  // Braked within stale_brake_s (10 ticks) plus the link's latency, and never released again.
  int released_late = 0, after = 0;
  for (const auto& d : drives) {
    if (d.tick < from + 14) continue;
    ++after;
    if (d.brake_release[0] || d.brake_release[1] || d.valve_ma[0] != 0.0 || d.valve_ma[1] != 0.0)
      ++released_late;
  }
  EXPECT_GT(after, 40);
  EXPECT_EQ(released_late, 0);
  const json s = servo_status(station);
  EXPECT_EQ(s["mode"], "MODE_STANDBY") << s.dump();
  EXPECT_EQ(s["cause"], "CAUSE_ENCODER_INVALID_BRAKED") << s.dump();
  CmdResult st;  // a status of 2 s on a busy machine may not yet have heard the servo
  EXPECT_TRUE(eventually(10, [&] {
    st = run(station.ctl() + "status --json --wait 2");
    return st.out.find("SERVICE_DEGRADED") != std::string::npos;
  })) << st.out;
  EXPECT_NE(st.out.find("axis 2: encoder or tach not finite"), std::string::npos) << st.out;
  // The braking says why, with the encoder's measured age.
  EXPECT_TRUE(alarm_active(alarms(station), "servo.input_brake"));
}

TEST(Safety, AFrozenEncoderUnderDriveIsAFaultThatOnlyAResetLeaves) {
  LocalStation station("frozen");
  const auto port = meridian::launch::free_tcp_port();
  FakeHardware::Behaviour b;
  b.hello = FakeHardware::hello("sim40");
  // Axis 1's tach answers the valve current as a hydraulic drive would (K_h 0.0149 rad/s/mA, 100 V per
  // rad/s) while its encoder never moves.
  FakeHardware hw(port, b, [&](std::uint64_t, meridian::hw::Frame& f, const FakeHardware::Drive& last) {
    f.mutable_axis(0)->set_encoder_rad(0.1);
    f.mutable_axis(0)->set_tach_v(last.valve_ma[0] * 0.0149 * 100.0);
    f.mutable_axis(1)->set_encoder_rad(0.2);
  });
  station.start("meridian-gateway", {"--port", std::to_string(port)});
  station.start("meridian-servo", {"--clock", "real"});
  CmdResult go;
  ASSERT_TRUE(eventually(15, [&] {
    go = run(station.ctl() + "mode MANUAL_POSITION 30 11.4592");
    return go.rc == 0;
  })) << go.out;
  json s;
  ASSERT_TRUE(eventually(5, [&] {
    s = servo_status(station);
    return s.value("mode", "") == "MODE_FAULT";
  })) << s.dump();
  EXPECT_TRUE(s["cause"] == "CAUSE_ENCODER_FAULT" || s["cause"] == "CAUSE_DRIVE_STALL") << s.dump();
  EXPECT_NE(s["reason"].get<std::string>().find("axis 1"), std::string::npos) << s.dump();
  EXPECT_EQ(s["fault_axis"], 1);
  std::this_thread::sleep_for(std::chrono::seconds(2));
  const auto drives = hw.drives();
  ASSERT_GT(drives.size(), 20u);
  for (std::size_t i = drives.size() - 20; i < drives.size(); ++i) {
    EXPECT_FALSE(drives[i].brake_release[0] || drives[i].brake_release[1]);
    EXPECT_EQ(drives[i].valve_ma[0], 0.0);
  }
  EXPECT_TRUE(alarm_active(alarms(station), "servo.fault"));
  // In FAULT every mode command is refused; a reset (the encoder is consistent again, braked and still)
  // leaves it for a braked STANDBY.
  const CmdResult refused = run(station.ctl() + "mode MANUAL_POSITION 6 11");
  EXPECT_EQ(refused.rc, 4) << refused.out;
  EXPECT_NE(refused.out.find("in FAULT: reset it first"), std::string::npos) << refused.out;
  const CmdResult reset = run(station.ctl() + "reset");
  EXPECT_EQ(reset.rc, 0) << reset.out;
  EXPECT_NE(reset.out.find("DONE"), std::string::npos) << reset.out;
  s = servo_status(station);
  EXPECT_EQ(s["mode"], "MODE_STANDBY") << s.dump();
  const CmdResult again = run(station.ctl() + "reset");
  EXPECT_EQ(again.rc, 4) << again.out;
  EXPECT_NE(again.out.find("not in FAULT"), std::string::npos) << again.out;
  // A mode command needs exactly its values.
  const CmdResult one = run(station.ctl() + "mode MANUAL_POSITION 5");
  EXPECT_EQ(one.rc, 2) << one.out;
  EXPECT_NE(one.out.find("needs 2 values (one per axis), got 1"), std::string::npos) << one.out;
  const CmdResult three = run(station.ctl() + "mode MANUAL_POSITION 5 5 5");
  EXPECT_EQ(three.rc, 2) << three.out;
}

TEST(Safety, OneGatewayAndOneServoPerAntenna) {
  LocalStation station("duplicates");
  const std::string port = std::to_string(meridian::launch::free_tcp_port());
  station.start("meridian-sim", {"--clock", "real", "--port", port, "--initial-deg", "6", "6"});
  auto& first = station.start("meridian-gateway", {"--port", port});
  station.start("meridian-servo", {"--clock", "real"});
  CmdResult ok;
  ASSERT_TRUE(eventually(15, [&] {
    ok = run(station.ctl() + "mode MANUAL_POSITION 6 6");
    return ok.rc == 0;
  })) << ok.out;
  // A second gateway and a second servo for the same antenna and port.
  meridian::launch::ProcessSpec g2;
  g2.name = "gateway-2";
  g2.argv = {
      kBin + "/meridian-gateway", "--station", station.station, "--domain", station.domain(), "--port", port};
  g2.log = station.dir / "gateway-2.log";
  station.procs.start(g2);
  meridian::launch::ProcessSpec s2;
  s2.name = "servo-2";
  s2.argv = {kBin + "/meridian-servo", "--station", station.station, "--domain",
             station.domain(),         "--clock",   "real"};
  s2.log = station.dir / "servo-2.log";
  station.procs.start(s2);
  ASSERT_TRUE(eventually(10, [&] { return read_text(g2.log).find("stands by") != std::string::npos; }))
      << read_text(g2.log);
  ASSERT_TRUE(eventually(10, [&] { return read_text(s2.log).find("stands by") != std::string::npos; }))
      << read_text(s2.log);
  std::this_thread::sleep_for(std::chrono::seconds(2));
  // The antenna is still driven where it was told, brakes off; one answer to a command.
  json s = servo_status(station);
  EXPECT_EQ(s["mode"], "MODE_MANUAL_POSITION") << s.dump();
  EXPECT_FALSE(s["axis"][0]["brake_engaged"].get<bool>()) << s.dump();
  EXPECT_NEAR(s["axis"][0]["angle_rad"].get<double>(), 6 * kDeg, 0.05 * kDeg) << s.dump();
  // A reader that joins now hears only the servo that drives: the standing-by one's last status, kept
  // for late readers before it stood by, is never sent again (it said STANDBY, start-up).
  const CmdResult ten = run(station.ctl() + "echo meridian/servo/status --count 10 --json --timeout 5");
  std::stringstream lines(ten.out);
  int samples = 0;
  for (std::string line; std::getline(lines, line);) {
    if (line.empty() || line[0] != '{') continue;
    ++samples;
    EXPECT_EQ(json::parse(line)["mode"], "MODE_MANUAL_POSITION") << line;
  }
  EXPECT_EQ(samples, 10) << ten.out;
  const CmdResult move = run(station.ctl() + "mode MANUAL_POSITION 7 6");
  EXPECT_EQ(move.rc, 0) << move.out;
  EXPECT_EQ(count_of(move.out, "DONE"), 1u) << move.out;
  EXPECT_TRUE(alarm_active(alarms(station), "gateway.duplicate"));
  EXPECT_TRUE(alarm_active(alarms(station), "servo.duplicate"));
  // A second servo that starts before discovery has shown it the first may write a few drives before it
  // stands by (on a slow machine); the gateway refuses every one of them. Fewer than 100 (5 s of drives).
  const std::string gw1 = read_text(station.dir / "meridian-gateway.log");
  EXPECT_LE(count_of(gw1, "second writer refused"), 1u) << gw1;
  EXPECT_EQ(read_text(g2.log).find("link up"), std::string::npos);
  // The first gateway dies: the one standing by takes over once its lease is gone, and serves.
  first.signal(SIGKILL);
  EXPECT_TRUE(eventually(20, [&] { return read_text(g2.log).find("taking over") != std::string::npos; }))
      << read_text(g2.log);
  CmdResult back;
  EXPECT_TRUE(eventually(15, [&] {
    back = run(station.ctl() + "mode MANUAL_POSITION 6 6");
    return back.rc == 0;
  })) << back.out;
}

TEST(Safety, TablesInThePastAreRefusedAndRestartsResumeTheTarget) {
  LocalStation station("resume");
  auto& predict = station.start("meridian-predict");
  auto& pointing = station.start("meridian-pointing", {"--clock", "real"});
  // The 2008 elements over a 2008 span, asked now: refused by the predict service, nothing planned.
  const fs::path tle = station.dir / "iss_2008.tle";
  std::ofstream(tle) << "ISS (ZARYA)\n1 25544U 98067A   08264.51782528 -.00002182  00000-0 -11606-4 0  2927\n"
                        "2 25544  51.6416 247.4627 0006703 130.5360 325.0288 15.72125391563537\n";
  const CmdResult old = run(station.ctl() + "target --tle " + tle.string() +
                            " --from 2008-09-21T00:00:00Z --to 2008-09-21T00:10:00Z");
  EXPECT_EQ(old.rc, 4) << old.out;
  EXPECT_NE(old.out.find("wholly before now"), std::string::npos) << old.out;
  // A fixed position for the next 20 minutes is planned and flown.
  const CmdResult ok =
      run(station.ctl() + "target --fixed-xy 10,20 --from " + utc_in(-5) + " --to " + utc_in(1200));
  ASSERT_EQ(ok.rc, 0) << ok.out;
  const fs::path plog = station.dir / "meridian-pointing.log";
  ASSERT_TRUE(eventually(10, [&] { return read_text(plog).find("planned") != std::string::npos; }))
      << read_text(plog);
  // The predict service dies and comes back: it resumes the request the pointing service keeps, and the
  // plan in flight stays.
  predict.signal(SIGKILL);
  predict.stop();
  predict.start();
  ASSERT_TRUE(eventually(15, [&] { return read_text(plog).find("plan kept") != std::string::npos; }))
      << read_text(plog);
  EXPECT_NE(read_text(station.dir / "meridian-predict.log").find("resuming the target"), std::string::npos);
  // Then the pointing service: it gets the table from the restarted predict service and plans again.
  pointing.signal(SIGKILL);
  pointing.stop();
  fs::remove(plog);
  pointing.start();
  EXPECT_TRUE(eventually(15, [&] { return read_text(plog).find("planned") != std::string::npos; }))
      << read_text(plog);
}

TEST(Safety, EveryValueIsCheckedWhereItEnters) {
  const std::string st = kSrc + "/deploy/stations/sim40.pbtxt";
  // Command lines: each option within the range of the station field it overrides.
  struct Cli {
    std::string cmd, option;
  };
  for (const Cli& c : {Cli{"meridian-servo --station " + st + " --rate-hz 10000", "--rate-hz"},
                       Cli{"meridian-servo --station " + st + " --domain -5", "--domain"},
                       Cli{"meridian-gateway --station " + st + " --port 99999", "--port"},
                       Cli{"meridian-gateway --station " + st + " --port 0", "--port"},
                       Cli{"meridian-sim --station " + st + " --port 65536", "--port"},
                       Cli{"meridian-sim --station " + st + " --duration inf", "--duration"},
                       Cli{"meridianctl --station " + st + " --domain 999 status", "--domain"}}) {
    const CmdResult r = run(kBin + "/" + c.cmd);
    EXPECT_NE(r.rc, 0) << c.cmd << ": " << r.out;
    EXPECT_NE(r.out.find(c.option), std::string::npos) << c.cmd << ": " << r.out;
  }
  const CmdResult init = run(kBin + "/meridian-sim --station " + st + " --initial-deg 120 0 --clock real");
  EXPECT_EQ(init.rc, 1) << init.out;
  EXPECT_NE(init.out.find("outside its software limits"), std::string::npos) << init.out;
  // Scenario values, refused at load with file:line:col.
  const fs::path dir = out_dir("values");
  struct Bad {
    std::string name, replace, with, expect;  // `replace` in the shipped file becomes `with` ("": appended)
  };
  for (const Bad& b :
       {Bad{"initial", "initial { axis_deg: 10 axis_deg: 20 }", "initial { axis_deg: 120 axis_deg: -200 }",
            "initial.axis_deg[0]: must lie within"},
        Bad{"one_initial", "initial { axis_deg: 10 axis_deg: 20 }", "initial { axis_deg: 10 }",
            "initial.axis_deg"},
        Bad{"loss", "", "truth { signal_loss { from_s: 9 to_s: 3 } }",
            "truth.signal_loss[0]: needs 0 <= from_s < to_s"},
        Bad{"values", "", "timeline { at_s: 1 mode: \"MANUAL_POSITION\" value_deg: 5 }",
            "takes one value per axis (two), got 1"},
        Bad{"kill", "", "timeline { at_s: 1 kill: \"meridian-nope\" }", "unknown process 'meridian-nope'"},
        Bad{"rate", "", "servo_rate_hz: -5", "servo_rate_hz"},
        Bad{"inf", "duration_s: 14", "duration_s: inf", "duration_s"}}) {
    fs::path p = variant("step.pbtxt", b.replace.empty() ? b.with + "\n" : "", dir / b.name);
    if (!b.replace.empty()) {
      std::string text = read_text(p);
      ASSERT_NE(text.find(b.replace), std::string::npos) << b.name;
      text.replace(text.find(b.replace), b.replace.size(), b.with);
      std::ofstream(p) << text;
    }
    const CmdResult r =
        run(kBin + "/meridian-scenario " + p.string() + " --out " + (dir / b.name / "out").string());
    EXPECT_EQ(r.rc, 1) << b.name << ": " << r.out;
    EXPECT_NE(r.out.find(b.expect), std::string::npos) << b.name << ": " << r.out;
    EXPECT_NE(r.out.find("step.pbtxt:"), std::string::npos) << b.name << ": " << r.out;
  }
  // meridianctl's own inputs.
  const std::string ctl = kBin + "/meridianctl --station " + st + " ";
  const CmdResult nan_site = run(ctl +
                                 "predict --site nan,0,0 --star 10,20 --from 2026-01-01T00:00:00Z "
                                 "--to 2026-01-01T00:01:00Z --step 10");
  EXPECT_EQ(nan_site.rc, 2) << nan_site.out;
  EXPECT_NE(nan_site.out.find("--site wants LAT_DEG,LON_DEG,HEIGHT_M"), std::string::npos) << nan_site.out;
  EXPECT_EQ(nan_site.out.find("utc,az_deg"), std::string::npos) << nan_site.out;  // no rows, only the refusal
  for (const std::string& d : {std::string("--dec 90"), std::string("--dec 30 --omega-rad-s -1"),
                               std::string("--dec 30 --error-deg 1e308")}) {
    const std::string args = d.find("--error-deg") == std::string::npos ? d + " --error-deg 0.25" : d;
    const CmdResult r = run(ctl + "design --lat 39 " + args);
    EXPECT_EQ(r.rc, 2) << args << ": " << r.out;
  }
  // A year of passes: the search chooses its own step (no --step needed for --passes).
  const fs::path tle = kSrc + "/deploy/scenarios/data/meridian_leo.tle";
  const CmdResult year = run(ctl + "predict --tle " + tle.string() +
                             " --from 2026-01-01T00:00:00Z --to 2026-12-31T00:00:00Z --passes --step 1");
  EXPECT_EQ(year.rc, 0) << year.out.substr(0, 400);
  EXPECT_GT(std::count(year.out.begin(), year.out.end(), '\n'), 300);
}
