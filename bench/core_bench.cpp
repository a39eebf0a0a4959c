// Cost of the periodic paths: one servo core tick, and one sim tick (a 20 Hz period of plant at 2 kHz).
#include <benchmark/benchmark.h>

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

BENCHMARK_MAIN();
