// Integration: sim, gateway and servo as real processes over TCP and DDS, driven by the scenario runner
// or by meridianctl, each test on its own DDS domain.
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

namespace fs = std::filesystem;
using nlohmann::json;

#include "dds/participant.hpp"
#include "harness.hpp"

TEST(Station, OneDegreeStepAt20HzAgainstTheNearContinuousLoop) {
  // Figure 3.3a: digital compensation at 20 samples/s against the analog amplifier, here the same
  // compensators at 1 kHz. The 20 Hz step: about 41 % overshoot and 1.5 s to settle in 5 %; the 1 kHz loop
  // about 44 % and 1.5 s. The 1972 report's type II index PPI_2 is 1.0 at its nominal (40 %, 1.5 s).
  const auto d20 = out_dir("step20");
  const auto dct = out_dir("stepct");
  const json s20 = scenario(kSrc + "/deploy/scenarios/step.pbtxt", d20);
  const json sct = scenario(kSrc + "/tests/integration/scenarios/step_continuous.pbtxt", dct);
  const json* a = segment(s20, "step");
  const json* b = segment(sct, "step");
  ASSERT_TRUE(a && b);
  ASSERT_TRUE(a->contains("step") && b->contains("step"));
  for (const json* s : {a, b}) {
    EXPECT_TRUE((*s)["step"]["settled"].get<bool>());
    EXPECT_NEAR((*s)["step"]["size_deg"].get<double>(), 1.0, 0.01);
    EXPECT_GT((*s)["step"]["overshoot_pct"].get<double>(), 15.0);
    EXPECT_LT((*s)["step"]["overshoot_pct"].get<double>(), 60.0);
    EXPECT_LT((*s)["step"]["settling_s"].get<double>(), 3.0);
    EXPECT_LT((*s)["step"]["ppi"].get<double>(), 1.5);
  }
  EXPECT_NEAR((*a)["step"]["overshoot_pct"].get<double>(), (*b)["step"]["overshoot_pct"].get<double>(), 15.0);
  EXPECT_NEAR((*a)["step"]["settling_s"].get<double>(), (*b)["step"]["settling_s"].get<double>(), 1.0);
  EXPECT_EQ(s20["scenario"], "step");
  EXPECT_NEAR(s20["sim_seconds"].get<double>(), 14.0, 0.1);
  EXPECT_GT(s20["wall_seconds"].get<double>(), 0.0);
  EXPECT_NEAR(sct["servo_rate_hz"].get<double>(), 1000.0, 1e-9);
}

TEST(Station, AScenarioRunsTheAntennaItNamesOfAStationOfSeveral) {
  // The 2.11 step on antenna west of the pair station (deploy/stations/pair.pbtxt): west's view of the
  // station file, its processes alone, each given --antenna west, the summary keyed by it.
  const auto dir = out_dir("scenario_antenna");
  const std::vector<std::pair<std::string, std::string>> pair = {
      {"deploy/stations/sim40.pbtxt", "deploy/stations/pair.pbtxt"}};
  const fs::path west = variant("step.pbtxt", "antenna: \"west\"\n", dir / "west", pair);
  const json s = scenario(west.string(), dir / "run");
  EXPECT_EQ(s.value("station", ""), "pair");
  EXPECT_EQ(s.value("antenna", ""), "west");
  const json* step = segment(s, "step");
  ASSERT_TRUE(step && step->contains("step")) << s.dump();
  EXPECT_TRUE((*step)["step"]["settled"].get<bool>());
  EXPECT_NE(read_text(dir / "run" / "meridian-servo.log").find("meridian-servo: west domain"),
            std::string::npos)
      << log_tail(dir / "run" / "meridian-servo.log");
  // Naming no antenna, or one the station does not have, is refused before anything starts.
  for (const auto& [extra, want] : {std::pair<std::string, std::string>{
                                        "", "antenna: missing: the station has the antennas 'east', 'west'"},
                                    {"antenna: \"north\"\n", "antenna: 'north' is not an antenna of"}}) {
    const fs::path sc = variant("step.pbtxt", extra, dir / ("refused" + std::to_string(extra.size())), pair);
    const CmdResult r =
        run(kBin + "/meridian-scenario " + sc.string() + " --out " + (dir / "refused").string());
    EXPECT_NE(r.rc, 0);
    EXPECT_NE(r.out.find(want), std::string::npos) << r.out;
  }
}

TEST(Station, RampSteadyStateErrorGoesToZero) {
  // Type II: at 1 deg/s the servo error (command minus encoder) decays to zero; the last 4 s average
  // below 0.01 mrad on each axis.
  const auto dir = out_dir("ramp");
  const json s = scenario(kSrc + "/tests/integration/scenarios/ramp.pbtxt", dir);
  ASSERT_TRUE(segment(s, "ramp"));
  const auto rows = csv(dir / "servo_status.csv");
  ASSERT_GT(rows.size(), 400u);
  double mean1 = 0, mean2 = 0, early = 0;
  int n = 0;
  for (const auto& r : rows) {
    const double t = std::stod(r[1]);
    if (t > 2.5 && t < 3.5) early = std::max(early, std::abs(std::stod(r[5])));
    if (t >= 19.5 && t < 23.5) {
      mean1 += std::stod(r[5]);
      mean2 += std::stod(r[9]);
      ++n;
    }
  }
  ASSERT_GT(n, 50);
  EXPECT_LT(std::abs(mean1 / n), 0.01e-3);
  EXPECT_LT(std::abs(mean2 / n), 0.01e-3);
  EXPECT_GT(early, 10 * std::abs(mean1 / n));  // it did have an error to lose
}

TEST(Station, LockstepRunsRepeatExactly) {
  // The same scenario twice: every servo tick and every sim truth sample identical, tick by tick. (Servo
  // status is telemetry, best effort: a sample the recorder missed is skipped, not compared.)
  const auto d1 = out_dir("det1"), d2 = out_dir("det2");
  scenario(kSrc + "/deploy/scenarios/step.pbtxt", d1);
  scenario(kSrc + "/deploy/scenarios/step.pbtxt", d2);
  // 14 s at 20 Hz: 281 ticks, nearly all recorded in both runs.
  for (const char* file : {"servo_status.csv", "truth.csv"}) expect_same_ticks(d1, d2, file, 275);
}

TEST(Station, KilledGatewayBrakesWithin200MsAndRestartResumes) {
  const auto dir = out_dir("kill");
  const json s = scenario(kSrc + "/tests/integration/scenarios/gateway_kill.pbtxt", dir);
  const auto truth = csv(dir / "truth.csv");
  ASSERT_GT(truth.size(), 100u);
  // Columns: tick,t_s,angle1,rate1,brake1,angle2,rate2,brake2,watchdog,link_up
  double link_lost = -1, tripped = -1, braked = -1, moving_at_kill = 0;
  for (const auto& r : truth) {
    const double t = std::stod(r[1]);
    if (link_lost < 0 && t > 2.9 && r[9] == "0") {
      link_lost = t;
      moving_at_kill = std::abs(std::stod(r[3]));
    }
    if (link_lost >= 0 && tripped < 0 && r[8] == "1") tripped = t;
    if (link_lost >= 0 && braked < 0 && std::stod(r[4]) > 0.9) braked = t;
  }
  ASSERT_GT(link_lost, 0) << "the sim never saw the link drop";
  EXPECT_GT(moving_at_kill, 1.0 * kDeg);  // the kill came mid-slew
  ASSERT_GT(tripped, 0);
  EXPECT_LE(tripped - link_lost, 0.2 + 0.05 + 1e-9);  // watchdog at 200 ms, seen on the next tick
  EXPECT_LE(braked - link_lost, 0.4);                 // brake applied (time constant 30 ms)
  // It stops, stays stopped without a gateway, and after the restart the re-commanded slew arrives.
  // (The structure rings on its lightly damped 5 Hz mode after the stop, so "stopped" is judged on the
  // angle, which must not drift, and on the rate's decay.)
  double resumed_angle1 = 0, resumed_angle2 = 0, held_lo = 1e9, held_hi = -1e9, rate_late = 0;
  bool relinked = false;
  for (const auto& r : truth) {
    const double t = std::stod(r[1]);
    if (t > link_lost + 2.0 && t < 6.0) {
      held_lo = std::min(held_lo, std::stod(r[2]));
      held_hi = std::max(held_hi, std::stod(r[2]));
    }
    if (t > 5.5 && t < 6.0) rate_late = std::max(rate_late, std::abs(std::stod(r[3])));
    if (t > 6.0 && r[9] == "1") relinked = true;
    resumed_angle1 = std::stod(r[2]);
    resumed_angle2 = std::stod(r[5]);
  }
  EXPECT_LT(held_hi - held_lo,
            0.02 * kDeg);  // ringing only: a free axis at the kill speed would cover degrees
  EXPECT_LT(rate_late, 0.1 * moving_at_kill);
  EXPECT_TRUE(relinked);
  EXPECT_NEAR(resumed_angle1, 30 * kDeg, 0.02 * kDeg);
  EXPECT_NEAR(resumed_angle2, -20 * kDeg, 0.02 * kDeg);
  // The servo said why it stopped.
  const auto status = csv(dir / "servo_status.csv");
  bool standby_after_kill = false;
  for (const auto& r : status) {
    if (std::stod(r[1]) > 4.0 && std::stod(r[1]) < 6.0 && r[2] == "STANDBY") standby_after_kill = true;
  }
  EXPECT_TRUE(standby_after_kill);
  ASSERT_TRUE(segment(s, "resume"));
}

TEST(Station, KilledServoLetsTheHardwareWatchdogBrake) {
  // The servo is killed at exactly 3.0 s of sim time (the runner holds the sim there): the last drive
  // answered the tick before; the hardware watchdog trips once 200 ms of sim time have passed without a
  // valid drive, and the brakes hold the axis. All measured in sim time, so a loaded machine cannot move
  // it; time keeps running (at the real rate) once the servo's liveliness has lapsed.
  const auto dir = out_dir("servokill");
  const json s = scenario(kSrc + "/tests/integration/scenarios/servo_kill.pbtxt", dir);
  const Csv truth = read_csv(dir / "truth.csv");
  ASSERT_GT(truth.rows.size(), 100u);
  double tripped = -1, braked = -1, rate_at_kill = 0, age_at_trip = -1;
  for (std::size_t r = 0; r < truth.rows.size(); ++r) {
    const double t = truth.num(r, "t_s");
    if (t <= 3.0) rate_at_kill = std::abs(truth.num(r, "rate1_rad_s"));
    if (t > 3.0 && tripped < 0 && truth.str(r, "watchdog") == "1") {
      tripped = t;
      age_at_trip = truth.num(r, "drive_age_s");
    }
    if (t > 3.0 && braked < 0 && truth.num(r, "brake1") > 0.9) braked = t;
  }
  EXPECT_GT(rate_at_kill, 1.0 * kDeg);
  ASSERT_GT(tripped, 0);
  // The last drive answered tick 2.95 s; the watchdog trips at the first frame 200 ms or more after it.
  EXPECT_GE(age_at_trip, 0.2 - 1e-9);
  EXPECT_LE(age_at_trip, 0.2 + 0.05 + 1e-9);
  EXPECT_LE(tripped - 2.95, 0.2 + 0.05 + 1e-9);
  EXPECT_LE(braked - tripped, 0.2);
  EXPECT_NEAR(s["sim_seconds"].get<double>(), 8.0, 0.1);
  EXPECT_TRUE(s["lockstep_exact"].get<bool>());  // the lost peer is the one the scenario killed
}

TEST(Station, StepPassesInRealTime) {
  const auto dir = out_dir("rt");
  const json s = scenario(kSrc + "/tests/integration/scenarios/step_realtime.pbtxt", dir);
  const json* st = segment(s, "step");
  ASSERT_TRUE(st && st->contains("step"));
  EXPECT_EQ(s["clock"], "realtime");
  EXPECT_TRUE((*st)["step"]["settled"].get<bool>());
  EXPECT_GT((*st)["step"]["overshoot_pct"].get<double>(), 10.0);
  EXPECT_LT((*st)["step"]["overshoot_pct"].get<double>(), 60.0);
  EXPECT_LT((*st)["step"]["settling_s"].get<double>(), 3.0);
  EXPECT_NEAR(s["sim_seconds"].get<double>(), 10.0, 0.2);
  EXPECT_GT(s["wall_seconds"].get<double>(), 10.0);  // real time is real
}

TEST(Station, MeridianctlStatusModeAndEcho) {
  LocalStation station("ctl");
  const std::string port = std::to_string(meridian::launch::free_tcp_port());
  station.start("meridian-sim", {"--clock", "real", "--port", port, "--initial-deg", "0", "0"});
  station.start("meridian-gateway", {"--port", port});
  station.start("meridian-servo", {"--clock", "real"});
  const std::string ctl = station.ctl();

  CmdResult st;
  for (int i = 0; i < 10; ++i) {
    st = run(ctl + "status --json --wait 1.5");
    if (st.rc == 0 && st.out.find("meridian-gateway") != std::string::npos &&
        st.out.find("meridian-servo") != std::string::npos &&
        st.out.find("meridian-sim") != std::string::npos && st.out.find("\"servo\"") != std::string::npos)
      break;
  }
  ASSERT_EQ(st.rc, 0) << st.out;
  const json status = json::parse(st.out);
  std::map<std::string, std::string> states;
  for (const auto& s : status["services"]) states[s["service"]] = s["state"];
  EXPECT_EQ(states["meridian-sim"], "SERVICE_ENABLED");
  EXPECT_EQ(states["meridian-gateway"], "SERVICE_ENABLED");
  EXPECT_EQ(states["meridian-servo"], "SERVICE_STANDBY");
  EXPECT_EQ(status["servo"]["mode"], "MODE_STANDBY");

  const CmdResult ok = run(ctl + "mode MANUAL_POSITION 1.5 -2");
  EXPECT_EQ(ok.rc, 0) << ok.out;
  EXPECT_NE(ok.out.find("DONE"), std::string::npos) << ok.out;
  const CmdResult bad = run(ctl + "mode MANUAL_POSITION 99 0");
  EXPECT_EQ(bad.rc, 4) << bad.out;
  EXPECT_NE(bad.out.find("REJECTED: value[0] = 1.72788 rad is outside [-1.48353, 1.48353] rad: position "
                         "outside the software limits"),
            std::string::npos)
      << bad.out;

  std::this_thread::sleep_for(std::chrono::seconds(3));
  const CmdResult echo = run(ctl + "echo meridian/servo/status --count 3 --json --timeout 10");
  EXPECT_EQ(echo.rc, 0) << echo.out;
  std::stringstream lines(echo.out);
  std::string line;
  int n = 0;
  double angle = 0;
  while (std::getline(lines, line)) {
    if (line.empty() || line[0] != '{') continue;
    const json j = json::parse(line);
    EXPECT_EQ(j["mode"], "MODE_MANUAL_POSITION");
    ASSERT_TRUE(j["axis"][0]["angle_rad"].is_number()) << line;
    angle = j["axis"][0]["angle_rad"].get<double>();
    ++n;
  }
  EXPECT_EQ(n, 3);
  EXPECT_NEAR(angle, 1.5 * kDeg, 0.01 * kDeg);
  const CmdResult health = run(ctl + "echo meridian/hw/health --count 1 --timeout 10");
  EXPECT_EQ(health.rc, 0) << health.out;
  EXPECT_NE(health.out.find("name=p1_1"), std::string::npos) << health.out;
  const CmdResult mains = run(ctl + "burst ac_mains --rate 12000 --count 300 --json");
  ASSERT_EQ(mains.rc, 0) << mains.out;
  const json b = json::parse(mains.out.substr(mains.out.find('{')));
  EXPECT_EQ(b["samples"].size(), 300u);
  ASSERT_TRUE(b["v_rms"].is_number() && b["frequency_hz"].is_number()) << mains.out;
  EXPECT_NEAR(b["v_rms"].get<double>(), 120.0, 0.5);
  EXPECT_NEAR(b["frequency_hz"].get<double>(), 60.0,
              0.31);  // N = 199, 200 or 201 samples: the method's 0.5 %
  const CmdResult nochan = run(ctl + "burst nonsense");
  EXPECT_EQ(nochan.rc, 4) << nochan.out;
  EXPECT_NE(nochan.out.find("unknown channel"), std::string::npos) << nochan.out;
  const CmdResult unknown = run(ctl + "echo meridian/nope --count 1");
  EXPECT_EQ(unknown.rc, 2);
  EXPECT_NE(unknown.out.find("unknown topic"), std::string::npos);
}

TEST(Station, BadStationFileIsRefusedBeforeAnythingStarts) {
  const fs::path dir = out_dir("bad");
  fs::create_directories(dir);
  std::ifstream in(kSrc + "/deploy/stations/sim40.pbtxt");
  std::stringstream text;
  text << in.rdbuf();
  std::string s = text.str();
  s.replace(s.find("rate_hz: 20"), 11, "rate_hz: -20");
  // The profiles path made absolute, so the file is refused for its rate alone (and nothing is written
  // outside the test's folder).
  const std::string rel = "profiles: \"../profiles/meridian.xml\"";
  s.replace(s.find(rel), rel.size(), "profiles: \"" + kSrc + "/deploy/profiles/meridian.xml\"");
  std::ofstream(dir / "bad.pbtxt") << s;
  for (const char* exe : {"meridian-servo", "meridian-sim", "meridian-gateway", "meridian-predict",
                          "meridian-pointing", "meridian-autotrack", "meridian-augment"}) {
    const CmdResult r = run(kBin + "/" + exe + " --station " + (dir / "bad.pbtxt").string());
    EXPECT_EQ(r.rc, 1) << exe << ": " << r.out;
    EXPECT_NE(r.out.find("bad.pbtxt:"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("servo.rate_hz: is -20, must be >= 1 and <= 2000"), std::string::npos) << r.out;
  }
  // A domain Fast DDS cannot map is refused on the command line, naming the option.
  const CmdResult far =
      run(kBin + "/meridian-servo --station " + kSrc + "/deploy/stations/sim40.pbtxt --domain 300");
  EXPECT_NE(far.rc, 0);
  EXPECT_NE(far.out.find("--domain"), std::string::npos) << far.out;
  EXPECT_NE(far.out.find("300"), std::string::npos) << far.out;
  EXPECT_EQ(far.rc, 2) << far.out;
}

TEST(Station, EveryBinaryExitsTwoOnABadCommandLineNamingTheOptionAndZeroOnHelp) {
  // Exit 2 is a usage error for a script, a supervisor and systemd's RestartPreventExitStatus, never
  // CLI11's own 104-109; --help is 0.
  const std::vector<std::string> binaries = {
      "meridian-sim",      "meridian-gateway",   "meridian-servo",     "meridian-predict",
      "meridian-pointing", "meridian-autotrack", "meridian-augment",   "meridian-monitor",
      "meridian-recorder", "meridian-web",       "meridian-launcher",  "meridian-discovery",
      "meridian-scenario", "meridian-faults",    "meridian-soak",      "meridianctl",
      "dds_pingpong",      "sgp4_batch",         "participant_startup"};
  for (const auto& exe : binaries) {
    // CLI11 names a missing required option before an unknown one.
    const CmdResult unknown = run(kBin + "/" + exe + " --no-such-option");
    EXPECT_EQ(unknown.rc, 2) << exe << ": " << unknown.out;
    EXPECT_TRUE(unknown.out.find("--no-such-option") != std::string::npos ||
                unknown.out.find("is required") != std::string::npos)
        << exe << ": " << unknown.out;
    EXPECT_EQ(run(kBin + "/" + exe + " --help").rc, 0) << exe;
    if (exe.find("meridian-") != 0 || exe == "meridian-scenario" || exe == "meridian-soak") continue;
    // Every other meridian-* needs only the station file.
    const CmdResult extra =
        run(kBin + "/" + exe + " --station " + kSrc + "/deploy/stations/sim40.pbtxt --no-such-option");
    EXPECT_EQ(extra.rc, 2) << exe << ": " << extra.out;
    EXPECT_NE(extra.out.find("--no-such-option"), std::string::npos) << exe << ": " << extra.out;
  }
  const std::vector<std::pair<std::string, std::string>> bad_values = {
      {"meridian-servo --rate-hz abc", "--rate-hz"},
      {"meridian-servo --rate-hz 0", "--rate-hz"},
      {"meridian-faults --mode FOO", "--mode"},
      {"meridianctl predict --star 1,2 --from x --to y --step abc", "--step"}};
  for (const auto& [command, option] : bad_values) {
    const CmdResult r = run(kBin + "/" + command);
    EXPECT_EQ(r.rc, 2) << command << ": " << r.out;
    EXPECT_NE(r.out.find(option), std::string::npos) << command << ": " << r.out;
  }
  const CmdResult nosub = run(kBin + "/meridianctl");
  EXPECT_EQ(nosub.rc, 2) << nosub.out;
}

TEST(Station, AnAntennasSamplesStayWithinItsPartition) {
  // Each antenna's processes meet in the antenna's DDS partition, so another antenna's readers never match
  // its writers (no sample, no reliability traffic between them: docs/performance.md, "Scale"); a
  // station-wide tool ("*") matches every antenna both ways. An outside reader with default QoS is the
  // public API test's.
  const auto lease = meridian::launch::DomainLease::acquire();
  const std::string prof = kSrc + "/deploy/profiles/meridian.xml";
  namespace topic = meridian::dds::topic;
  meridian::dds::Participant a(prof, lease.domain(), "a", "", "", {}, nullptr, "dss-a");
  meridian::dds::Participant b(prof, lease.domain(), "b", "", "", {}, nullptr, "dss-b");
  meridian::dds::Participant tool(prof, lease.domain(), "tool");
  auto wa = a.writer<topic::ServoStatus>();
  auto wb = b.writer<topic::ServoStatus>();
  auto rb = b.reader<topic::ServoStatus>();
  auto rt = tool.reader<topic::ServoStatus>();
  auto wt = tool.writer<topic::LoopStats>();
  auto ra_stats = a.reader<topic::LoopStats>();
  auto rb_stats = b.reader<topic::LoopStats>();
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  const auto all_matched = [&] {
    return rt.matched() >= 2 && rb.matched() >= 1 && wt.matched() >= 2 && wa.matched() >= 1;
  };
  while (!all_matched() && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_TRUE(all_matched()) << "tool reader " << rt.matched() << ", b's reader " << rb.matched()
                             << ", tool writer " << wt.matched() << ", a's writer " << wa.matched();
  // Every endpoint has been announced to every participant by now; a second more for any late match.
  std::this_thread::sleep_for(std::chrono::seconds(1));
  EXPECT_EQ(wa.matched(), 1u) << "a's writer matched b's reader";
  EXPECT_EQ(rb.matched(), 1u) << "b's reader matched a's writer";
  EXPECT_EQ(wb.matched(), 2u);
  EXPECT_EQ(rt.matched(), 2u);
  EXPECT_EQ(wt.matched(), 2u);
  meridian::msg::ServoStatus s;
  s.antenna("dss-a");
  for (int i = 0; i < 20; ++i) {
    s.seq(static_cast<std::uint64_t>(i + 1));
    wa.write(s);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  meridian::msg::ServoStatus got;
  int heard = 0;
  const auto by = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (heard == 0 && std::chrono::steady_clock::now() < by) {
    while (rt.take(got)) heard += got.antenna() == "dss-a";
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_GT(heard, 0) << "the station-wide reader heard nothing of antenna a";
  int leaked = 0;
  while (rb.take(got)) ++leaked;
  EXPECT_EQ(leaked, 0) << "b's reader received a's samples";
}

TEST(Station, SimCommandsOtherThanStopDoNotStopTheSim) {
  // Before: every sim command but START stopped the sim. Now a hold in the past, a resume when not held, an
  // action the sim does not know and a start with a time 0 in lockstep are each refused with the reason,
  // and the sim goes on; STOP stops it.
  LocalStation station("simcmd");
  const std::string port = std::to_string(meridian::launch::free_tcp_port());
  auto& sim = station.start("meridian-sim", {"--clock", "sim", "--port", port, "--wait-start"});
  meridian::dds::Participant p(kSrc + "/deploy/profiles/meridian.xml", station.lease.domain(), "test");
  auto cmd = p.writer<meridian::dds::topic::SimCommand>();
  auto acks = p.reader<meridian::dds::topic::SimAck>();
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while ((cmd.matched() == 0 || acks.matched() == 0) && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_GT(cmd.matched(), 0u);
  std::uint64_t seq = 0;
  // Written again (the same seq) when no answer comes within 3 s: the command class is volatile, and a
  // sample written before the sim's reader has matched this writer is not delivered (a clean-clone CI run
  // on a busy machine lost the first one so).
  auto send = [&](meridian::msg::SimAction action, std::int64_t at = 0) {
    meridian::msg::SimCommand c;
    c.antenna("sim40");
    c.seq(++seq);
    c.action(action);
    c.at_tai_ns(at);
    meridian::msg::CommandAck a;
    for (int attempt = 0; attempt < 4; ++attempt) {
      cmd.write(c);
      const auto by = std::chrono::steady_clock::now() + std::chrono::seconds(3);
      while (std::chrono::steady_clock::now() < by) {
        if (!acks.wait(std::chrono::milliseconds(100))) continue;
        while (acks.take(a))
          if (a.command_seq() == seq) return a;
      }
    }
    ADD_FAILURE() << "no ack for action " << static_cast<int>(action) << " in 12 s";
    return a;
  };
  auto a = send(meridian::msg::SIM_HOLD, 1);  // 1970: long past
  EXPECT_EQ(a.status(), meridian::msg::ACK_REJECTED);
  EXPECT_NE(a.reason().find("in the past"), std::string::npos) << a.reason();
  a = send(meridian::msg::SIM_RESUME);
  EXPECT_EQ(a.status(), meridian::msg::ACK_REJECTED);
  EXPECT_EQ(a.reason(), "not held");
  a = send(static_cast<meridian::msg::SimAction>(77));
  EXPECT_EQ(a.status(), meridian::msg::ACK_REJECTED);
  EXPECT_EQ(a.reason(), "unknown sim action 77");
  // A start that would move a lockstep run's time 0 (only real time takes one from the runner).
  a = send(meridian::msg::SIM_START, 1'800'000'000'000'000'000LL);
  EXPECT_EQ(a.status(), meridian::msg::ACK_REJECTED);
  EXPECT_NE(a.reason().find("lockstep: scenario time 0 is --start-utc"), std::string::npos) << a.reason();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_TRUE(sim.alive());
  a = send(meridian::msg::SIM_STOP);
  EXPECT_EQ(a.status(), meridian::msg::ACK_DONE);
  for (int i = 0; i < 300 && sim.alive(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_FALSE(sim.alive());
  ASSERT_TRUE(sim.exit());
  EXPECT_EQ(sim.exit()->code, 0);
}

TEST(Meridianctl, DesignReproducesTheNrlCase2) {
  // The command-line contract: the keys other tools rely on, and the 1956 report's Case 2 with its own
  // (solar) rate. No DDS involved.
  const CmdResult r =
      run(kBin + "/meridianctl design --lat 39 --dec 29 --error-deg 0.25 --omega-rad-s 7.272e-5 --json");
  ASSERT_EQ(r.rc, 0) << r.out;
  const json j = json::parse(r.out);
  EXPECT_NEAR(j["max_az_rate_rad_s"].get<double>(), 3.663e-4, 0.001e-4);
  EXPECT_NEAR(j["rise_hour_angle_deg"].get<double>(), 116 + 40 / 60.0, 1 / 60.0);
  EXPECT_NEAR(j["max_el_deg"].get<double>(), 80.0, 1e-9);
  EXPECT_NEAR(j["max_el_rate_deg_min"].get<double>(), 0.1943, 0.0005);
  EXPECT_NEAR(j["bandwidth_rad_s"].get<double>(), 0.084, 0.0005);
  EXPECT_GT(j["max_az_accel_deg_s2"].get<double>(), 4.28e-6);
  EXPECT_GT(j["max_el_accel_deg_min2"].get<double>(), 0.0);
  const CmdResult table = run(kBin + "/meridianctl design --lat 39 --dec 29 --error-deg 0.25");
  EXPECT_EQ(table.rc, 0);
  EXPECT_NE(table.out.find("eq. 30"), std::string::npos) << table.out;
  EXPECT_EQ(run(kBin + "/meridianctl design --lat 99 --dec 29 --error-deg 0.25").rc, 2);
}

TEST(Meridianctl, PredictCsvContractAndPasses) {
  const fs::path dir = out_dir("predict");
  fs::create_directories(dir);
  std::ofstream(dir / "iss.tle")
      << "ISS (ZARYA)\n1 25544U 98067A   08264.51782528 -.00002182  00000-0 -11606-4 0  2927\n"
         "2 25544  51.6416 247.4627 0006703 130.5360 325.0288 15.72125391563537\n";
  const std::string base =
      kBin + "/meridianctl predict --site 39,-76.8,50 --tle " + (dir / "iss.tle").string();
  const CmdResult rows = run(base + " --from 2008-09-21T00:23:00Z --to 2008-09-21T00:24:00Z --step 10");
  ASSERT_EQ(rows.rc, 0) << rows.out;
  std::stringstream ss(rows.out);
  std::string header, line;
  std::getline(ss, header);
  EXPECT_EQ(header, "utc,az_deg,el_deg,x_deg,y_deg,range_km,range_rate_km_s");
  int n = 0;
  while (std::getline(ss, line)) {
    if (n == 0) {
      EXPECT_EQ(line.substr(0, 24), "2008-09-21T00:23:00.000Z");
    }
    EXPECT_EQ(std::count(line.begin(), line.end(), ','), 6) << line;
    ++n;
  }
  EXPECT_EQ(n, 7);
  const CmdResult passes = run(base + " --from 2008-09-20T12:00:00Z --to 2008-09-21T12:00:00Z --passes");
  ASSERT_EQ(passes.rc, 0) << passes.out;
  EXPECT_EQ(passes.out.substr(0, passes.out.find('\n')), "aos_utc,tca_utc,los_utc,max_el_deg");
  EXPECT_GE(std::count(passes.out.begin(), passes.out.end(), '\n'), 5);
  std::ofstream(dir / "bad.tle") << "1 25544U 98067A   08264.51782528 -.00002182  00000-0 -11606-4 0  2928\n"
                                    "2 25544  51.6416 247.4627 0006703 130.5360 325.0288 15.72125391563537\n";
  const CmdResult bad =
      run(kBin + "/meridianctl predict --site 39,-76.8,50 --tle " + (dir / "bad.tle").string() +
          " --from 2008-09-21T00:23:00Z --to 2008-09-21T00:24:00Z");
  EXPECT_EQ(bad.rc, 1);
  EXPECT_NE(bad.out.find("bad.tle:1:69: checksum"), std::string::npos) << bad.out;
}

TEST(Meridianctl, PredictSunAndStar) {
  // The Sun at the December solstice culminates near 90 - 39 - 23.4 = 27.6 deg at 39 N; a star's rows
  // have empty range columns.
  const std::string base = kBin + "/meridianctl predict --site 39,-76.8,50 ";
  const CmdResult sun = run(base + "--sun --from 2026-12-21T00:00:00Z --to 2026-12-22T00:00:00Z --passes");
  ASSERT_EQ(sun.rc, 0) << sun.out;
  const auto row = sun.out.substr(sun.out.find('\n') + 1);
  const double max_el = std::stod(row.substr(row.rfind(',') + 1));
  EXPECT_NEAR(max_el, 90 - 39 - 23.44, 0.1) << sun.out;
  const CmdResult star =
      run(base + "--star 83.633,22.0145 --from 2026-12-13T04:00:00Z --to 2026-12-13T04:00:00Z");
  ASSERT_EQ(star.rc, 0) << star.out;
  EXPECT_NE(star.out.find("2026-12-13T04:00:00.000Z,"), std::string::npos);
  EXPECT_EQ(star.out.substr(star.out.size() - 3), ",,\n") << star.out;
  EXPECT_EQ(run(base + "--star 400,0 --from 2026-12-13T04:00:00Z --to 2026-12-13T04:00:00Z").rc, 2);
}

TEST(Meridianctl, PredictAnXyMessageJudgedAgainstTheStationsBeam) {
  // An X/Y acquisition message's rows are its interpolated angles with empty range columns; with the
  // station's file (its receiver's beam) a message too coarse for the beam is warned of on stderr, and
  // with --site (no receiver) it is not judged.
  const fs::path dir = out_dir("xyctl");
  fs::create_directories(dir);
  {
    std::ofstream f(dir / "bent.xy");
    f << "satellite BENT\nspacing_min 1\n";
    for (int k = 0; k < 10; ++k)
      f << "2026-12-13T04:0" << k << ":00Z " << 70 * std::tanh((k - 4.5) / 1.0) << " 20\n";
  }
  const std::string span = " --xy " + (dir / "bent.xy").string() +
                           " --from 2026-12-13T04:00:00Z --to 2026-12-13T04:09:00Z --step 60";
  const CmdResult judged =
      run(kBin + "/meridianctl --station " + kSrc + "/deploy/stations/sim40.pbtxt predict" + span);
  ASSERT_EQ(judged.rc, 0) << judged.out;
  EXPECT_NE(judged.out.find("meridianctl predict: warning: " + (dir / "bent.xy").string() +
                            ": 1 min spacing, the angle interpolation errs by about"),
            std::string::npos)
      << judged.out;
  EXPECT_NE(judged.out.find("2026-12-13T04:09:00.000Z,"), std::string::npos) << judged.out;
  const CmdResult plain = run(kBin + "/meridianctl predict --site 39,-76.8,50" + span);
  ASSERT_EQ(plain.rc, 0) << plain.out;
  EXPECT_EQ(plain.out.find("warning"), std::string::npos) << plain.out;
  std::stringstream ss(plain.out);
  std::string line;
  std::getline(ss, line);
  int n = 0;
  while (std::getline(ss, line)) {
    ++n;
    EXPECT_EQ(line.substr(line.size() - 2), ",,") << line;  // no range
  }
  EXPECT_EQ(n, 10);
  // Both a file and an ENV file: one target only.
  EXPECT_NE(run(kBin + "/meridianctl predict --site 39,-76.8,50 --env x.env" + span).rc, 0);
}

TEST(Predict, TargetRequestTableForLateJoinersAndRefusals) {
  // meridian-predict as a real process: a target's table arrives whole on the state class, a subscriber
  // that joins afterwards still gets it, a new target replaces it, a bad request is refused in its ack
  // with the reason and leaves the active table as it was. The station runs in real time: its tables
  // lie ahead of now (a table wholly in the past is refused).
  LocalStation local("predictsvc");
  const fs::path& dir = local.dir;
  std::ofstream(dir / "iss.tle")
      << "ISS (ZARYA)\n1 25544U 98067A   08264.51782528 -.00002182  00000-0 -11606-4 0  2927\n"
         "2 25544  51.6416 247.4627 0006703 130.5360 325.0288 15.72125391563537\n";
  std::ofstream(dir / "bad.tle") << "1 25544U 98067A   08264.51782528 -.00002182  00000-0 -11606-4 0  2928\n"
                                    "2 25544  51.6416 247.4627 0006703 130.5360 325.0288 15.72125391563537\n";
  const std::string& station = local.station;
  local.start("meridian-predict");
  const std::string ctl = local.ctl();
  const CmdResult past = run(ctl + "target --tle " + (dir / "iss.tle").string() +
                             " --from 2008-09-21T00:23:00Z --to 2008-09-21T00:34:00Z");
  EXPECT_EQ(past.rc, 4) << past.out;
  EXPECT_NE(past.out.find("wholly before now"), std::string::npos) << past.out;
  const std::time_t t0 = std::time(nullptr) + 60;
  const std::string from = utc_of(t0), mid = utc_of(t0 + 300), to = utc_of(t0 + 660);
  const CmdResult ok = run(ctl + "target --star 279.2347,38.7837 --from " + from + " --to " + to);
  EXPECT_EQ(ok.rc, 0) << ok.out;
  EXPECT_NE(ok.out.find("DONE: table of 661 rows"), std::string::npos) << ok.out;
  // A late joiner: started after the table was written.
  auto table = [&] {
    const CmdResult t = run(ctl + "echo meridian/predict/table --count 1 --json --timeout 10");
    EXPECT_EQ(t.rc, 0) << t.out;
    return json::parse(t.out.substr(t.out.find('{')));
  };
  json j = table();
  const std::string star = j["target"];
  EXPECT_FALSE(star.empty());
  ASSERT_EQ(j["rows"].size(), 661u);
  // Each row agrees with meridianctl predict for the same site (the station's) and time.
  const CmdResult one = run(kBin + "/meridianctl --station " + station +
                            " predict --star 279.2347,38.7837 --from " + mid + " --to " + mid);
  const std::string row = one.out.substr(one.out.find('\n') + 1);
  const double el_cli = std::stod(row.substr(row.find(',', row.find(',') + 1) + 1));
  EXPECT_NEAR(j["rows"][300]["el_rad"].get<double>() * 180 / M_PI, el_cli, 1e-5);
  const CmdResult bad =
      run(ctl + "target --tle " + (dir / "bad.tle").string() + " --from " + from + " --to " + to);
  EXPECT_EQ(bad.rc, 4) << bad.out;
  EXPECT_NE(bad.out.find("REJECTED: request:1:69: checksum"), std::string::npos) << bad.out;
  EXPECT_EQ(table()["target"], star);  // untouched
  const CmdResult sun = run(ctl + "target --sun --from " + from + " --to " + utc_of(t0 + 600));
  EXPECT_EQ(sun.rc, 0) << sun.out;
  j = table();
  EXPECT_EQ(j["target"], "Sun");
  EXPECT_EQ(j["rows"].size(), 601u);
  // An X/Y acquisition message (angles only), ten points a minute apart: flown by its own angles, no
  // range. A smooth one is accepted as it is; one that bends faster than its spacing can follow is accepted
  // with a warning in the DONE ack that names the file and the beam (40 ft at S-band: 0.739 deg).
  auto xy_message = [&](const std::string& name, double bend) {
    std::ofstream f(dir / name);
    f << "satellite XY-TEST\nspacing_min 1\nutc x_deg y_deg\n";
    for (int k = 0; k < 10; ++k)
      f << utc_of(t0 + 60 * k) << " " << (bend > 0 ? 70 * std::tanh((k - 4.5) / bend) : -40.0 + 8 * k) << " "
        << 20 + 0.5 * k << "\n";
    return (dir / name).string();
  };
  const CmdResult smooth = run(ctl + "target --xy " + xy_message("smooth.xy", 0) + " --from " + from);
  EXPECT_EQ(smooth.rc, 0) << smooth.out;
  EXPECT_NE(smooth.out.find("DONE: table of 541 rows for XY-TEST"), std::string::npos) << smooth.out;
  EXPECT_EQ(smooth.out.find("warning"), std::string::npos) << smooth.out;
  j = table();
  EXPECT_EQ(j["target"], "XY-TEST");
  ASSERT_EQ(j["rows"].size(), 541u);
  EXPECT_NEAR(j["rows"][120]["x_rad"].get<double>() * 180 / M_PI, -24.0, 1e-9);
  EXPECT_NEAR(j["rows"][120]["y_rad"].get<double>() * 180 / M_PI, 21.0, 1e-9);
  EXPECT_EQ(j["rows"][120]["range_km"].get<double>(), 0.0);
  const CmdResult bent = run(ctl + "target --xy " + xy_message("bent.xy", 1.0) + " --from " + from);
  EXPECT_EQ(bent.rc, 0) << bent.out;
  EXPECT_NE(bent.out.find("warning: request: 1 min spacing, the angle interpolation errs by about"),
            std::string::npos)
      << bent.out;
  EXPECT_NE(bent.out.find("more than a tenth of the 0.739 deg beam"), std::string::npos) << bent.out;
}

TEST(Meridianctl, PassesRespectTheElevationMask) {
  // With a 10 deg mask each pass starts and ends at 10 deg and the low passes (max < 10 deg) disappear.
  const fs::path dir = out_dir("mask");
  fs::create_directories(dir);
  std::ofstream(dir / "iss.tle") << "1 25544U 98067A   08264.51782528 -.00002182  00000-0 -11606-4 0  2927\n"
                                    "2 25544  51.6416 247.4627 0006703 130.5360 325.0288 15.72125391563537\n";
  const std::string base = kBin + "/meridianctl predict --site 39,-76.8,50 --tle " +
                           (dir / "iss.tle").string() +
                           " --from 2008-09-20T12:00:00Z --to 2008-09-21T12:00:00Z --passes";
  auto rows = [](const std::string& out) {
    std::vector<std::vector<std::string>> r;
    std::stringstream ss(out);
    std::string line;
    std::getline(ss, line);
    while (std::getline(ss, line)) {
      std::vector<std::string> f;
      std::stringstream ls(line);
      for (std::string c; std::getline(ls, c, ',');) f.push_back(c);
      r.push_back(f);
    }
    return r;
  };
  const auto all = rows(run(base).out), high = rows(run(base + " --mask-deg 10").out);
  int above = 0;
  for (const auto& p : all) above += std::stod(p[3]) >= 10.0;
  EXPECT_EQ(static_cast<int>(high.size()), above);
  EXPECT_LT(high.size(), all.size());
  // Each masked pass lies inside its unmasked one.
  for (const auto& h : high) {
    bool inside = false;
    for (const auto& p : all) inside = inside || (p[0] < h[0] && h[2] < p[2]);
    EXPECT_TRUE(inside) << h[0];
  }
}

TEST(Meridianctl, EstimatePrintsTheModelTermsAndAddsItsTimeBiasToTheOneInUse) {
  // meridianctl estimate against a pointing service and an estimate published here (as meridian-augment
  // would, on the state class): the misalignment is printed as pointing-model terms; --apply-time-bias
  // sends the bias in use plus the estimate (5 ms + 12.3 ms), and a second apply adds to that; an estimate
  // of no samples sends nothing.
  LocalStation station("estimatectl");
  station.start("meridian-pointing");
  const std::string ctl = station.ctl();
  const CmdResult first = run(ctl + "pointing time-bias 0.005");
  ASSERT_EQ(first.rc, 0) << first.out;
  meridian::dds::Participant p(kSrc + "/deploy/profiles/meridian.xml", station.lease.domain(), "test");
  auto writer = p.writer<meridian::dds::topic::AugmentEstimate>();
  meridian::msg::PredictErrorEstimate e;
  e.antenna("sim40");
  e.seq(1);
  e.target("REF-160.9");
  e.in_use(true);
  e.updating(true);
  e.time_bias_s(0.0123);
  e.time_bias_sigma_s(0.0011);
  e.misalignment_rad({-1.2e-3, 0.05e-3});
  e.misalignment_sigma_rad({0.06e-3, 0.05e-3});
  e.samples(4000);
  ASSERT_TRUE(writer.write(e));
  const CmdResult shown = run(ctl + "estimate --json --wait 20");
  ASSERT_EQ(shown.rc, 0) << shown.out;
  const json j = json::parse(shown.out.substr(shown.out.find('{')));
  EXPECT_EQ(j["target"], "REF-160.9");
  EXPECT_NEAR(j["pointing_model_terms"]["ca_arcsec"].get<double>(), -1.2e-3 * 180 / M_PI * 3600, 1e-6);
  EXPECT_NEAR(j["pointing_model_terms"]["ie_arcsec"].get<double>(), -0.05e-3 * 180 / M_PI * 3600, 1e-6);
  const CmdResult text = run(ctl + "estimate --wait 20");
  ASSERT_EQ(text.rc, 0) << text.out;
  EXPECT_NE(text.out.find("+12.300 ms  +- 1.100 ms"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("add to pointing.model: ca_arcsec -247.5, ie_arcsec -10.3"), std::string::npos)
      << text.out;
  auto bias_in_use = [&](double want) {
    // The pointing state is written on every change: wait for the one that carries `want`.
    double got = NAN;
    for (int i = 0; i < 20; ++i) {
      const CmdResult st = run(ctl + "echo meridian/pointing/state --count 1 --json --timeout 10");
      if (st.rc == 0) got = json::parse(st.out.substr(st.out.find('{')))["time_bias_s"];
      if (std::abs(got - want) < 1e-9) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return got;
  };
  const CmdResult applied = run(ctl + "estimate --apply-time-bias --wait 20");
  ASSERT_EQ(applied.rc, 0) << applied.out;
  EXPECT_NE(applied.out.find("+5.000 ms in use +12.300 ms estimated = +17.300 ms"), std::string::npos)
      << applied.out;
  EXPECT_NEAR(bias_in_use(0.0173), 0.0173, 1e-9);
  // A new estimate, then apply: the meridianctl run's answer.
  auto apply = [&](std::uint64_t seq, double tau, std::uint64_t samples) {
    e.seq(seq);
    e.time_bias_s(tau);
    e.samples(samples);
    EXPECT_TRUE(writer.write(e));
    return run(ctl + "estimate --apply-time-bias --wait 20");
  };
  // What the new demand leaves, applied again: added, not put in place of the first.
  const CmdResult again = apply(2, 0.0004, 4000);
  ASSERT_EQ(again.rc, 0) << again.out;
  EXPECT_NEAR(bias_in_use(0.0177), 0.0177, 1e-9);
  // Nothing estimated yet: nothing sent, the bias stays.
  const CmdResult none = apply(3, 0.0004, 0);
  EXPECT_EQ(none.rc, 1) << none.out;
  EXPECT_NE(none.out.find("no time bias estimated yet; nothing sent"), std::string::npos) << none.out;
  EXPECT_NEAR(bias_in_use(0.0177), 0.0177, 1e-9);
}
