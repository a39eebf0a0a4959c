// The pointing service's core: pre-positioning before AOS, time and position biases, the encoder
// correction constant, the spiral on top of the track, refused tables.
#include "pointing_core.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "config/station.hpp"

namespace mp = meridian::pointing;
namespace {
constexpr double kDeg = M_PI / 180;
constexpr meridian::time::TaiNs kT0 = 1'800'000'000'000'000'000LL;
constexpr meridian::time::TaiNs kS = 1'000'000'000LL;

mp::PointingParams params() {
  const auto st =
      meridian::config::load_station(std::string(MERIDIAN_SOURCE_DIR) + "/deploy/stations/sim34_azel.pbtxt");
  auto p = mp::PointingParams::from_station(st.station);
  p.mount.refa_rad = p.mount.refb_rad = 0.0;  // geometric here
  return p;
}

/// A slow rising track: azimuth 100 deg + 0.01 deg/s, elevation 20 deg + 0.02 deg/s, for n seconds.
std::vector<mp::TableRow> rows(int n) {
  std::vector<mp::TableRow> r;
  for (int k = 0; k < n; ++k) r.push_back({kT0 + k * kS, (100 + 0.01 * k) * kDeg, (20 + 0.02 * k) * kDeg});
  return r;
}
}  // namespace

TEST(PointingCore, HoldsTheFirstPointBeforeAosAndTheLastAfterLos) {
  mp::PointingCore core(params());
  EXPECT_FALSE(core.step(kT0).valid);
  ASSERT_EQ(core.load("t", rows(100), true, 0.0), "");
  const auto before = core.step(kT0 - 60 * kS);
  EXPECT_TRUE(before.valid);
  EXPECT_FALSE(before.tracking);
  EXPECT_NEAR(before.axis[0].position_rad, 100 * kDeg, 1e-9);
  EXPECT_EQ(before.axis[0].velocity_rad_s, 0.0);
  const auto mid = core.step(kT0 + 50 * kS + kS / 2);
  EXPECT_TRUE(mid.tracking);
  EXPECT_NEAR(mid.axis[0].position_rad, (100 + 0.505) * kDeg, 1e-9);
  EXPECT_NEAR(mid.axis[1].velocity_rad_s, 0.02 * kDeg, 1e-9);
  const auto after = core.step(kT0 + 500 * kS);
  EXPECT_FALSE(after.tracking);
  EXPECT_NEAR(after.axis[1].position_rad, (20 + 0.02 * 99) * kDeg, 1e-9);
}

TEST(PointingCore, TimeBiasReadsThePredictLaterAndPositionBiasAdds) {
  mp::PointingCore core(params());
  ASSERT_EQ(core.load("t", rows(100), true, 0.0), "");
  const auto t = kT0 + 30 * kS;
  const double base = core.step(t).axis[1].position_rad;
  core.set_time_bias(2.0);  // the 1972 report's T_bias: X'_pn = X_p(n + T_bias)
  EXPECT_NEAR(core.step(t).axis[1].position_rad - base, 0.04 * kDeg, 1e-9);
  core.set_time_bias(0.0);
  core.set_position_bias(0.1 * kDeg, -0.2 * kDeg);
  const auto d = core.step(t);
  EXPECT_NEAR(d.axis[1].position_rad - base, -0.2 * kDeg, 1e-9);
}

TEST(PointingCore, EncoderCorrectionConstantShiftsTheCommand) {
  auto p = params();
  p.encoder_correction_rad = {0.01 * kDeg, -0.02 * kDeg};
  mp::PointingCore with(p), without(params());
  ASSERT_EQ(with.load("t", rows(50), true, 0.0), "");
  ASSERT_EQ(without.load("t", rows(50), true, 0.0), "");
  const auto t = kT0 + 10 * kS;
  EXPECT_NEAR(with.step(t).axis[0].position_rad - without.step(t).axis[0].position_rad, 0.01 * kDeg, 1e-12);
  EXPECT_NEAR(with.step(t).axis[1].position_rad - without.step(t).axis[1].position_rad, -0.02 * kDeg, 1e-12);
}

TEST(PointingCore, SpiralIsSuperimposedAndEndsByItself) {
  mp::PointingCore core(params());
  ASSERT_EQ(core.load("t", rows(400), true, 0.0), "");
  const auto t0 = kT0 + 10 * kS;
  ASSERT_EQ(core.start_scan(t0, 0.05 * kDeg, 0.5 * kDeg), "");
  const mp::SpiralScan ref(0.05 * kDeg, 0.5 * kDeg);
  mp::PointingCore plain(params());
  ASSERT_EQ(plain.load("t", rows(400), true, 0.0), "");
  for (double s : {1.0, 10.0, 40.0, 70.0}) {
    const auto t = t0 + static_cast<meridian::time::TaiNs>(s * 1e9);
    const auto d = core.step(t), b = plain.step(t);
    double x = 0, y = 0;
    ref.offset(s, x, y);
    EXPECT_TRUE(d.scanning);
    EXPECT_NEAR((d.axis[0].position_rad - b.axis[0].position_rad) * std::cos(b.axis[1].position_rad), x,
                1e-12);
    EXPECT_NEAR(d.axis[1].position_rad - b.axis[1].position_rad, y, 1e-12);
  }
  const auto end = core.step(t0 + static_cast<meridian::time::TaiNs>((ref.duration_s() + 1) * 1e9));
  EXPECT_FALSE(end.scanning);
  EXPECT_FALSE(core.scanning());
  EXPECT_NE(core.start_scan(t0, -1, 0.5), "");  // refused with a reason
}

TEST(PointingCore, BadTablesAreRefusedAndTheOldPlanStays) {
  mp::PointingCore core(params());
  ASSERT_EQ(core.load("good", rows(20), true, 0.0), "");
  auto bad = rows(20);
  bad[7].el_rad = NAN;
  EXPECT_NE(core.load("bad", bad, true, 0.0).find("row 7"), std::string::npos);
  auto gap = rows(20);
  gap[5].tai += kS / 2;
  EXPECT_NE(core.load("gap", gap, true, 0.0).find("not 1 s"), std::string::npos);
  EXPECT_NE(core.load("short", rows(1), true, 0.0), "");
  ASSERT_NE(core.plan(), nullptr);
  EXPECT_EQ(core.plan()->target, "good");
}

TEST(PointingCore, ATableWhollyBeforeNowIsRefusedAndThePlanInFlightStays) {
  mp::PointingCore core(params());
  ASSERT_EQ(core.load("first", rows(100), true, 0.0, kT0 - 10 * kS), "");
  // The same kind of table, but it ended a minute ago.
  const std::string why = core.load("old", rows(100), true, 0.0, kT0 + 160 * kS);
  EXPECT_NE(why.find("wholly before now"), std::string::npos) << why;
  ASSERT_NE(core.plan(), nullptr);
  EXPECT_EQ(core.plan()->target, "first");
  // Without a plan in flight, a refused table leaves none: no command to move for.
  mp::PointingCore empty(params());
  EXPECT_NE(empty.load("old", rows(100), true, 0.0, kT0 + 160 * kS), "");
  EXPECT_FALSE(empty.step(kT0 + 161 * kS).valid);
  // A table still running at now, or starting later, is flown.
  EXPECT_EQ(empty.load("late", rows(100), true, 0.0, kT0 + 50 * kS), "");
  EXPECT_EQ(empty.load("ahead", rows(100), true, 0.0, kT0 - 3600 * kS), "");
}

TEST(PointingCore, ATableEndingMidPassAnnouncesTheHoldAtItsEnd) {
  mp::PointingCore core(params());
  ASSERT_EQ(core.load("cut", rows(100), true, 0.0), "");  // ends at 22 deg elevation
  const auto* plan = core.plan();
  ASSERT_NE(plan, nullptr);
  bool announced = false;
  for (const auto& e : plan->events) {
    if (e.code != mp::EventCode::kEnd) continue;
    announced = true;
    EXPECT_EQ(e.from, kT0 + 99 * kS);
    EXPECT_NE(e.text.find("holds at the last point"), std::string::npos) << e.text;
  }
  EXPECT_TRUE(announced);
  const auto after = core.step(kT0 + 120 * kS);
  EXPECT_TRUE(after.valid);
  EXPECT_FALSE(after.tracking);
  EXPECT_EQ(after.axis[0].velocity_rad_s, 0.0);
  EXPECT_EQ(after.axis[1].velocity_rad_s, 0.0);
  // A table that sets below the mask ends without the announcement.
  std::vector<mp::TableRow> setting;
  for (int k = 0; k < 100; ++k) setting.push_back({kT0 + k * kS, 100 * kDeg, (20 - 0.2 * k) * kDeg});
  ASSERT_EQ(core.load("set", setting, true, 0.0), "");
  for (const auto& e : core.plan()->events) EXPECT_NE(e.code, mp::EventCode::kEnd) << e.text;
}
