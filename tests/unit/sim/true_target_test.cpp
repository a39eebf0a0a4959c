// The simulated sky's true target moved to another scenario epoch (a real-time run fixes its time 0 once
// the station is up): a circular orbit's closest approach moves with the epoch, a star does not.
#include "truth/true_target.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "config/station.hpp"
#include "time/tai.hpp"

namespace {

namespace mt = meridian::time;

meridian::config::Station station() {
  return meridian::config::load_station(std::string(MERIDIAN_SOURCE_DIR) + "/deploy/stations/sim40.pbtxt")
      .station;
}

meridian::scenario::TruthSpec circular(const char* epoch) {
  meridian::scenario::TruthSpec s;
  s.set_epoch_utc(epoch);
  auto* c = s.mutable_target()->mutable_circular();
  c->set_height_km(160.9);
  c->set_track_az_deg(90);
  c->set_tca_s(45);
  return s;
}

/// The angle between two unit vectors (rad), precise for small angles.
double angle(const meridian::pointing::Direction& a, const meridian::pointing::Direction& b) {
  const double d = std::hypot(a.e - b.e, a.n - b.n, a.u - b.u);
  return 2 * std::asin(std::min(1.0, d / 2));
}

TEST(TrueTarget, ACircularOrbitMovedToANewEpochIsWhereItWasAtTheSameScenarioTime) {
  const auto st = station();
  meridian::truth::TrueTarget early(circular("2026-12-24T12:00:00Z"), st);
  const meridian::truth::TrueTarget late(circular("2026-12-24T12:00:37Z"), st);
  const mt::TaiNs e0 = mt::parse_iso_utc("2026-12-24T12:00:00Z"),
                  e1 = mt::parse_iso_utc("2026-12-24T12:00:37Z");
  EXPECT_EQ(early.epoch(), e0);
  early.set_epoch(e1);
  EXPECT_EQ(early.epoch(), e1);
  for (double s : {0.0, 30.0, 45.0, 60.0}) {
    meridian::pointing::Direction a, b;
    ASSERT_TRUE(early.direction(e1 + mt::nanoseconds(s), a));
    ASSERT_TRUE(late.direction(e1 + mt::nanoseconds(s), b));
    EXPECT_LT(angle(a, b), 1e-12) << s;
  }
  // At its closest approach (45 s after the new epoch) the pass is overhead: near the zenith.
  meridian::pointing::Direction z;
  ASSERT_TRUE(early.direction(e1 + mt::nanoseconds(45.0), z));
  EXPECT_GT(z.u, 0.999);
}

TEST(TrueTarget, AnEpochMoreThanADayAwayIsRefusedAndNothingMoves) {
  // A real-time start moves the epoch by seconds; a hostile or broken SIM_START (at_tai_ns far off, or
  // the extremes of its type) is refused with the reason, and the truth stays where it was.
  const auto st = station();
  meridian::truth::TrueTarget t(circular("2026-12-24T12:00:00Z"), st);
  const mt::TaiNs e0 = t.epoch(), day = 86400LL * 1'000'000'000LL;
  meridian::pointing::Direction before, after;
  ASSERT_TRUE(t.direction(e0 + mt::nanoseconds(45.0), before));
  for (const mt::TaiNs bad : {e0 + day + 1, e0 - day - 1, std::numeric_limits<mt::TaiNs>::max(),
                              std::numeric_limits<mt::TaiNs>::min(), mt::TaiNs{1}}) {
    try {
      t.set_epoch(bad);
      ADD_FAILURE() << "accepted " << bad;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("more than a day from the truth's epoch"), std::string::npos)
          << e.what();
    }
    EXPECT_EQ(t.epoch(), e0);
  }
  ASSERT_TRUE(t.direction(e0 + mt::nanoseconds(45.0), after));
  EXPECT_LT(angle(before, after), 1e-12);
  t.set_epoch(e0 + day);  // a day exactly: accepted
  EXPECT_EQ(t.epoch(), e0 + day);
}

TEST(TrueTarget, AStarIsInAbsoluteTimeAndStaysWhereItIsWhenTheEpochMoves) {
  const auto st = station();
  meridian::scenario::TruthSpec s;
  s.set_epoch_utc("2026-12-24T12:00:00Z");
  s.mutable_target()->set_ra_deg(222.67636);
  s.mutable_target()->set_dec_deg(74.15550);
  meridian::truth::TrueTarget star(s, st);
  const mt::TaiNs t = mt::parse_iso_utc("2026-12-24T12:10:00Z");
  meridian::pointing::Direction a, b;
  ASSERT_TRUE(star.direction(t, a));
  star.set_epoch(t);
  ASSERT_TRUE(star.direction(t, b));
  EXPECT_LT(angle(a, b), 1e-12);
}

}  // namespace
