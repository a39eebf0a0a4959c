// Cost of the periodic paths: one servo core tick, and one sim tick (a 20 Hz period of plant at 2 kHz).
#include <benchmark/benchmark.h>

#include "astro/sgp4.hpp"
#include "closed_loop.hpp"

namespace ms = meridian::servo;

static void BM_ServoCoreTick(benchmark::State& state) {
  meridian::testing::ClosedLoop loop;
  loop.request(ms::ServoMode::kManualRate, 0.01, -0.01);
  loop.run(1.0);
  ms::ServoInput in = loop.last_input();
  auto& core = loop.core();
  for (auto _ : state) {
    in.now += 50'000'000;
    in.encoder_tai = in.now;
    in.axis[0].angle_rad += 0.0005;
    benchmark::DoNotOptimize(core.step(in));
  }
}
BENCHMARK(BM_ServoCoreTick);

static void BM_SimTick20Hz(benchmark::State& state) {
  meridian::testing::ClosedLoop loop;
  loop.request(ms::ServoMode::kManualRate, 0.01, -0.01);
  for (auto _ : state) benchmark::DoNotOptimize(loop.tick());
  state.counters["sim_s_per_wall_s"] =
      benchmark::Counter(0.05 * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SimTick20Hz);

static void BM_Sgp4NearEarth(benchmark::State& state) {
  // One SGP4 propagation of a LEO element set; items per second is propagations per second.
  const auto e = meridian::astro::parse_tle(
      "iss",
      "1 25544U 98067A   08264.51782528 -.00002182  00000-0 -11606-4 0  2927\n"
      "2 25544  51.6416 247.4627 0006703 130.5360 325.0288 15.72125391563537\n")[0];
  const meridian::astro::Sgp4 prop(e);
  meridian::astro::TemeState s;
  double t = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(prop.propagate(t, s));
    t += 1.0 / 60.0;  // one second
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Sgp4NearEarth);

BENCHMARK_MAIN();
