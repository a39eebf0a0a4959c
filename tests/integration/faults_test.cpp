// The fault matrix's bounded subset (the whole matrix: ./meridian faults, docs/reliability.md): a real-time
// station under its launcher, on a star in PROGRAM, with four processes killed or frozen in turn. What the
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

TEST(Faults, KilledAndFrozenProcessesMoveNothingLoseNothingAreNamedAndTheStationResumes) {
  const fs::path dir = out_dir("faults");
  const CmdResult r =
      run(kBin + "/meridian-faults --station " + kSrc + "/deploy/stations/sim40.pbtxt --out " + dir.string() +
          " --case meridian-servo:kill --case meridian-gateway:stop5 --case meridian-predict:kill"
          " --case meridian-monitor:kill");
  if (const auto table = r.out.find("| process"); table != std::string::npos)
    std::printf("%s\n", r.out.substr(table).c_str());
  EXPECT_EQ(r.rc, 0) << r.out;
  const json report = json::parse(read_text(dir / "faults.json"));
  ASSERT_EQ(report["cases"].size(), 4u) << report.dump(1);
  for (const auto& c : report["cases"]) {
    ASSERT_FALSE(c.contains("error")) << c.dump();
    EXPECT_EQ(c["violations"], 0) << c.dump();
    for (const auto& [what, v] : c["lost"].items())
      EXPECT_TRUE(v == 0 || v == false) << what << " " << c.dump();
    EXPECT_TRUE(c.contains("resumed_s")) << c.dump();
  }
  // Control lost (the servo gone, or its encoder frozen with the gateway): both brakes applied, and the
  // process named by an alarm.
  const json* servo = case_of(report, "meridian-servo", "kill");
  ASSERT_TRUE(servo);
  EXPECT_TRUE(servo->contains("braked_s")) << servo->dump();
  EXPECT_TRUE(named_for_its_service(*servo, "servo")) << servo->dump();
  const json* gateway = case_of(report, "meridian-gateway", "stop5");
  ASSERT_TRUE(gateway);
  EXPECT_TRUE(gateway->contains("braked_s")) << gateway->dump();
  EXPECT_TRUE(gateway->contains("naming_alarm")) << gateway->dump();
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
