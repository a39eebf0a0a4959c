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
  for (const char* sc : {"step.pbtxt", "fig43_sequence.pbtxt"}) {
    const auto d1 = dir / (std::string(sc) + "-1"), d2 = dir / (std::string(sc) + "-2");
    const json a = scenario(kSrc + "/deploy/scenarios/" + sc, d1);
    const json b = scenario(kSrc + "/deploy/scenarios/" + sc, d2);
    ASSERT_TRUE(a.value("lockstep_exact", false)) << sc << ": " << a.dump().substr(0, 400);
    ASSERT_TRUE(b.value("lockstep_exact", false)) << sc;
    const std::size_t ticks = static_cast<std::size_t>(a["sim_seconds"].get<double>() * 20.0) - 5;
    for (const char* file : {"servo_status.csv", "truth.csv"}) expect_same_ticks(d1, d2, file, ticks);
    std::printf("%s under load: %.1f and %.1f s wall for %.0f s of sim time, %zu servo samples\n", sc,
                a["wall_seconds"].get<double>(), b["wall_seconds"].get<double>(), a["sim_seconds"].get<double>(),
                a["samples"].get<std::size_t>());
  }
}
