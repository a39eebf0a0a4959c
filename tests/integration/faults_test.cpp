// The fault matrix's bounded subset (the whole matrix: ./meridian faults, docs/reliability.md): a real-time
// station under its launcher, on a star in PROGRAM, with three processes killed in turn. What the
// matrix measures is judged here by what must hold whatever the machine's load: nothing outside the limits,
// nothing lost, control lost means brakes, the fault named by an alarm, and the station on the star again.
#include "harness.hpp"

namespace {

const json* case_of(const json& report, const std::string& process, const std::string& fault) {
  for (const auto& c : report["cases"])
    if (c["process"] == process && c["fault"] == fault) return &c;
  return nullptr;
}

/// Killed and started again by the launcher: named as lost (its participant left before the new one
/// wrote) or as restarted (the new one wrote first), whichever the monitor saw first.
bool named_for_its_service(const json& c, const std::string& service) {
  const std::string a = c.value("naming_alarm", "");
  return a == "service." + service + ".lost" || a == "service." + service + ".restarted";
}

TEST(Faults, KilledProcessesMoveNothingLoseNothingAreNamedAndTheStationResumes) {
  const fs::path dir = out_dir("faults");
  // A starved two-core machine has made the sim's encoder stream lag its stamps beyond the servo's
  // stale_hold_s for minutes (a clean-clone CI run: every PROGRAM refused "encoder invalid or stale"): the
  // servo refuses, as it must. A matrix that failed only so is run again once; any other is judged.
  CmdResult r;
  for (int attempt = 1;; ++attempt) {
    r = run(kBin + "/meridian-faults --station " + kSrc +
            "/deploy/stations/sim40.pbtxt --resume-within 45 --out " + dir.string() +
            " --case meridian-servo:kill --case meridian-predict:kill --case meridian-monitor:kill");
    const bool starved = r.rc != 0 && r.out.find("encoder invalid or stale") != std::string::npos;
    if (!starved || attempt == 2) break;
    std::printf(
        "attempt %d: the servo's encoder lagged beyond stale_hold_s (the machine starved the loop): "
        "run again\n",
        attempt);
  }
  if (const auto table = r.out.find("| process"); table != std::string::npos)
    std::printf("%s\n", r.out.substr(table).c_str());
  EXPECT_EQ(r.rc, 0) << r.out;
  const json report = json::parse(read_text(dir / "faults.json"));
  ASSERT_EQ(report["cases"].size(), 3u) << report.dump(1);
  for (const auto& c : report["cases"]) {
    ASSERT_FALSE(c.contains("error")) << c.dump();
    EXPECT_EQ(c["violations"], 0) << c.dump();
    for (const auto& [what, v] : c["lost"].items())
      EXPECT_TRUE(v == 0 || v == false) << what << " " << c.dump();
    EXPECT_TRUE(c.contains("resumed_s")) << c.dump();
  }
  // Control lost (the servo gone): both brakes applied by the hardware's watchdog, and the servo named by
  // an alarm.
  const json* servo = case_of(report, "meridian-servo", "kill");
  ASSERT_TRUE(servo);
  EXPECT_TRUE(servo->contains("braked_s")) << servo->dump();
  EXPECT_TRUE(named_for_its_service(*servo, "servo")) << servo->dump();
  // Predict's table lives on in pointing: the track goes on while predict restarts, and the restart is
  // named.
  const json* predict = case_of(report, "meridian-predict", "kill");
  ASSERT_TRUE(predict);
  EXPECT_FALSE(predict->value("interrupted", true)) << predict->dump();
  EXPECT_TRUE(named_for_its_service(*predict, "predict")) << predict->dump();
  // A killed monitor names itself when it runs again (its database's running marker), with every
  // history row and acknowledgement kept.
  const json* monitor = case_of(report, "meridian-monitor", "kill");
  ASSERT_TRUE(monitor);
  EXPECT_EQ(monitor->value("naming_alarm", ""), "service.monitor.restarted") << monitor->dump();
  EXPECT_GT(monitor->value("history_rows", 0), 0) << monitor->dump();
}

}  // namespace

namespace {

TEST(Soak, TwoHoursOfStationTimeWithAPassFaultsAndRestartsTrackAndDoNotGrow) {
  // The bounded soak (./meridian soak runs 24 h): lockstep, so its figures do not depend on the machine.
  // Two hours: a pass, two mains faults, predict and then the monitor restarted.
  const fs::path dir = out_dir("soak");
  const CmdResult r = run(kBin + "/meridian-soak --station " + kSrc + "/deploy/stations/sim40.pbtxt --tle " +
                          kSrc + "/deploy/scenarios/data/iss_2008.tle --sim-hours 2 --out " + dir.string());
  std::printf("%s\n", r.out.c_str());
  EXPECT_EQ(r.rc, 0) << r.out;
  const json report = json::parse(read_text(dir / "soak.json"));
  EXPECT_TRUE(report["lockstep_exact"].get<bool>());
  ASSERT_EQ(report["passes"].size(), 1u) << report.dump(1);
  EXPECT_TRUE(report["passes"][0]["ok"].get<bool>()) << report["passes"].dump(1);
  EXPECT_EQ(report["passes"][0]["not_program"], 0);
  EXPECT_EQ(report["power_alarms_raised"], report["mains_faults"]);
  EXPECT_EQ(report["power_alarms_cleared"], report["mains_faults"]);
  EXPECT_EQ(report["mains_faults"], 2);
  ASSERT_EQ(report["restarts"].size(), 2u);
  EXPECT_EQ(report["restarts"][0]["process"], "meridian-predict");
  EXPECT_EQ(report["restarts"][1]["process"], "meridian-monitor");
  // Every process that ran through was judged, and none grew.
  std::size_t judged = 0;
  for (const auto& p : report["processes"]) {
    if (!p["judged"].get<bool>()) continue;
    ++judged;
    EXPECT_TRUE(p["ok"].get<bool>()) << p.dump();
    EXPECT_LT(p["rss_growth_kb"].get<double>(), 1024.0) << p.dump();
    EXPECT_LE(p["threads_growth"].get<int>(), 0) << p.dump();
    EXPECT_LE(p["fds_growth"].get<int>(), 0) << p.dump();
  }
  EXPECT_GE(judged, 5u) << report["processes"].dump(1);
}

}  // namespace
