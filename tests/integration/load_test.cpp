// Lockstep is exact on a saturated machine: while busy processes (twice as many as cores, started here)
// take every core, the same scenarios run twice and agree tick by tick, and each run says it was exact.
// Runs alone (RUN_SERIAL): the busy processes would otherwise slow the real-time tests beside it.
#include <thread>

#include "harness.hpp"

namespace {
/// Busy loops on every core, twice over, stopped (with their process groups) when it goes.
struct Saturation {
  meridian::launch::Launcher busy;
  explicit Saturation(const fs::path& dir) {
    fs::create_directories(dir);
    const unsigned n = 2 * std::max(1u, std::thread::hardware_concurrency());
    for (unsigned i = 0; i < n; ++i)
      busy.start({"busy" + std::to_string(i), {"/bin/sh", "-c", "while :; do :; done"}, dir / "busy.log"});
  }
};
}  // namespace

TEST(Load, LockstepRunsRepeatExactlyOnASaturatedMachine) {
  const auto dir = out_dir("load");
  Saturation load(dir / "busy");
  // The third: step with the pump losing half its pressure at 8 s, whose CRITICAL alarm has the monitor
  // brake the antenna (its safety action): the brake comes at the same tick in both runs.
  const fs::path supply =
      variant("step.pbtxt", "faults { at_s: 8 axis: 1 parameter: \"supply_pressure_pa\" factor: 0.5 }\n",
              dir / "cfg");
  const std::vector<std::pair<std::string, fs::path>> runs = {
      {"step.pbtxt", kSrc + "/deploy/scenarios/step.pbtxt"},
      {"fig43_sequence.pbtxt", kSrc + "/deploy/scenarios/fig43_sequence.pbtxt"},
      {"step_supply_low", supply}};
  for (const auto& [sc, path] : runs) {
    const auto d1 = dir / (sc + "-1"), d2 = dir / (sc + "-2");
    const json a = scenario(path.string(), d1);
    const json b = scenario(path.string(), d2);
    ASSERT_TRUE(a.value("lockstep_exact", false)) << sc << ": " << a.dump().substr(0, 400);
    ASSERT_TRUE(b.value("lockstep_exact", false)) << sc;
    const std::size_t ticks = static_cast<std::size_t>(a["sim_seconds"].get<double>() * 20.0) - 5;
    for (const char* file : {"servo_status.csv", "truth.csv"}) expect_same_ticks(d1, d2, file, ticks);
    std::string braked = "-";
    if (sc == "step_supply_low") {
      // The alarm was raised and its action taken: the servo in STANDBY from some tick after the fault,
      // with the brakes on in the sim's truth (columns tick,t_s,angle1,rate1,brake1,...).
      bool alarm = false;
      for (const auto& x : a.value("alarms", json::array()))
        alarm = alarm || x.value("code", "").starts_with("hyd.supply_low");
      EXPECT_TRUE(alarm) << a.dump(1);
      for (const auto& r : csv(d1 / "truth.csv"))
        if (braked == "-" && std::stod(r[1]) > 8.0 && std::stod(r[4]) > 0.9) braked = r[0];
      EXPECT_NE(braked, "-") << "the supply's alarm never braked the antenna";
    }
    std::printf(
        "%s under load: %.1f and %.1f s wall for %.0f s of sim time, %zu servo samples, braked at "
        "tick %s\n",
        sc.c_str(), a["wall_seconds"].get<double>(), b["wall_seconds"].get<double>(),
        a["sim_seconds"].get<double>(), a["samples"].get<std::size_t>(), braked.c_str());
  }
}
