// The monitor over real processes: alarms raised from the hardware's health, their safety action carried
// out by the servo, acknowledged, muted, expiring, cleared; a monitor killed and restarted loses nothing;
// a killed service is an alarm, its restart clears it.
#include <gtest/gtest.h>
#include <signal.h>

#include <atomic>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "config/station.hpp"
#include "dds/catalogue.hpp"
#include "dds/participant.hpp"
#include "fake_hardware.hpp"
#include "harness.hpp"
#include "time/clock.hpp"
#include "time/tai.hpp"

namespace {

using meridian::testing::FakeHardware;
using namespace meridian::testing;
using json = nlohmann::json;

/// The monitor's records by code (meridianctl alarms --all --json). A tool that found no monitor in its
/// second (exit 3: discovery on a busy machine, or the monitor restarting) asks again, up to 15 s; its
/// records are only ever read from a run that heard the monitor.
std::map<std::string, json> records(const LocalStation& st) {
  CmdResult r;
  eventually(15, [&] {
    r = run(st.ctl() + "alarms --all --json --wait 1");
    return r.rc != 3;
  });
  std::map<std::string, json> out;
  std::istringstream lines(r.out);
  for (std::string line; std::getline(lines, line);) {
    const json j = json::parse(line, nullptr, false);  // a log line beside the records is not JSON
    if (!j.is_array()) continue;
    for (const auto& a : j) out[a["code"]] = a;
    break;
  }
  return out;
}

std::string phase(const std::map<std::string, json>& rec, const std::string& code) {
  const auto it = rec.find(code);
  return it == rec.end() ? "absent" : it->second["phase"].get<std::string>();
}

json history(const LocalStation& st, const fs::path& db) {
  const CmdResult r = run(st.ctl() + "alarms --history --json --database " + db.string());
  const auto at = r.out.find('[');
  return at == std::string::npos ? json::array() : json::parse(r.out.substr(at, r.out.find('\n', at) - at));
}

std::size_t count_kind(const json& h, const std::string& code, const std::string& kind) {
  std::size_t n = 0;
  for (const auto& e : h) n += e["code"] == code && e["kind"] == kind;
  return n;
}

TEST(Monitor, AnAlarmIsRaisedActedOnAcknowledgedMutedExpiredAndClearedAndARestartLosesNothing) {
  LocalStation station("monitor_alarms");
  const auto port = meridian::launch::free_tcp_port();
  std::atomic<double> oil{30.0};
  FakeHardware::Behaviour b;
  b.hello = FakeHardware::hello("sim40");
  FakeHardware hw(port, b, [&](std::uint64_t, meridian::hw::Frame& f, const FakeHardware::Drive&) {
    f.mutable_axis(0)->set_encoder_rad(0.1);
    f.mutable_axis(1)->set_encoder_rad(0.2);
    for (int i = 0; i < 2; ++i) f.mutable_axis(i)->set_p1_pa(13.8e6);  // the pump's supply pressure
    auto add = [&](const char* name, const char* unit, double v) {
      auto* c = f.mutable_health()->add_channels();
      c->set_name(name);
      c->set_unit(unit);
      c->set_value(v);
    };
    add("oil_temp", "degC", oil.load());
  });
  const fs::path db = station.dir / "alarms.sqlite";
  station.start("meridian-gateway", {"--port", std::to_string(port)});
  station.start("meridian-servo", {"--clock", "real"});
  auto* monitor = &station.start("meridian-monitor", {"--clock", "real", "--database", db.string()});
  CmdResult go;
  ASSERT_TRUE(eventually(15, [&] {
    go = run(station.ctl() + "mode MANUAL_POSITION 5.729578 11.459156");
    return go.rc == 0;
  })) << go.out;
  CmdResult none = run(station.ctl() + "alarms");
  EXPECT_EQ(none.rc, 0) << none.out;
  EXPECT_NE(none.out.find("no alarm raised or latched"), std::string::npos) << none.out;

  // The oil overheats: oil.hot (CRITICAL) asks the servo for a braked STANDBY; oil.warm (WARNING) too.
  oil = 72.0;
  std::map<std::string, json> rec;
  ASSERT_TRUE(eventually(20, [&] {
    rec = records(station);
    return phase(rec, "oil.hot") == "ALARM_ACTIVE" && phase(rec, "oil.warm") == "ALARM_ACTIVE" &&
           rec["oil.hot"]["action_result"].get<std::string>().find("ACK_DONE") != std::string::npos;
  })) << json(rec).dump(1);
  EXPECT_EQ(rec["oil.hot"]["severity"], "SEVERITY_CRITICAL");
  EXPECT_EQ(rec["oil.hot"]["component"], "hydraulic_cooling");
  EXPECT_EQ(rec["oil.hot"]["action"], "ACTION_STANDBY");
  EXPECT_NE(rec["oil.hot"]["text"].get<std::string>().find("oil_temp 72 degC above its maximum 60 degC"),
            std::string::npos)
      << rec["oil.hot"].dump();
  const CmdResult active = run(station.ctl() + "alarms");
  EXPECT_EQ(active.rc, 1) << active.out;  // an alarm is active
  EXPECT_NE(active.out.find("oil.hot"), std::string::npos) << active.out;
  const CmdResult mode = run(station.ctl() + "echo meridian/servo/status --count 1 --json --timeout 5");
  EXPECT_NE(mode.out.find("\"MODE_STANDBY\""), std::string::npos) << mode.out;

  // Acknowledged: still active. Muted with a user, a reason and an end.
  const CmdResult no_user = run(station.ctl() + "ack oil.hot");
  EXPECT_NE(no_user.rc, 0);
  EXPECT_NE(no_user.out.find("--user is required"), std::string::npos) << no_user.out;
  const CmdResult ack = run(station.ctl() + "ack oil.hot --user ana");
  EXPECT_EQ(ack.rc, 0) << ack.out;
  const CmdResult again = run(station.ctl() + "ack oil.hot --user bo");
  EXPECT_EQ(again.rc, 4) << again.out;
  EXPECT_NE(again.out.find("acknowledged already by ana"), std::string::npos) << again.out;
  const CmdResult mute =
      run(station.ctl() + "mute oil.warm --for 600 --user bo --why 'cooler being serviced'");
  EXPECT_EQ(mute.rc, 0) << mute.out;
  rec = records(station);
  EXPECT_EQ(phase(rec, "oil.hot"), "ALARM_ACKED");
  EXPECT_TRUE(rec["oil.hot"]["active"].get<bool>());
  EXPECT_EQ(rec["oil.hot"]["acknowledged_by"], "ana");
  EXPECT_EQ(rec["oil.warm"]["muted_by"], "bo");
  EXPECT_EQ(rec["oil.warm"]["mute_why"], "cooler being serviced");
  const std::size_t rows_before = history(station, db).size();

  // The monitor is killed and restarted: every record, acknowledgement, mute and history row is there.
  monitor->signal(SIGKILL);
  monitor->stop();
  monitor->start();
  std::map<std::string, json> after;
  ASSERT_TRUE(eventually(15, [&] {
    after = records(station);
    return after.count("oil.hot") && after.count("oil.warm");
  }));
  EXPECT_EQ(phase(after, "oil.hot"), "ALARM_ACKED") << json(after).dump(1);
  EXPECT_EQ(after["oil.hot"]["acknowledged_by"], "ana");
  EXPECT_EQ(after["oil.hot"]["raised_tai_ns"], rec["oil.hot"]["raised_tai_ns"]);
  EXPECT_EQ(after["oil.hot"]["raises"], 1);
  EXPECT_EQ(after["oil.warm"]["muted_by"], "bo");
  EXPECT_GE(history(station, db).size(), rows_before);

  // A mute ends by hand or on its own (a 2 s one, after the restart); the oil cools: oil.hot
  // (acknowledged) leaves, oil.warm latches until acknowledged.
  const CmdResult unmute = run(station.ctl() + "unmute oil.warm --user bo");
  EXPECT_EQ(unmute.rc, 0) << unmute.out;
  EXPECT_EQ(records(station)["oil.warm"]["muted_until_tai_ns"], 0);
  const CmdResult brief = run(station.ctl() + "mute oil.hot --for 2 --user bo --why 'a short look'");
  EXPECT_EQ(brief.rc, 0) << brief.out;
  ASSERT_TRUE(eventually(15, [&] { return records(station)["oil.hot"]["muted_until_tai_ns"] == 0; }));
  oil = 30.0;
  ASSERT_TRUE(eventually(25, [&] {
    rec = records(station);
    return phase(rec, "oil.hot") == "ALARM_NORMAL" && phase(rec, "oil.warm") == "ALARM_LATCHED";
  })) << json(rec).dump(1);
  EXPECT_EQ(run(station.ctl() + "ack oil.warm --user bo").rc, 0);
  EXPECT_EQ(phase(records(station), "oil.warm"), "ALARM_NORMAL");
  const json h = history(station, db);
  EXPECT_EQ(count_kind(h, "oil.hot", "raised"), 1u) << h.dump(1);
  EXPECT_EQ(count_kind(h, "oil.hot", "acknowledged"), 1u);
  EXPECT_GE(count_kind(h, "oil.hot", "action"), 1u);
  EXPECT_EQ(count_kind(h, "oil.hot", "cleared"), 1u);
  EXPECT_EQ(count_kind(h, "oil.hot", "normal"), 1u);
  EXPECT_EQ(count_kind(h, "oil.warm", "muted"), 1u);
  EXPECT_EQ(count_kind(h, "oil.warm", "unmuted"), 1u);
  EXPECT_EQ(count_kind(h, "oil.hot", "muted"), 1u);
  EXPECT_EQ(count_kind(h, "oil.hot", "mute_expired"), 1u);
  EXPECT_EQ(count_kind(h, "oil.warm", "normal"), 1u);
  const CmdResult text = run(station.ctl() + "alarms --history --database " + db.string());
  EXPECT_NE(text.out.find("by ana"), std::string::npos) << text.out;
}

TEST(Monitor, AKilledServiceIsAnAlarmAndItsRestartClearsIt) {
  LocalStation station("monitor_liveness");
  const std::string port = std::to_string(meridian::launch::free_tcp_port());
  const fs::path db = station.dir / "alarms.sqlite";
  station.start("meridian-sim", {"--clock", "real", "--port", port});
  station.start("meridian-gateway", {"--port", port});
  station.start("meridian-predict");
  station.start("meridian-pointing", {"--clock", "real"});
  auto* servo = &station.start("meridian-servo", {"--clock", "real"});
  station.start("meridian-monitor", {"--clock", "real", "--database", db.string()});
  // The initialization finds every expected service up, the link live, brakes set in STANDBY.
  const fs::path mlog = station.dir / "meridian-monitor.log";
  ASSERT_TRUE(eventually(20, [&] {
    return read_text(mlog).find("initialization: READINESS_READY") != std::string::npos;
  })) << read_text(mlog);
  // How late this machine runs a process now: the worst overshoot of twenty 50 ms sleeps. The 2 s the
  // issue asks for is stretched by it (twice: the monitor's wake and the heartbeat's), so that a busy
  // machine cannot fail the test, while an idle one holds it to 2 s.
  double slack_s = 0;
  for (int i = 0; i < 20; ++i) {
    const auto t = std::chrono::steady_clock::now();
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    slack_s =
        std::max(slack_s, std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count() - 0.05);
  }
  const auto killed = meridian::time::RealClock().now();
  servo->signal(SIGKILL);
  std::map<std::string, json> rec;
  ASSERT_TRUE(eventually(10, [&] {
    rec = records(station);
    return phase(rec, "service.servo.lost") == "ALARM_ACTIVE";
  })) << json(rec).dump(1);
  // Detection is bounded by the state writer's lease (1.5 s) and its assertion period (0.25 s); the
  // monitor wakes every 0.1 s. The figure is printed for the note.
  const double after_s =
      static_cast<double>(rec["service.servo.lost"]["raised_tai_ns"].get<std::int64_t>() - killed) * 1e-9;
  std::printf("service.servo.lost raised %.2f s after SIGKILL (scheduling slack %.3f s)\n", after_s, slack_s);
  EXPECT_LT(after_s, 2.0 + 2 * slack_s);
  EXPECT_NE(rec["service.servo.lost"]["text"].get<std::string>().find("meridian-servo (pid"),
            std::string::npos);
  // Initialization on request: NOT_READY, naming the servo.
  const CmdResult init = run(station.ctl() + "initialize --user ana");
  EXPECT_EQ(init.rc, 0) << init.out;
  EXPECT_NE(init.out.find("READINESS_NOT_READY"), std::string::npos) << init.out;
  EXPECT_NE(init.out.find("meridian-servo (gone)"), std::string::npos) << init.out;
  servo->stop();
  servo->start();
  ASSERT_TRUE(eventually(10, [&] {
    rec = records(station);
    return phase(rec, "service.servo.lost") == "ALARM_LATCHED";
  })) << json(rec).dump(1);
  EXPECT_FALSE(rec["service.servo.lost"]["active"].get<bool>());
}

TEST(Monitor, FaultsInjectedIntoALockstepPassRaiseTheirAlarmsAndACriticalOneBrakesTheAntenna) {
  // A clogged pressure filter from the start (seen while the preposition slew gives it flow; tracking
  // goes on), the oil cooler failing at 20 s (a warning; tracking goes on), then the pump loses half its
  // pressure at 100 s: CRITICAL, the servo is asked for STANDBY.
  const fs::path dir = out_dir("monitor_faults");
  const fs::path sc = variant("star_case2.pbtxt",
                              "faults { at_s: 0 axis: 1 parameter: \"filter1_k\" factor: 3 }\n"
                              "faults { at_s: 20 axis: 0 parameter: \"oil_cooling\" factor: 0.2 }\n"
                              "faults { at_s: 100 axis: 1 parameter: \"supply_pressure_pa\" factor: 0.5 }\n"
                              "timeline { at_s: 100 label: \"fault\" }\n",
                              dir / "cfg");
  std::string text = read_text(sc);
  text.replace(text.find("duration_s: 1000"), 16, "duration_s: 130");
  std::ofstream(sc) << text;
  const json s = scenario(sc.string(), dir / "run");
  ASSERT_TRUE(s.contains("alarms")) << s.dump(1);
  const json* filter = nullptr;
  const json* supply = nullptr;
  const json* cooler = nullptr;
  for (const auto& a : s["alarms"]) {
    if (a["code"] == "hyd.pressure_filter.1") filter = &a;
    if (a["code"] == "hyd.supply_low.1") supply = &a;
    if (a["code"] == "oil.cooler") cooler = &a;
  }
  ASSERT_TRUE(filter && supply && cooler) << s["alarms"].dump(1);
  // The cooler failing at 20 s, long before the oil would warm: seen on its outlet, a WARNING after its
  // 30 s debounce, and nothing done about it.
  EXPECT_EQ((*cooler)["component"], "hydraulic_cooling");
  EXPECT_EQ((*cooler)["severity"], "WARNING");
  EXPECT_NEAR((*cooler)["raised_s"].get<double>(), 50.0, 0.2) << cooler->dump();
  EXPECT_EQ((*cooler)["action"], "NONE");
  EXPECT_EQ((*filter)["component"], "pressure_filter");
  EXPECT_EQ((*filter)["severity"], "SERIOUS");
  EXPECT_LT((*filter)["raised_s"].get<double>(), 60.0);
  EXPECT_EQ((*filter)["action"], "NONE");
  EXPECT_EQ((*supply)["component"], "hydraulic_pump");
  EXPECT_EQ((*supply)["severity"], "CRITICAL");
  // Raised after its 0.5 s debounce, counted in the hardware frames' own stamps: in lockstep exactly
  // 0.5 s after the fault's tick, however the monitor's process was scheduled.
  EXPECT_NEAR((*supply)["raised_s"].get<double>(), 100.5, 1e-6);
  EXPECT_EQ((*supply)["action"], "STANDBY");
  EXPECT_NE((*supply)["action_result"].get<std::string>().find("ACK_DONE"), std::string::npos)
      << supply->dump();
  // Tracking went on with the clogged filter; the transit before the pump fault is on the star.
  const json* transit = segment(s, "transit");
  ASSERT_TRUE(transit);
  EXPECT_LT((*transit)["tracking_error_rms_mrad"].get<double>(), 0.05);
  // The sim's log has each fault at its tick.
  const std::string simlog = read_text(dir / "run" / "meridian-sim.log");
  EXPECT_NE(simlog.find("axis 1 filter1_k 1e+12 -> 3e+12"), std::string::npos) << simlog;
  EXPECT_NE(simlog.find("axis 1 supply_pressure_pa"), std::string::npos) << simlog;
}

/// The shipped step scenario with `extra` appended and its duration set to `duration_s`.
fs::path step_scenario(const std::string& extra, int duration_s, const fs::path& dir) {
  const fs::path sc = variant("step.pbtxt", extra, dir / "cfg");
  std::string text = read_text(sc);
  text.replace(text.find("duration_s: 14"), 14, "duration_s: " + std::to_string(duration_s));
  std::ofstream(sc) << text;
  return sc;
}

TEST(Monitor, AMonitorKilledInALockstepRunIsNotWaitedForAndItsRestartBrakesAtTheSameTick) {
  // The step with the pump losing half its pressure at 8 s, run twice: once as it is, once with the
  // monitor killed mid-step (4.5 s, the antenna moving) and started again at 6 s. The servo waits at
  // every tick for the monitor's pace; a dead monitor must not be waited for until the lockstep guard,
  // and the restarted one paces again, so its safety action brakes at the same tick as the first run's.
  const fs::path dir = out_dir("monitor_kill_lockstep");
  const std::string fault = "faults { at_s: 8 axis: 1 parameter: \"supply_pressure_pa\" factor: 0.5 }\n";
  const fs::path plain = variant("step.pbtxt", fault, dir / "cfg-plain");
  const fs::path killed = variant("step.pbtxt",
                                  fault +
                                      "timeline { at_s: 4.5 kill: \"meridian-monitor\" }\n"
                                      "timeline { at_s: 6 restart: \"meridian-monitor\" }\n",
                                  dir / "cfg-killed");
  const json a = scenario(plain.string(), dir / "plain");
  const json b = scenario(killed.string(), dir / "killed");
  ASSERT_TRUE(a.value("lockstep_exact", false)) << a.dump().substr(0, 400);
  // Exact: no wait of any process hit the guard (a kill explains the peer it lost).
  ASSERT_TRUE(b.value("lockstep_exact", false)) << b.dump().substr(0, 400);
  std::uint64_t servo_peer_lost = 0, expired = 0;
  for (const auto& [name, p] : b["processes"].items())
    for (const auto& run : p["loop_stats"]) {
      expired += run.value("lockstep_expired", 0ULL);
      if (name == "meridian-servo") servo_peer_lost += run.value("peer_lost", 0ULL);
    }
  EXPECT_EQ(expired, 0u) << b["processes"].dump(1);
  EXPECT_GE(servo_peer_lost, 1u) << "the servo never gave up on the dead monitor: " << b["processes"].dump(1);
  ASSERT_EQ(b["processes"]["meridian-monitor"]["starts"], 2) << b["processes"].dump(1);
  // The restarted monitor names its own unclean end as it comes back, stamped with the first station
  // time it heard. Time is held before the restart's tick (6.0 s) until the new monitor has heard one:
  // the newest, 5.95 s, sent again to its new reader. The same tick in every run.
  auto find = [](const json& s, const std::string& code) -> const json* {
    for (const auto& x : s["alarms"])
      if (x["code"] == code) return &x;
    return nullptr;
  };
  const json* restarted = find(b, "service.monitor.restarted");
  ASSERT_TRUE(restarted) << b["alarms"].dump(1);
  EXPECT_NEAR((*restarted)["raised_s"].get<double>(), 5.95, 1e-6) << restarted->dump();
  EXPECT_FALSE(find(a, "service.monitor.restarted")) << a["alarms"].dump(1);
  // The supply's CRITICAL alarm, 0.5 s after the fault in both, and its STANDBY taken.
  for (const json* s : {&a, &b}) {
    const json* supply = find(*s, "hyd.supply_low.1");
    ASSERT_TRUE(supply) << (*s)["alarms"].dump(1);
    EXPECT_NEAR((*supply)["raised_s"].get<double>(), 8.5, 1e-6) << supply->dump();
    EXPECT_NE((*supply)["action_result"].get<std::string>().find("ACK_DONE"), std::string::npos)
        << supply->dump();
  }
  // Tick by tick the same run: the kill moved nothing, and the brake came at the same tick.
  for (const char* file : {"servo_status.csv", "truth.csv"})
    expect_same_ticks(dir / "plain", dir / "killed", file, 275);
  auto standby_tick = [](const fs::path& d) {
    for (const auto& r : csv(d / "servo_status.csv"))
      if (std::stod(r[1]) > 8.0 && r[2] == "STANDBY") return std::stol(r[0]);
    return -1L;
  };
  const long standby = standby_tick(dir / "plain");
  EXPECT_GT(standby, 170);  // after the alarm's frame (8.5 s, tick 170)
  EXPECT_EQ(standby_tick(dir / "killed"), standby);
}

TEST(Monitor, InLockstepAHealthSampleThatNeverCameIsPacedPastOnItsFramesEncoderSample) {
  // The servo waits at each tick for the monitor's pace of the frame before. A frame's health sample is
  // best effort and can be lost (a restarted monitor, deaf for a while in a station that has run for hours,
  // overflows its socket); its encoder sample is reliable. In lockstep the gateway writes the encoder
  // sample after the health sample, so a monitor holding a frame's encoder sample without its health sample
  // paces past that frame instead of leaving the servo to wait for it until its 60 s guard. Here the test is
  // the station's clock and gateway, frame by frame, and the monitor runs alone.
  namespace md = meridian::dds;
  namespace msg = meridian::msg;
  LocalStation station("monitor_lost_health");
  auto& monitor = station.start("meridian-monitor",
                                {"--clock", "sim", "--database", (station.dir / "alarms.sqlite").string()});
  md::Participant p(kSrc + "/deploy/profiles/meridian.xml", station.lease.domain(), "test");
  auto clock = p.writer<md::topic::Clock>();
  auto encoder = p.writer<md::topic::Encoder>();
  auto health = p.writer<md::topic::Health>();
  auto pace = p.reader<md::topic::MonitorPace>();
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while ((clock.matched() == 0 || encoder.matched() == 0 || health.matched() == 0 || pace.matched() == 0) &&
         std::chrono::steady_clock::now() < until && monitor.alive())
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_TRUE(monitor.alive());
  ASSERT_GT(health.matched(), 0u);
  ASSERT_GT(pace.matched(), 0u);
  const std::int64_t t0 = meridian::time::parse_iso_utc("2026-01-01T00:00:00Z");
  const auto stamp = [&](int k) { return t0 + std::int64_t{50'000'000} * k; };
  const auto frame = [&](int k, bool with_health) {
    msg::ClockTick c;
    c.antenna("sim40");
    c.tai_ns(stamp(k));
    c.seq(static_cast<std::uint64_t>(k));
    c.tick(static_cast<std::uint64_t>(k));
    c.period_s(0.05);
    clock.write(c);
    if (with_health) {
      msg::Health h;
      h.antenna("sim40");
      h.tai_ns(stamp(k));
      h.seq(static_cast<std::uint64_t>(k));
      h.interlocks_ok(true);
      h.breakers_ok(true);
      h.link_up(true);
      health.write(h);
    }
    msg::Encoder e;
    e.antenna("sim40");
    e.tai_ns(stamp(k));
    e.seq(static_cast<std::uint64_t>(k));
    e.tick(static_cast<std::uint64_t>(k));
    encoder.write(e);
  };
  // Frame k written (again every 200 ms: a sample written before the monitor's reader has matched this
  // writer is not delivered) until the pace reaches it, or 10 s. Returns the newest pace's stamp.
  msg::MonitorPace newest;
  const auto advance = [&](int k, bool with_health) {
    const auto by = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    msg::MonitorPace m;
    while (std::chrono::steady_clock::now() < by) {
      frame(k, with_health);
      const auto again = std::chrono::steady_clock::now() + std::chrono::milliseconds(200);
      while (std::chrono::steady_clock::now() < again) {
        while (pace.take(m)) newest = m;
        if (newest.active() && newest.tai_ns() >= stamp(k)) return newest.tai_ns();
        pace.wait(std::chrono::milliseconds(20));
      }
    }
    return newest.tai_ns();
  };
  // Frames with their health samples: the pace follows them, as the servo needs.
  for (int k = 1; k <= 3; ++k) ASSERT_EQ(advance(k, true), stamp(k)) << "frame " << k;
  EXPECT_TRUE(newest.active());
  // Frame 4's health sample lost: its encoder sample came, so the pace goes on to frame 4 all the same.
  EXPECT_EQ(advance(4, false), stamp(4)) << "the pace waits for a health sample that will not come";
  // And the next frame is paced as before.
  EXPECT_EQ(advance(5, true), stamp(5));
  EXPECT_TRUE(monitor.alive());
  monitor.signal(SIGTERM);
  for (int i = 0; i < 500 && monitor.alive(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_FALSE(monitor.alive());
  std::ifstream log(station.dir / "meridian-monitor.log");
  const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("did not come (its encoder sample, written after it, did)"), std::string::npos) << text;
  // Frame 4 at least (frame 1's health sample too when the monitor's health reader matched this writer
  // only after its encoder reader did).
  const std::string counted = "paced past without their health sample: ";
  const auto at = text.find(counted);
  ASSERT_NE(at, std::string::npos) << text;
  EXPECT_GE(std::stoi(text.substr(at + counted.size())), 1) << text;
}

TEST(Monitor, TheMainsIsMeasuredOnBurstsAndAFrequencyFaultIsAnAlarm) {
  // Lockstep: the mains drops to 57 Hz at 5 s; the monitor's bursts (2.1: 300 samples at 12 kHz every
  // monitor.burst_period_s) measure it and raise power.ac_frequency.
  const fs::path dir = out_dir("monitor_bursts");
  const fs::path sc =
      step_scenario("faults { at_s: 5 axis: 0 parameter: \"mains_hz\" value: 57 }\n", 40, dir);
  const json s = scenario(sc.string(), dir / "run");
  const std::string log = read_text(dir / "run" / "meridian-monitor.log");
  EXPECT_NE(log.find("mains from bursts (2.1): "), std::string::npos) << log;
  const json* ac = nullptr;
  for (const auto& a : s["alarms"])
    if (a["code"] == "power.ac_frequency") ac = &a;
  ASSERT_TRUE(ac) << s["alarms"].dump(1);
  const auto file = meridian::config::load_station(kSrc + "/deploy/stations/sim40.pbtxt");
  EXPECT_GE((*ac)["raised_s"].get<double>(), 5.0);
  EXPECT_LE((*ac)["raised_s"].get<double>(), 5.0 + file.station.monitor().burst_period_s() + 5.0)
      << ac->dump();
  // The figure is the burst's (2.1: the rate over a whole number of samples per cycle), not a frame's.
  const std::string t = (*ac)["text"].get<std::string>();
  const auto at = t.find("ac_mains_freq ");
  ASSERT_NE(at, std::string::npos) << t;
  const double hz = std::stod(t.substr(at + 14));
  const double n = 12000.0 / hz;
  EXPECT_NEAR(n, std::round(n), 0.01 * n / hz + 0.02) << t;
  EXPECT_NEAR(hz, 57.0, 0.5) << t;
}

/// The report of `meridianctl readiness --json` (empty when none). In real time a busy machine can stall
/// the sim for more than two periods; the gateway then shows the axes unavailable and the run stops, as
/// it must. Such a run is asked again (at most three times), and only when the gateway logged that very
/// gap during it: a run that stops for any other reason is returned as it is.
json readiness(const LocalStation& st, const std::string& extra = "") {
  const auto gateway_log = st.dir / "meridian-gateway.log";
  const std::string gap = "no hardware frame within two periods";
  for (int attempt = 1;; ++attempt) {
    const std::size_t gaps_before = count_of(read_text(gateway_log), gap);
    const CmdResult r = run(st.ctl() + "readiness --json --user ana " + extra);
    const auto at = r.out.rfind("\n{");
    if (r.rc != 0 || at == std::string::npos) {
      ADD_FAILURE() << "readiness: rc " << r.rc << ": " << r.out;
      return json::object();
    }
    json rep = json::parse(r.out.substr(at + 1));
    const bool stalled = rep.value("message", "").find("an axis became unavailable") != std::string::npos &&
                         count_of(read_text(gateway_log), gap) > gaps_before;
    if (!stalled || attempt == 3) return rep;
    std::cerr << "readiness attempt " << attempt << " stopped by a " << gap
              << " (the machine stalled the sim); asking again\n";
  }
}

const json* test_of(const json& report, const std::string& section, int axis) {
  for (const auto& t : report["tests"])
    if (t["section"] == section && t["axis"] == axis) return &t;
  return nullptr;
}

/// A real-time sim, gateway, servo and monitor; true once the monitor has initialized.
bool start_for_readiness(LocalStation& station) {
  const std::string port = std::to_string(meridian::launch::free_tcp_port());
  station.start("meridian-sim", {"--clock", "real", "--port", port});
  station.start("meridian-gateway", {"--port", port});
  station.start("meridian-servo", {"--clock", "real"});
  station.start("meridian-monitor",
                {"--clock", "real", "--database", (station.dir / "alarms.sqlite").string()});
  return eventually(20, [&] {
    return read_text(station.dir / "meridian-monitor.log").find("initialization:") != std::string::npos;
  });
}

/// The plant figures of a healthy axis within 10 % of the sim's true plant (the station file's), and its
/// judged tests within their limits.
void expect_axis_identified(const json& rep, const meridian::config::Station& station, int axis) {
  const auto pa = meridian::config::plant_axis(station, axis - 1);
  const json* h = test_of(rep, "2.9", axis);
  ASSERT_TRUE(h) << rep.dump(1);
  const auto& q = (*h)["quantities"];
  EXPECT_NEAR(q["kf1"].get<double>(), pa.filter1_k(), 0.1 * pa.filter1_k()) << h->dump();
  EXPECT_NEAR(q["kf2"].get<double>(), pa.filter2_k(), 0.1 * pa.filter2_k()) << h->dump();
  EXPECT_NEAR(q["ke1"].get<double>(), pa.line1_k(), 0.1 * pa.line1_k()) << h->dump();
  EXPECT_NEAR(q["ke2"].get<double>(), pa.line2_k(), 0.1 * pa.line2_k()) << h->dump();
  EXPECT_NEAR(q["ks"].get<double>(), pa.valve_gain(), 0.1 * pa.valve_gain()) << h->dump();
  // L_m and L_d are reported with their sensitivity and judged only when identifiable (README).
  const json* t = test_of(rep, "2.3", axis);
  ASSERT_TRUE(t);
  EXPECT_NEAR((*t)["quantities"]["tach_gain_v_per_rad_s"].get<double>(), pa.tach_gain_v_rad_s(),
              0.1 * pa.tach_gain_v_rad_s())
      << t->dump();
  // 2.8 against the sim's true synchro offset; 2.5, 2.6, 2.10 and 2.11 within the station file's limits.
  const json* sy = test_of(rep, "2.8", axis);
  ASSERT_TRUE(sy) << rep.dump(1);
  EXPECT_NEAR((*sy)["quantities"]["synchro_alignment_deg"].get<double>(), pa.synchro_offset_deg(),
              0.1 * std::abs(pa.synchro_offset_deg()) + 1e-4)
      << sy->dump();
  // 2.7 on the sim's boresight tower: the receiver's true sensitivity (the station file's nominal times its
  // true_sensitivity_factor).
  const json* es = test_of(rep, "2.7", axis);
  ASSERT_TRUE(es) << rep.dump(1);
  const double s_true =
      station.receiver().error_sensitivity_v_per_mrad() * station.receiver().true_sensitivity_factor();
  EXPECT_NEAR((*es)["quantities"]["error_sensitivity_v_per_mrad"].get<double>(), s_true, 0.1 * s_true)
      << es->dump();
  for (const char* section : {"2.5", "2.6", "2.10", "2.11"}) {
    const json* u = test_of(rep, section, axis);
    ASSERT_TRUE(u) << section << " " << rep.dump(1);
    EXPECT_NE((*u)["verdict"], "FAIL") << u->dump();
  }
  for (const auto& d : rep["diagnosis"]) EXPECT_NE(d["axis"], axis) << d.dump();
}

TEST(Monitor, TheReadinessVerificationIdentifiesThePlantAndNamesAnInjectedFault) {
  // In real time on a live station (`meridianctl fault`, `meridianctl readiness`): the pressure filter of
  // axis 1 clogs (K_f1 x 3) before the verification. NOT_READY, the filter named first on its axis, the
  // figure moved by the injected factor; axis 2, healthy, identified within 10 % of the sim's true plant.
  // (The healthy verification of both axes, READY, is the lockstep scenario's below; one run here, because
  // a real-time verification takes a minute and runs alone.)
  LocalStation station("monitor_readiness");
  ASSERT_TRUE(start_for_readiness(station));
  const auto file = meridian::config::load_station(station.station);
  const auto pa = meridian::config::plant_axis(file.station, 0);
  const CmdResult f = run(station.ctl() + "fault --axis 1 --parameter filter1_k --factor 3");
  ASSERT_EQ(f.rc, 0) << f.out;
  EXPECT_NE(f.out.find("axis 1 filter1_k"), std::string::npos) << f.out;
  const json rep = readiness(station);
  ASSERT_FALSE(rep.empty());
  EXPECT_EQ(rep["verdict"], "NOT_READY") << rep.dump(1);
  ASSERT_FALSE(rep["diagnosis"].empty()) << rep.dump(1);
  EXPECT_EQ(rep["diagnosis"][0]["component"], "pressure_filter") << rep["diagnosis"].dump(1);
  EXPECT_EQ(rep["diagnosis"][0]["axis"], 1);
  const json* h = test_of(rep, "2.9", 1);
  ASSERT_TRUE(h);
  EXPECT_NEAR((*h)["quantities"]["kf1"].get<double>(), 3 * pa.filter1_k(), 0.1 * 3 * pa.filter1_k());
  EXPECT_NE(rep["message"].get<std::string>().find("pressure filter clogged"), std::string::npos)
      << rep["message"];
  expect_axis_identified(rep, file.station, 2);
  // The antenna is given back in STANDBY.
  const CmdResult st = run(station.ctl() + "echo meridian/servo/status --count 1 --json --timeout 5");
  EXPECT_NE(st.out.find("\"MODE_STANDBY\""), std::string::npos) << st.out;
}

TEST(Monitor, TheReadinessVerificationNamesATachometerAndASynchroFaultOnTheirAxes) {
  // Two faults at once, on different axes (lockstep: the diagnosis does not depend on the clock, and the
  // real-time run above already shows the verification in real time): axis 1's tachometer reads 25 % low,
  // axis 2's synchro is 0.8 deg out. Each is named on its own axis and on no other.
  const fs::path dir = out_dir("monitor_readiness_faults");
  const fs::path sc = step_scenario(
      "faults { at_s: 5 axis: 1 parameter: \"tach_gain_v_rad_s\" factor: 0.75 }\n"
      "faults { at_s: 5 axis: 2 parameter: \"synchro_offset_deg\" value: 0.8 }\n"
      "timeline { at_s: 10 label: \"readiness\" readiness: true }\n",
      120, dir);
  const json s = scenario(sc.string(), dir / "run");
  ASSERT_TRUE(s.contains("readiness")) << s.dump(1);
  const json& rep = s["readiness"];
  const auto file = meridian::config::load_station(kSrc + "/deploy/stations/sim40.pbtxt");
  const auto pa1 = meridian::config::plant_axis(file.station, 0);
  EXPECT_EQ(rep["verdict"], "NOT_READY") << rep.dump(1);
  auto named = [&](const std::string& component, int axis) {
    for (const auto& d : rep["diagnosis"])
      if (d["component"] == component && d["axis"] == axis) return true;
    return false;
  };
  EXPECT_TRUE(named("tachometer", 1)) << rep["diagnosis"].dump(1);
  EXPECT_TRUE(named("synchro", 2)) << rep["diagnosis"].dump(1);
  EXPECT_FALSE(named("synchro", 1)) << rep["diagnosis"].dump(1);
  EXPECT_FALSE(named("tachometer", 2)) << rep["diagnosis"].dump(1);
  const json* t = test_of(rep, "2.3", 1);
  ASSERT_TRUE(t);
  EXPECT_NEAR((*t)["quantities"]["tach_gain_v_per_rad_s"].get<double>(), 0.75 * pa1.tach_gain_v_rad_s(),
              0.1 * 0.75 * pa1.tach_gain_v_rad_s())
      << t->dump();
  const json* sy = test_of(rep, "2.8", 2);
  ASSERT_TRUE(sy);
  EXPECT_NEAR((*sy)["quantities"]["synchro_alignment_deg"].get<double>(), 0.8, 0.08) << sy->dump();
  EXPECT_NE(rep["message"].get<std::string>().find("synchro out of alignment"), std::string::npos)
      << rep["message"];
}

TEST(Monitor, AScenarioRunsTheReadinessVerificationAndKeepsItsReport) {
  const fs::path dir = out_dir("monitor_readiness_scenario");
  const fs::path sc = step_scenario("timeline { at_s: 10 label: \"readiness\" readiness: true }\n", 120, dir);
  const json s = scenario(sc.string(), dir / "run");
  ASSERT_TRUE(s.contains("readiness")) << s.dump(1);
  EXPECT_EQ(s["readiness"]["verdict"], "READY") << s["readiness"].dump(1);
  ASSERT_TRUE(fs::exists(dir / "run" / "readiness.json"));
  const json file = json::parse(read_text(dir / "run" / "readiness.json"));
  EXPECT_EQ(file, s["readiness"]);
  // Healthy: each identified plant figure within 10 % of the sim's true plant, on both axes.
  const auto station = meridian::config::load_station(kSrc + "/deploy/stations/sim40.pbtxt");
  for (int axis = 1; axis <= 2; ++axis) expect_axis_identified(file, station.station, axis);
  EXPECT_TRUE(file["diagnosis"].empty()) << file["diagnosis"].dump(1);
  bool hydraulic = false;
  for (const auto& t : file["tests"])
    hydraulic = hydraulic || (t["section"] == "2.9" && t["verdict"] == "PASS");
  EXPECT_TRUE(hydraulic) << file.dump(1);
  const auto st = meridian::config::load_station(kSrc + "/deploy/stations/sim40.pbtxt");
  // The oil cooler: judged (the oil starts above the air) and within 10 % of the sim's effectiveness.
  const json* cooler = test_of(file, "oil cooler", 0);
  ASSERT_TRUE(cooler) << file.dump(1);
  EXPECT_EQ((*cooler)["verdict"], "PASS") << cooler->dump();
  const double eff = st.station.plant().oil_cooler_effectiveness();
  EXPECT_NEAR((*cooler)["quantities"]["cooler_effectiveness"].get<double>(), eff, 0.1 * eff)
      << cooler->dump();
  // 2.6 on the hardware's 800 Hz recording with the tach: judged, and the breakaway torque within 10 % of
  // the sim's static friction on both axes; 2.5 on its 800 Hz tach.
  for (int axis = 1; axis <= 2; ++axis) {
    const json* b = test_of(file, "2.6", axis);
    ASSERT_TRUE(b) << file.dump(1);
    EXPECT_EQ((*b)["verdict"], "PASS") << b->dump();
    const double truth = meridian::config::plant_axis(st.station, axis - 1).static_friction_nm();
    EXPECT_NEAR((*b)["quantities"]["breakaway_torque_nm"].get<double>(), truth, 0.1 * truth) << b->dump();
    EXPECT_NE((*b)["data"].get<std::string>().find("and tach recorded at 800 Hz"), std::string::npos)
        << b->dump();
    const json* d = test_of(file, "2.5", axis);
    ASSERT_TRUE(d);
    EXPECT_NE((*d)["data"].get<std::string>().find("recorded at 800 Hz"), std::string::npos) << d->dump();
    // 2.1/2.2 on the hardware's bursts, as the report takes them.
    const json* pw = test_of(file, "2.1, 2.2", 0);
    ASSERT_TRUE(pw);
    EXPECT_NE((*pw)["data"].get<std::string>().find("mains from a burst of 300 samples"), std::string::npos)
        << pw->dump();
    // The brakes held the drive against them at the test torque, and nothing slipped.
    const json* h = test_of(file, "brake hold", axis);
    ASSERT_TRUE(h) << file.dump(1);
    EXPECT_EQ((*h)["verdict"], "PASS") << h->dump();
    EXPECT_FALSE((*h)["quantities"]["brake_slipped"].get<bool>()) << h->dump();
    EXPECT_GE((*h)["quantities"]["brake_hold_torque_nm"].get<double>(),
              0.9 * (*h)["quantities"]["brake_test_torque_nm"].get<double>())
        << h->dump();
  }
  // Lockstep is exact: the same scenario again writes the same report, byte for byte. (The monitor paces
  // the servo while its run is on, so each ask takes effect at the tick after its frame, and its bursts
  // are sampled from the stamp of the frame that asked.)
  const json again = scenario(sc.string(), dir / "again");
  EXPECT_TRUE(again.value("lockstep_exact", false)) << again.dump(1);
  ASSERT_TRUE(again.contains("readiness")) << again.dump(1);
  for (const auto& t : file["tests"]) {
    const json* u = test_of(again["readiness"], t["section"].get<std::string>(), t["axis"].get<int>());
    ASSERT_TRUE(u) << t.dump();
    for (const auto& [q, v] : t["quantities"].items())
      EXPECT_EQ((*u)["quantities"][q], v) << t["section"] << " axis " << t["axis"] << " " << q;
  }
  EXPECT_EQ(read_text(dir / "again" / "readiness.json"), read_text(dir / "run" / "readiness.json"));
}

TEST(Monitor, AReadinessRunStoppedByALowSupplyNamesThePumpFromItsPressure) {
  // The pump of axis 2 loses 30 % of its pressure 48.35 s into the verification, as the antenna brakes from
  // the fast run: its CRITICAL alarm asks the servo for STANDBY, and the monitor stops the run (the servo
  // is in STANDBY already: the run would otherwise drive on). The report names the pump on its axis from
  // the supply pressure it read to the end (P1, 0.7 of nominal within 10 %), with the alarm the monitor
  // holds, and keeps the figures it had measured before.
  const fs::path dir = out_dir("monitor_readiness_stopped");
  const fs::path sc = step_scenario(
      "faults { at_s: 58.35 axis: 2 parameter: \"supply_pressure_pa\" factor: 0.7 }\n"
      "timeline { at_s: 10 label: \"readiness\" readiness: true }\n",
      120, dir);
  const json s = scenario(sc.string(), dir / "run");
  ASSERT_TRUE(s.contains("readiness")) << s.dump(1);
  const json& rep = s["readiness"];
  EXPECT_EQ(rep["verdict"], "NOT_READY") << rep.dump(1);
  EXPECT_NE(rep["message"].get<std::string>().find("the readiness run stopped"), std::string::npos)
      << rep["message"];
  ASSERT_FALSE(rep["diagnosis"].empty()) << rep.dump(1);
  const json& first = rep["diagnosis"][0];
  EXPECT_EQ(first["component"], "hydraulic_pump") << rep["diagnosis"].dump(1);
  EXPECT_EQ(first["axis"], 2) << first.dump();
  EXPECT_EQ(first["severity"], "SERIOUS") << first.dump();
  const std::string evidence = first["evidence"];
  EXPECT_NE(evidence.find("supply pressure P1"), std::string::npos) << evidence;
  EXPECT_NE(evidence.find("hyd.supply_low.2"), std::string::npos) << evidence;
  const auto file = meridian::config::load_station(kSrc + "/deploy/stations/sim40.pbtxt");
  const double p2 = meridian::config::plant_axis(file.station, 1).supply_pressure_pa();
  auto at_stop = [&](int axis) -> const json* {
    for (const auto& t : rep["tests"])
      if (t["test"] == "hydraulic supply when the run stopped" && t["axis"] == axis) return &t;
    return nullptr;
  };
  const json* t2 = at_stop(2);
  ASSERT_TRUE(t2) << rep.dump(1);
  EXPECT_EQ((*t2)["verdict"], "FAIL") << t2->dump();
  EXPECT_NEAR((*t2)["quantities"]["supply_pressure_pa"].get<double>(), 0.7 * p2, 0.1 * 0.7 * p2)
      << t2->dump();
  const json* t1 = at_stop(1);
  ASSERT_TRUE(t1) << rep.dump(1);
  EXPECT_EQ((*t1)["verdict"], "PASS") << t1->dump();
  // What it had measured before the pump failed is in the report with its figures, judged as in a whole
  // run: the runs at constant rate (2.3, 2.4, 2.9 at the nominal supply, 2.8), the creep (2.6) and the
  // rate step (2.10). The position step came after the fault, and is listed as not measured.
  for (int axis : {1, 2}) {
    for (const char* section : {"2.3", "2.4", "2.6", "2.8", "2.9", "2.10"}) {
      const json* t = test_of(rep, section, axis);
      ASSERT_TRUE(t) << section << " axis " << axis << ": " << rep.dump(1);
      EXPECT_EQ((*t)["verdict"], "PASS") << t->dump();
      EXPECT_FALSE((*t)["quantities"].empty()) << t->dump();
    }
    const json* step = test_of(rep, "2.11", axis);
    ASSERT_TRUE(step) << rep.dump(1);
    EXPECT_EQ((*step)["verdict"], "NOT_MEASURED") << step->dump();
    EXPECT_NE((*step)["why"].get<std::string>().find("hyd.supply_low.2"), std::string::npos) << step->dump();
  }
  const json* hydraulic = test_of(rep, "2.9", 2);
  ASSERT_TRUE(hydraulic);
  EXPECT_NEAR((*hydraulic)["quantities"]["supply_pressure_pa"].get<double>(), p2, 0.05 * p2)
      << hydraulic->dump();
}

}  // namespace

/// One fault of the readiness matrix: what is injected, the component the diagnosis must rank first,
/// and the figure that must move by the fault (section, quantity, expected value as a function of the
/// station file's nominal plant).
struct MatrixCase {
  const char* name;
  int axis;
  const char* parameter;
  double factor;  // NAN: `value` instead
  double value;
  const char* component;
  int diagnosed_axis;
  const char* section;
  const char* quantity;
  double expected;  // the figure's expected value (the true plant's)
};

std::vector<MatrixCase> matrix_cases() {
  const auto file = meridian::config::load_station(kSrc + "/deploy/stations/sim40.pbtxt");
  const auto a1 = meridian::config::plant_axis(file.station, 0);
  const auto a2 = meridian::config::plant_axis(file.station, 1);
  return {
      {"pressure_filter", 1, "filter1_k", 3, 0, "pressure_filter", 1, "2.9", "kf1", 3 * a1.filter1_k()},
      {"return_filter", 2, "filter2_k", 3, 0, "return_filter", 2, "2.9", "kf2", 3 * a2.filter2_k()},
      {"supply_line", 1, "line1_k", 3, 0, "supply_line", 1, "2.9", "ke1", 3 * a1.line1_k()},
      {"return_line", 2, "line2_k", 3, 0, "return_line", 2, "2.9", "ke2", 3 * a2.line2_k()},
      {"servo_valve", 1, "valve_gain", 0.6, 0, "servo_valve", 1, "2.9", "ks", 0.6 * a1.valve_gain()},
      {"damping_valve", 2, "damping_leakage_m3_s_pa", 3, 0, "damping_valve", 2, "2.9", "ld",
       3 * a2.damping_leakage_m3_s_pa()},
      {"tachometer", 2, "tach_gain_v_rad_s", 1.3, 0, "tachometer", 2, "2.3", "tach_gain_v_per_rad_s",
       1.3 * a2.tach_gain_v_rad_s()},
      {"synchro", 1, "synchro_offset_deg", NAN, -0.9, "synchro", 1, "2.8", "synchro_alignment_deg", -0.9},
      {"hydraulic_motor", 1, "motor_leakage_m3_s_pa", 10, 0, "hydraulic_motor", 1, "2.9", "lm",
       10 * a1.motor_leakage_m3_s_pa()},
      {"bearing_friction", 2, "coulomb_friction_nm", 4, 0, "bearing_friction", 2, "2.9",
       "coulomb_friction_nm", 4 * a2.coulomb_friction_nm()},
      {"tach_ripple", 1, "tach_ripple_frac", 20, 0, "tachometer", 1, "2.3", nullptr, 0},
      {"receiver", 0, "true_sensitivity_factor", 0.7, 0, "receiver", 1, "2.7", "error_sensitivity_v_per_mrad",
       0.7 * file.station.receiver().error_sensitivity_v_per_mrad()},
      {"ac_power", 0, "mains_v_rms", 0.8, 0, "ac_power", 0, "2.1, 2.2", "ac_v_rms",
       0.8 * file.station.plant().mains_v_rms()},
      {"dc_power", 0, "dc_ripple", 6, 0, "dc_power", 0, "2.1, 2.2", "dc_28v_ripple", 6 * 0.05},
      {"static_friction", 1, "static_friction_nm", 2, 0, "bearing_friction", 1, "2.6", "breakaway_torque_nm",
       2 * a1.static_friction_nm()},
      {"hydraulic_pump", 2, "supply_pressure_pa", 0.7, 0, "hydraulic_pump", 2, "2.9", "supply_pressure_pa",
       0.7 * a2.supply_pressure_pa()},
      {"encoder", 2, "encoder_stuck_bit", NAN, 3, "encoder", 2, "2.8", "encoder_stuck_bit", 3},
      {"brake", 2, "brake_torque_nm", 0.2, 0, "brake", 2, "brake hold", "brake_torque_nm",
       0.2 * a2.brake_torque_nm()},
      {"hydraulic_cooling", 0, "oil_cooling", 0.3, 0, "hydraulic_cooling", 0, "oil cooler",
       "cooler_effectiveness", 0.3 * file.station.plant().oil_cooler_effectiveness()},
  };
}

class ReadinessMatrix : public ::testing::TestWithParam<MatrixCase> {};

// Lockstep: each fault injected at 5 s of a scenario, the readiness verification at 10 s; the diagnosis
// ranks the fault's component first on its axis and the figure has moved by the fault within 10 %.
TEST_P(ReadinessMatrix, TheDiagnosisRanksTheInjectedFaultFirst) {
  const MatrixCase c = GetParam();
  const fs::path dir = out_dir(std::string("monitor_matrix_") + c.name);
  std::string fault =
      "faults { at_s: 5 axis: " + std::to_string(c.axis) + " parameter: \"" + c.parameter + "\" ";
  fault += std::isnan(c.factor) ? "value: " + std::to_string(c.value) : "factor: " + std::to_string(c.factor);
  fault += " }\n";
  const fs::path sc =
      step_scenario(fault + "timeline { at_s: 10 label: \"readiness\" readiness: true }\n", 120, dir);
  const json s = scenario(sc.string(), dir / "run");
  ASSERT_TRUE(s.contains("readiness")) << s.dump(1);
  const json& rep = s["readiness"];
  EXPECT_NE(rep["verdict"], "READY") << rep.dump(1);
  ASSERT_FALSE(rep["diagnosis"].empty()) << rep.dump(1);
  EXPECT_EQ(rep["diagnosis"][0]["component"], c.component) << rep["diagnosis"].dump(1);
  EXPECT_EQ(rep["diagnosis"][0]["axis"], c.diagnosed_axis) << rep["diagnosis"].dump(1);
  const json* t = test_of(rep, c.section, c.diagnosed_axis);
  ASSERT_TRUE(t) << rep.dump(1);
  EXPECT_EQ((*t)["verdict"], "FAIL") << t->dump();
  if (c.quantity) {  // nullptr: a ripple, whose figure is not the factor (the encoder's share comes off)
    // L_m is the difference of two flows some 25 times larger (README): identified within 20 %, the
    // others within 10 %.
    const double tol = std::string(c.quantity) == "lm" ? 0.2 : 0.1;
    EXPECT_NEAR((*t)["quantities"][c.quantity].get<double>(), c.expected, tol * std::abs(c.expected))
        << t->dump();
  }
}

INSTANTIATE_TEST_SUITE_P(Faults, ReadinessMatrix, ::testing::ValuesIn(matrix_cases()),
                         [](const ::testing::TestParamInfo<MatrixCase>& i) {
                           return std::string(i.param.name);
                         });
