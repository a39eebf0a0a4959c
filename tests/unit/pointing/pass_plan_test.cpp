// Pass planning: cable wrap, keyhole strategy, XY horizon keyholes, feasibility announcements.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "pointing/pass_plan.hpp"

namespace mp = meridian::pointing;
namespace {
constexpr double kDeg = M_PI / 180.0;
constexpr meridian::time::TaiNs kT0 = 1'800'000'000'000'000'000LL;

/// A great-circle pass culminating at el_max in azimuth az_c, crossed at `rate` rad/s, from horizon to
/// horizon (1 s samples).
std::vector<mp::Direction> great_circle(double az_c, double el_max, double rate) {
  const auto c = mp::direction_from_azel(az_c, el_max);
  const auto t = mp::direction_from_azel(az_c + M_PI / 2, 0.0);
  const double half = std::acos(0.0) / rate;  // quarter turn each side: horizon to horizon
  std::vector<mp::Direction> out;
  for (double s = -half; s <= half; s += 1.0) {
    const double th = rate * s;
    mp::Direction d{std::cos(th) * c.e + std::sin(th) * t.e, std::cos(th) * c.n + std::sin(th) * t.n,
                    std::cos(th) * c.u + std::sin(th) * t.u};
    if (d.u >= 0.05) out.push_back(d);
  }
  return out;
}

mp::MountConfig azel(double az_min, double az_max, double el_max, double rate_deg_s = 5, double acc = 5) {
  mp::MountConfig m;
  m.kind = mp::MountKind::kAzEl;
  m.limits[0] = {az_min * kDeg, az_max * kDeg, rate_deg_s * kDeg, acc * kDeg};
  m.limits[1] = {0.0, el_max * kDeg, rate_deg_s * kDeg, acc * kDeg};
  return m;
}

bool has(const mp::PassPlan& p, const std::string& code) {
  return std::any_of(p.events.begin(), p.events.end(),
                     [&](const mp::PlanEvent& e) { return code == mp::event_code_name(e.code); });
}

double max_step(const std::vector<double>& v) {
  double m = 0;
  for (std::size_t k = 1; k < v.size(); ++k) m = std::max(m, std::abs(v[k] - v[k - 1]));
  return m;
}
}  // namespace

TEST(PassPlan, LowPassIsFollowedExactly) {
  const auto dirs = great_circle(30 * kDeg, 40 * kDeg, 0.004);
  const auto p = mp::plan_pass(azel(-270, 270, 90), {}, "low", kT0, dirs, true, 0.0);
  EXPECT_EQ(p.strategy, mp::Strategy::kDirect);
  EXPECT_TRUE(p.feasible);
  EXPECT_LT(p.planned_error_max_rad, 1e-6);
  EXPECT_NEAR(p.max_el_rad, 40 * kDeg, 0.01);
  for (std::size_t k = 0; k < dirs.size(); k += 37) {
    const auto d =
        mp::direction_from_axes(mp::MountKind::kAzEl, p.axis[0].angle_rad[k], p.axis[1].angle_rad[k]);
    EXPECT_LT(mp::separation(d, dirs[k]), 1e-6);
  }
}

TEST(PassPlan, WrapSectorHoldsTheWholePassAndNeverUnwinds) {
  // Culminating due south: the azimuth runs through 180 deg, which a -180..180 reading would cut.
  const auto dirs = great_circle(180 * kDeg, 50 * kDeg, 0.004);
  const auto m = azel(-270, 270, 90);
  for (double now_deg : {0.0, 200.0, -200.0}) {
    const auto p = mp::plan_pass(m, {}, "south", kT0, dirs, true, now_deg * kDeg);
    const auto& az = p.axis[0].angle_rad;
    EXPECT_TRUE(p.feasible) << now_deg;
    EXPECT_TRUE(has(p, "WRAP"));
    EXPECT_LT(max_step(az), 2 * kDeg);  // continuous: no unwinding mid-pass
    EXPECT_GE(*std::min_element(az.begin(), az.end()), m.limits[0].min_rad);
    EXPECT_LE(*std::max_element(az.begin(), az.end()), m.limits[0].max_rad);
    // Of the sectors that hold the pass (through +180 or through -180), the one nearer the axis.
    if (now_deg < 0) {
      EXPECT_LT(az.front(), 0.0);
    }
    if (now_deg > 0) {
      EXPECT_GT(az.front(), 0.0);
    }
  }
}

TEST(PassPlan, WrapRangeTooSmallIsAnnounced) {
  const auto dirs = great_circle(180 * kDeg, 50 * kDeg, 0.004);
  const auto p = mp::plan_pass(azel(-60, 60, 90), {}, "south", kT0, dirs, true, 0.0);
  EXPECT_FALSE(p.feasible);
  EXPECT_TRUE(has(p, "WRAP_RANGE"));
}

TEST(PassPlan, ZenithKeyholeIsCrossedWithinTheLimitsAndAnnounced) {
  const auto dirs = great_circle(90 * kDeg, 89.5 * kDeg, 0.012);  // a LEO crossing 0.5 deg from the zenith
  const auto m = azel(-270, 270, 90);
  const auto p = mp::plan_pass(m, {}, "overhead", kT0, dirs, true, 0.0);
  EXPECT_EQ(p.strategy, mp::Strategy::kPassThrough);
  EXPECT_TRUE(has(p, "KEYHOLE"));
  EXPECT_TRUE(has(p, "RATE"));  // the unlimited azimuth would need far more than 5 deg/s
  // Before the pass the event names the culmination time; the plan stays within the rate limit...
  EXPECT_LE(max_step(p.axis[0].angle_rad), m.limits[0].max_rate_rad_s * 1.001);
  EXPECT_LE(max_step(p.axis[1].angle_rad), m.limits[1].max_rate_rad_s * 1.001);
  // ... and the error it accepts is what the geometry allows: the azimuth needs at least
  // T = pi / (0.9 * 5 deg/s) = 40 s for its half turn, centred on culmination, and while it turns the
  // antenna can be no further off than the target's distance from the zenith, which grows to
  // omega T / 2 = 0.24 rad by either end of the turn; it is never better than the 0.5 deg at culmination.
  const double slew_s = M_PI / (0.9 * m.limits[0].max_rate_rad_s);
  EXPECT_LT(p.planned_error_max_rad, 0.012 * slew_s / 2);
  EXPECT_GT(p.planned_error_max_rad, 0.5 * kDeg);
  for (const auto& e : p.events) {
    if (e.code == mp::EventCode::kKeyhole) {
      EXPECT_EQ(e.from, p.culmination);
    }
  }
}

TEST(PassPlan, OverTheTopMountFlipsWhenThatIsBetter) {
  // Nearly through the zenith (0.05 deg): over the top the azimuth barely moves.
  const auto dirs = great_circle(90 * kDeg, 89.95 * kDeg, 0.012);
  const auto flat = mp::plan_pass(azel(-270, 270, 90, 2, 2), {}, "o", kT0, dirs, true, 0.0);
  const auto over = mp::plan_pass(azel(-270, 270, 180, 2, 2), {}, "o", kT0, dirs, true, 0.0);
  EXPECT_EQ(over.strategy, mp::Strategy::kFlip);
  EXPECT_LT(over.planned_error_max_rad, flat.planned_error_max_rad);
  const auto& el = over.axis[1].angle_rad;
  EXPECT_GT(*std::max_element(el.begin(), el.end()), 90 * kDeg);  // through the zenith and over
}

TEST(PassPlan, XyHorizonKeyholeAndLimitsAreAnnounced) {
  mp::MountConfig m;
  m.kind = mp::MountKind::kXy;
  m.limits[0] = {-85 * kDeg, 85 * kDeg, 5 * kDeg, 10 * kDeg};
  m.limits[1] = {-85 * kDeg, 85 * kDeg, 5 * kDeg, 10 * kDeg};
  // Overhead east-west: X runs -90..90 and Y stays 0: smooth, within limits but for the ends.
  const auto ew = mp::plan_pass(m, {}, "ew", kT0, great_circle(0.0, 90 * kDeg, 0.004), true, 0.0);
  EXPECT_TRUE(has(ew, "LIMIT"));  // X beyond 85 near the horizon
  // A low pass across the north: the direction comes near the X axis, where X turns fast.
  const auto north = mp::plan_pass(m, {}, "north", kT0, great_circle(0.0, 6 * kDeg, 0.01), true, 0.0);
  EXPECT_TRUE(has(north, "RATE"));
  EXPECT_TRUE(has(north, "XY_KEYHOLE"));
  EXPECT_LE(max_step(north.axis[0].angle_rad), m.limits[0].max_rate_rad_s * 1.001);
}

TEST(PassPlan, ModelIsAppliedToTheDemand) {
  const auto dirs = great_circle(30 * kDeg, 40 * kDeg, 0.004);
  mp::PointingModel model;
  model.ia = 1e-3;
  const auto a = mp::plan_pass(azel(-270, 270, 90), {}, "x", kT0, dirs, true, 0.0);
  const auto b = mp::plan_pass(azel(-270, 270, 90), model, "x", kT0, dirs, true, 0.0);
  for (std::size_t k = 0; k < dirs.size(); k += 50)
    EXPECT_NEAR(b.axis[0].angle_rad[k] - a.axis[0].angle_rad[k], -1e-3, 1e-12);
}

TEST(PassPlan, ShortTableIsRefused) {
  const auto p = mp::plan_pass(azel(-270, 270, 90), {}, "x", kT0, {mp::Direction{}}, true, 0.0);
  EXPECT_FALSE(p.feasible);
  EXPECT_TRUE(has(p, "SHORT"));
}

TEST(PassPlan, SlowStarLikeTrackHasNoEndEffects) {
  // A star's pace (7e-5 rad/s): the plan must equal the track to the end samples.
  const auto dirs = great_circle(180 * kDeg, 80 * kDeg, 7e-5);
  std::vector<mp::Direction> part(dirs.begin() + static_cast<long>(dirs.size() / 2 - 500),
                                  dirs.begin() + static_cast<long>(dirs.size() / 2 + 500));
  const auto p = mp::plan_pass(azel(-270, 270, 88, 3, 6), {}, "star", kT0, part, true, 170 * kDeg);
  EXPECT_LT(p.planned_error_max_rad, 1e-7);
  EXPECT_FALSE(has(p, "LAG"));
}
