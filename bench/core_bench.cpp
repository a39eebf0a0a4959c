// Cost of the periodic paths: one servo core tick, and one sim tick (a 20 Hz period of plant at 2 kHz).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "astro/circular_orbit.hpp"
#include "astro/sgp4.hpp"
#include "closed_loop.hpp"
#include "estimator.hpp"
#include "pointing/pass_plan.hpp"
#include "pointing_core.hpp"
#include "time/loop_stats.hpp"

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

// A process's loop statistics summarised once a second with its window of 100000 samples full (after 83
// minutes at 20 Hz): by selection in the scratch LoopStats keeps, and, for comparison, as it was done
// until 2026-12-25, by sorting a fresh copy (800 kB allocated and freed every call).
static meridian::time::DurationSamples full_window() {
  meridian::time::DurationSamples s(100000);
  std::mt19937 rng(1);
  std::exponential_distribution<double> d(1e4);
  for (int i = 0; i < 100000; ++i) s.add(d(rng));
  return s;
}

static void BM_LoopSummaryFullWindow(benchmark::State& state) {
  const auto s = full_window();
  std::vector<double> scratch(s.capacity());
  for (auto _ : state) benchmark::DoNotOptimize(s.summary(scratch));
}
BENCHMARK(BM_LoopSummaryFullWindow);

static void BM_LoopSummaryFullWindowSortedCopy(benchmark::State& state) {
  const auto s = full_window();
  std::vector<double> kept(s.capacity());
  s.summary(kept);  // the samples, in some order
  for (auto _ : state) {
    std::vector<double> v(kept.begin(), kept.end());
    std::sort(v.begin(), v.end());
    benchmark::DoNotOptimize(v[v.size() / 2] + v[static_cast<std::size_t>(0.99 * (v.size() - 1) + 0.5)]);
  }
}
BENCHMARK(BM_LoopSummaryFullWindowSortedCopy);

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

// A resonant deep-space orbit (a 12 h Molniya of the verification set, SDP4 with irez 2) stepped at 1 s
// starting `days` after epoch: the resonance integration continues from where it is, so the cost per call
// does not grow with the distance from epoch. `/cold` restarts from epoch on every call (a fresh
// propagator each time), which is what every call cost before.
static const meridian::astro::ElementSet& molniya() {
  static const auto e = [] {
    for (const auto& s :
         meridian::astro::load_tle("/usr/lib/python3/dist-packages/sgp4/SGP4-VER.TLE", {false, true})) {
      const meridian::astro::Sgp4 p(s);
      if (p.init_error() == meridian::astro::Sgp4Error::kNone && p.resonance() == 2) return s;
    }
    throw std::runtime_error("no half-day resonant set in SGP4-VER.TLE");
  }();
  return e;
}
static void BM_Sgp4Resonant(benchmark::State& state) {
  const meridian::astro::Sgp4 prop(molniya());
  meridian::astro::TemeState s;
  double t = static_cast<double>(state.range(0)) * 1440.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(prop.propagate(t, s));
    t += 1.0 / 60.0;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Sgp4Resonant)->Arg(0)->Arg(7)->Arg(30);
static void BM_Sgp4ResonantCold(benchmark::State& state) {
  meridian::astro::TemeState s;
  const double t = static_cast<double>(state.range(0)) * 1440.0;
  for (auto _ : state) {
    const meridian::astro::Sgp4 prop(molniya());
    benchmark::DoNotOptimize(prop.propagate(t, s));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Sgp4ResonantCold)->Arg(0)->Arg(7)->Arg(30);

// The 1972 reference pass (160.9 km overhead) as a 1 s table on an AZEL mount: the whole plan (wrap,
// keyhole candidates, shaping, model) that the pointing service makes before AOS, and one tick of it.
static std::vector<meridian::pointing::TableRow> reference_rows() {
  meridian::astro::CircularOrbit o;
  o.cross_track_km = 5.0;
  o.tca = 0;
  std::vector<meridian::pointing::TableRow> rows;
  for (long long k = -300; k <= 300; ++k) {
    const auto p = meridian::astro::circular_look(o, k * 1'000'000'000LL);
    if (p.el_rad > 0.1) rows.push_back({p.tai, p.az_rad, p.el_rad});
  }
  return rows;
}

static void BM_PassPlanKeyhole(benchmark::State& state) {
  const auto st =
      meridian::config::load_station(std::string(MERIDIAN_SOURCE_DIR) + "/deploy/stations/sim34_azel.pbtxt");
  meridian::pointing::PointingCore core(meridian::pointing::PointingParams::from_station(st.station));
  const auto rows = reference_rows();
  for (auto _ : state) benchmark::DoNotOptimize(core.load("ref", rows, false, 0.0));
  state.counters["rows"] = static_cast<double>(rows.size());
}
BENCHMARK(BM_PassPlanKeyhole)->Unit(benchmark::kMillisecond);

static void BM_PointingTick(benchmark::State& state) {
  const auto st =
      meridian::config::load_station(std::string(MERIDIAN_SOURCE_DIR) + "/deploy/stations/sim34_azel.pbtxt");
  meridian::pointing::PointingCore core(meridian::pointing::PointingParams::from_station(st.station));
  const auto rows = reference_rows();
  core.load("ref", rows, false, 0.0);
  long long t = rows.front().tai;
  for (auto _ : state) {
    benchmark::DoNotOptimize(core.step(t));
    t += 50'000'000;
    if (t > rows.back().tai) t = rows.front().tai;
  }
}
BENCHMARK(BM_PointingTick);

// One tick of the predict-error estimator as meridian-augment runs it: propagate, one two-axis sample,
// the correction and its rate and 1-sigma for the servo.
static void BM_EstimatorTick(benchmark::State& state) {
  meridian::augment::PredictErrorEstimator est;
  meridian::augment::Geometry g;
  double t = -100;
  for (auto _ : state) {
    const double v = 0.0485 / (1 + (t / 20) * (t / 20));
    g.position_rad = {std::atan(t / 20), 0.001};
    g.velocity_rad_s = {v, 0.0};
    est.predict(0.05);
    benchmark::DoNotOptimize(est.update({v * 0.02 + 1e-4, -1.2e-3}, g));
    benchmark::DoNotOptimize(est.correction(g));
    benchmark::DoNotOptimize(est.correction_rate(g));
    benchmark::DoNotOptimize(est.correction_sigma(g));
    t = t > 100 ? -100 : t + 0.05;
  }
}
BENCHMARK(BM_EstimatorTick);

BENCHMARK_MAIN();
