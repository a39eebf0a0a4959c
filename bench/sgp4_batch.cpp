// SGP4/SDP4 throughput on a catalogue-sized batch: N element sets (the verification set's 33, repeated with
// their mean anomalies shifted so no two are alike) propagated over a day at 1 s; and the build time of
// one full pass table through the predict core. Prints one JSON object.
#include <CLI/CLI.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "astro/elements.hpp"
#include "astro/sgp4.hpp"
#include "node/cli.hpp"
#include "predict_core.hpp"

int main(int argc, char** argv) {
  CLI::App app{"sgp4_batch: SGP4/SDP4 throughput on N element sets over S seconds at 1 s (prints JSON)"};
  int sets_wanted = 2000, seconds = 86400;
  app.add_option("sets", sets_wanted, "element sets (the verification set's 33, shifted)")
      ->check(CLI::Range(1, 1000000));
  app.add_option("seconds", seconds, "seconds from epoch, one propagation each")
      ->check(CLI::Range(1, 100000000));
  if (const int rc = meridian::node::parse_command_line(app, argc, argv); rc >= 0) return rc;
  const auto base =
      meridian::astro::load_tle("/usr/lib/python3/dist-packages/sgp4/SGP4-VER.TLE", {false, true});
  std::vector<meridian::astro::Sgp4> sats;
  for (int i = 0; static_cast<int>(sats.size()) < sets_wanted; ++i) {
    auto e = base[static_cast<std::size_t>(i) % base.size()];
    e.mean_anomaly_deg = std::fmod(e.mean_anomaly_deg + 7.3 * i, 360.0);
    meridian::astro::Sgp4 s(e);
    if (s.init_error() == meridian::astro::Sgp4Error::kNone) sats.push_back(s);
    if (i > 100 * sets_wanted) break;
  }
  std::size_t deep = 0;
  for (const auto& s : sats) deep += s.deep_space();
  meridian::astro::TemeState st;
  double sink = 0;
  long long calls = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (const auto& s : sats) {
    for (int k = 0; k < seconds; ++k) {
      if (s.propagate(k / 60.0, st) == meridian::astro::Sgp4Error::kNone) sink += st.r_km[0];
      ++calls;
    }
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // One pass table: the ISS over 15 minutes at 1 s, through the predict core (SGP4 + TEME->topocentric).
  meridian::predict::Request r;
  r.kind = meridian::predict::TargetKind::kTle;
  r.text =
      "1 25544U 98067A   08264.51782528 -.00002182  00000-0 -11606-4 0  2927\n"
      "2 25544  51.6416 247.4627 0006703 130.5360 325.0288 15.72125391563537\n";
  r.from = meridian::time::parse_iso_utc("2008-09-21T00:21:00Z");
  r.to = r.from + 900 * meridian::time::kNsPerSecond;
  meridian::predict::Table table;
  const auto p0 = std::chrono::steady_clock::now();
  const int reps = 20;
  for (int i = 0; i < reps; ++i)
    meridian::predict::build_table(r, {39 * M_PI / 180, -76.8 * M_PI / 180, 50}, table);
  const double pass_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - p0).count() / reps;
  std::printf(
      "{\"element_sets\":%zu,\"deep_space_sets\":%zu,\"seconds_each\":%d,\"propagations\":%lld,\"wall_s\":%."
      "3f,"
      "\"propagations_per_s\":%.0f,\"pass_table_rows\":%zu,\"pass_table_build_ms\":%.3f,\"checksum\":%.3e}\n",
      sats.size(), deep, seconds, calls, wall, calls / wall, table.rows.size(), pass_s * 1e3, sink);
  return 0;
}
