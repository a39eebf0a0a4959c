// SGP4/SDP4 against the standard verification set (Vallado et al. 2006, SGP4-VER.TLE with its reference
// output tcppver.out, shipped by Debian's python3-sgp4): every case, deep space, resonances and the error
// cases included, within 1 m and 1 mm/s at every listed time. Measured: 762 rows, worst 0.12 mm and
// 5e-10 km/s.
#include "astro/sgp4.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

namespace ma = meridian::astro;

namespace {
const std::string kDir = "/usr/lib/python3/dist-packages/sgp4/";

struct RefRow {
  double t, r[3], v[3];
};

std::map<long, std::vector<RefRow>> reference() {
  std::map<long, std::vector<RefRow>> out;
  std::ifstream in(kDir + "tcppver.out");
  std::string line;
  long sat = -1;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    if (line.find("xx") != std::string::npos) {
      ls >> sat;
      out[sat];  // a satellite may have no rows (error at epoch)
      continue;
    }
    RefRow r{};
    if (ls >> r.t >> r.r[0] >> r.r[1] >> r.r[2] >> r.v[0] >> r.v[1] >> r.v[2]) out[sat].push_back(r);
  }
  return out;
}
}  // namespace

TEST(Sgp4, VerificationSet) {
  std::ifstream probe(kDir + "SGP4-VER.TLE");
  if (!probe) GTEST_SKIP() << "python3-sgp4's verification files are not installed";
  const auto sets = ma::load_tle(kDir + "SGP4-VER.TLE", ma::TleOptions{false, true});
  const auto ref = reference();
  int near_cases = 0, rows = 0, deep_cases = 0, error_cases = 0;
  double worst_r = 0, worst_v = 0;
  for (const auto& e : sets) {
    const ma::Sgp4 prop(e);
    const auto it = ref.find(e.norad);
    ASSERT_NE(it, ref.end()) << e.norad;
    ++(prop.deep_space() ? deep_cases : near_cases);
    {
      // 33334 (mean motion 1e-5 rev/day) fails at epoch; the reference driver then printed the previous
      // satellite's last state again, which is not a state of this one.
      ma::TemeState s0;
      const bool usable =
          prop.init_error() == ma::Sgp4Error::kNone || prop.init_error() == ma::Sgp4Error::kSubOrbital;
      if (!usable || prop.propagate(0.0, s0) != ma::Sgp4Error::kNone) {
        EXPECT_EQ(e.norad, 33334) << ma::sgp4_error_text(prop.init_error());
        ++error_cases;
        continue;
      }
    }
    for (const auto& r : it->second) {
      ma::TemeState s;
      const auto err = prop.propagate(r.t, s);
      ASSERT_TRUE(err == ma::Sgp4Error::kNone || err == ma::Sgp4Error::kDecayed)
          << e.norad << " t=" << r.t << ": " << ma::sgp4_error_text(err);
      for (int i = 0; i < 3; ++i) {
        worst_r = std::max(worst_r, std::abs(s.r_km[static_cast<std::size_t>(i)] - r.r[i]));
        worst_v = std::max(worst_v, std::abs(s.v_km_s[static_cast<std::size_t>(i)] - r.v[i]));
        EXPECT_NEAR(s.r_km[static_cast<std::size_t>(i)], r.r[i], 1e-3) << e.norad << " t=" << r.t;
        EXPECT_NEAR(s.v_km_s[static_cast<std::size_t>(i)], r.v[i], 1e-6) << e.norad << " t=" << r.t;
      }
      ++rows;
    }
    // Where the reference stops before the requested stop time, SGP4 stopped on an error: so must we.
    std::istringstream trail(e.trailing);
    double start = 0, stop = 0, step = 0;
    if ((trail >> start >> stop >> step) && !it->second.empty() && it->second.back().t + step < stop - 1e-6) {
      ma::TemeState s;
      EXPECT_NE(prop.propagate(it->second.back().t + step, s), ma::Sgp4Error::kNone)
          << e.norad << " should fail after " << it->second.back().t;
      ++error_cases;
    }
  }
  std::printf(
      "SGP4: %d near-Earth and %d deep-space element sets, %d reference rows; worst |dr| %.3e km, |dv| %.3e "
      "km/s\n",
      near_cases, deep_cases, rows, worst_r, worst_v);
  std::printf("SGP4: %d sets end on an error where the reference does\n", error_cases);
  EXPECT_EQ(near_cases + deep_cases, 33);
  EXPECT_EQ(deep_cases, 24);
}

TEST(Sgp4, ResonantOrbitsGiveTheSameStateWhateverTheOrderOfCalls) {
  // The resonance integration continues from the furthest point it has reached; that must not change a
  // single bit of any state: times in a scrambled order, backwards, on both sides of epoch and from several
  // threads at once give what a fresh propagator gives for each time alone.
  std::ifstream probe(kDir + "SGP4-VER.TLE");
  if (!probe) GTEST_SKIP() << "python3-sgp4's verification files are not installed";
  const auto sets = ma::load_tle(kDir + "SGP4-VER.TLE", ma::TleOptions{false, true});
  const std::vector<double> times = {43200.0, -1440.0, 10080.0, 720.0, 100.0, 30.0 * 1440, 29.5 * 1440,
                                     -7200.0, 7.0 * 1440 + 0.5, 0.0};
  int resonant = 0;
  for (const auto& e : sets) {
    const ma::Sgp4 shared(e);
    if (shared.init_error() != ma::Sgp4Error::kNone || shared.resonance() == 0) continue;
    ++resonant;
    std::vector<ma::TemeState> alone(times.size()), in_turn(times.size()), threaded(times.size());
    std::vector<ma::Sgp4Error> err(times.size());
    for (std::size_t i = 0; i < times.size(); ++i) err[i] = ma::Sgp4(e).propagate(times[i], alone[i]);
    for (std::size_t i = 0; i < times.size(); ++i) EXPECT_EQ(shared.propagate(times[i], in_turn[i]), err[i]);
    std::vector<std::thread> pool;
    for (std::size_t i = 0; i < times.size(); ++i)
      pool.emplace_back([&, i] { shared.propagate(times[i], threaded[i]); });
    for (auto& t : pool) t.join();
    for (std::size_t i = 0; i < times.size(); ++i) {
      if (err[i] != ma::Sgp4Error::kNone) continue;
      EXPECT_EQ(in_turn[i].r_km, alone[i].r_km) << e.norad << " t=" << times[i];
      EXPECT_EQ(in_turn[i].v_km_s, alone[i].v_km_s) << e.norad << " t=" << times[i];
      EXPECT_EQ(threaded[i].r_km, alone[i].r_km) << e.norad << " t=" << times[i];
    }
  }
  EXPECT_GE(resonant, 5);  // the verification set's 12 h and 24 h resonant cases
}
