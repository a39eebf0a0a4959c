// The 1956 NRL report's Case 1 (phi 39, delta 49) and Case 2 (phi 39, delta 29), from its own equations.
// The 1956 report's numbers use the solar rate omega = 2 pi / 86400 = 7.272e-5 rad/s, so these tests do too;
// meridianctl design uses the sidereal rate by default (0.27 % faster).
#include "astro/star_trajectory.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace ma = meridian::astro;

namespace {
constexpr double kDeg = M_PI / 180;
const double kW = ma::kSolarRateRadS;
}  // namespace

TEST(StarTrajectory, ConstantsOfCase1AndCase2) {
  const auto c2 = ma::star_geometry(39 * kDeg, 29 * kDeg);
  EXPECT_NEAR(c2.a, 0.43078, 1e-5);
  EXPECT_NEAR(c2.b, 0.62932, 1e-5);
  EXPECT_NEAR(c2.c, 0.98481, 1e-5);
  EXPECT_NEAR(c2.d, 1.35942, 2e-5);  // the 1956 report multiplies rounded factors: 2 * 0.77715 * 0.87462
  const auto c1 = ma::star_geometry(39 * kDeg, 49 * kDeg);
  EXPECT_NEAR(c1.c, 0.98481, 1e-5);
  EXPECT_NEAR(c1.d, 1.01971, 2e-5);
}

TEST(StarTrajectory, MaximumAzimuthRateAtTransitEq9) {
  // Case 2: 7.272e-5 / 0.19854 = 3.663e-4 rad/s = 1.259 deg/min. The scan prints "0.3663 radian per
  // second"; it is 0.3663 milliradian per second, as the deg/min figure beside it shows.
  const auto d = ma::star_design(39, 29, 0.25, kW);
  EXPECT_NEAR(d.max_az_rate_rad_s, 0.3663e-3, 0.0001e-3);
  EXPECT_NEAR(d.max_az_rate_deg_min, 1.259, 0.001);
  // At transit the azimuth is 180 deg and eq. (8) meets eq. (9) in the limit.
  const auto g = ma::star_geometry(39 * kDeg, 29 * kDeg);
  EXPECT_NEAR(ma::azimuth(g, 0.0), M_PI, 1e-12);
  EXPECT_NEAR(ma::azimuth_rate_per_ha(g, 1e-6) * kW, d.max_az_rate_rad_s, 1e-12);
  EXPECT_DOUBLE_EQ(d.az_rate_at_transit_rad_s, d.max_az_rate_rad_s);
  // Case 1 (delta > phi): transit north of the zenith, the azimuth rate at transit is negative (eq. 9) and
  // is still the largest of the pass in magnitude (eq. 10 vanishes there).
  const auto d1 = ma::star_design(39, 49, 0.25, kW);
  EXPECT_NEAR(d1.az_rate_at_transit_rad_s,
              kW / (std::sin(39 * kDeg) - std::cos(39 * kDeg) * std::tan(49 * kDeg)), 1e-12);
  EXPECT_LT(d1.az_rate_at_transit_rad_s, 0);
  EXPECT_NEAR(d1.max_az_rate_rad_s, -d1.az_rate_at_transit_rad_s, 1e-12);
}

TEST(StarTrajectory, RiseAndSetHourAnglesEq15) {
  // +-158 deg 40 min (Case 1) and +-116 deg 40 min (Case 2), to the 1956 report's minute of arc.
  EXPECT_NEAR(ma::star_design(39, 49, 0.25, kW).rise_hour_angle_deg, 158 + 40 / 60.0, 1 / 60.0);
  EXPECT_NEAR(ma::star_design(39, 29, 0.25, kW).rise_hour_angle_deg, 116 + 40 / 60.0, 1 / 60.0);
  // The elevation there is zero by eq. (12).
  const auto g = ma::star_geometry(39 * kDeg, 29 * kDeg);
  EXPECT_NEAR(ma::elevation(g, ma::star_design(39, 29, 0.25, kW).rise_hour_angle_deg * kDeg), 0.0, 1e-9);
  EXPECT_TRUE(ma::star_design(39, 60, 0.25, kW).circumpolar);
  EXPECT_FALSE(ma::star_design(39, -60, 0.25, kW).rises);
}

TEST(StarTrajectory, AzimuthAccelerationNearTransit) {
  // The 1956 report estimates 4.28e-6 deg/s^2 from the slope of the rate between 5 and 10 deg of hour angle
  // ("in the vicinity of 7.5 deg"). The same slope from eq. (8) reproduces it; the true maximum of eq. (10)
  // is a little higher, 4.42e-6 deg/s^2 at 7.0 deg.
  const auto g = ma::star_geometry(39 * kDeg, 29 * kDeg);
  const double r5 = ma::azimuth_rate_per_ha(g, 5 * kDeg) * kW,
               r10 = ma::azimuth_rate_per_ha(g, 10 * kDeg) * kW;
  EXPECT_NEAR((r5 - r10) / (5 * kDeg / kW) / kDeg, 4.28e-6, 0.01e-6);
  const auto d = ma::star_design(39, 29, 0.25, kW);
  EXPECT_NEAR(d.max_az_accel_deg_s2, 4.415e-6, 0.005e-6);
  EXPECT_NEAR(std::abs(d.max_az_accel_hour_angle_deg), 7.0, 0.2);
  EXPECT_GT(d.max_az_accel_deg_s2, 4.28e-6);
  // The rate "at this time", 1.55e-2 deg/s, is the mean of the rates at 5 and 10 deg; at 7 deg eq. (8)
  // gives 1.60e-2.
  EXPECT_NEAR((r5 + r10) / 2 / kDeg, 1.55e-2, 0.005e-2);
  EXPECT_NEAR(ma::azimuth_rate_per_ha(g, 7 * kDeg) * kW / kDeg, 1.60e-2, 0.005e-2);
}

TEST(StarTrajectory, ElevationRateAndAccelerationEqs25To28) {
  // Case 2: max |dh/dt| = 0.1943 deg/min (eq. 27), at omega t ~ 47.15 deg where h ~ 50.23 deg (eqs. 25,
  // 26; the 1956 report solved eq. 24 by trial, the exact root is 46.8 deg, h = 50.4 deg).
  const auto d = ma::star_design(39, 29, 0.25, kW);
  EXPECT_NEAR(d.max_el_rate_deg_min, 0.1943, 0.0005);
  EXPECT_NEAR(d.max_el_rate_hour_angle_deg, 47.15, 0.5);
  EXPECT_NEAR(d.max_el_rate_elevation_deg, 50.23, 0.3);
  EXPECT_NEAR(d.max_el_deg, 80.0, 1e-12);
  // Eq. (28) at the horizon: -omega^2 cos(phi) cos(delta) cos(omega t). The 1956 report evaluates it with omega
  // in degrees per minute squared (1/16), which leaves a factor 180/pi in its 0.0297 (Case 1) and 0.01906
  // (Case 2) "degree per minute per minute": the right figures are 5.18e-4 and 3.33e-4 deg/min^2.
  const auto d1 = ma::star_design(39, 49, 0.25, kW);
  EXPECT_NEAR(d1.max_el_accel_deg_min2 * 180 / M_PI, 0.0297, 0.0001);
  EXPECT_NEAR(d.max_el_accel_deg_min2 * 180 / M_PI, 0.01906, 0.0001);
  EXPECT_NEAR(d.max_el_accel_hour_angle_deg, 116 + 40 / 60.0, 0.05);
  // The largest magnitude is the deceleration at transit, D omega^2 / (2 cos h_max).
  const double w = kW * 60;  // rad/min
  EXPECT_NEAR(d.max_abs_el_accel_deg_min2,
              ma::star_geometry(39 * kDeg, 29 * kDeg).d * w * w / (2 * std::cos(80 * kDeg)) / kDeg, 1e-7);
}

TEST(StarTrajectory, BandwidthEq30) {
  // omega_1 = 3.663e-4 / (0.25 deg in rad) = 0.084 rad/s; "a bandwidth of 0.1 radian per second is adequate".
  EXPECT_NEAR(ma::star_design(39, 29, 0.25, kW).bandwidth_rad_s, 0.084, 0.0005);
}

TEST(StarTrajectory, NearZeroRateRegions) {
  // (a) delta < phi: continuous azimuth rate, minimum at rise and set: no region below 1 % here.
  EXPECT_TRUE(ma::star_design(39, 29, 0.25, kW).near_zero_rate.empty());
  // (b) delta > phi: two regions of near-zero rate, symmetric about transit.
  const auto d1 = ma::star_design(39, 49, 0.25, kW);
  ASSERT_EQ(d1.near_zero_rate.size(), 2u);
  EXPECT_NEAR(d1.near_zero_rate[0].from_deg, -d1.near_zero_rate[1].to_deg, 0.05);
  // (c), (d): judged against one motor sized for the fastest star (Case 2's 3.663e-4 rad/s), the share of
  // near-zero rate grows with declination toward the pole, where it is all of the time.
  const double motor = ma::star_design(39, 29, 0.25, kW).max_az_rate_rad_s;
  ASSERT_GT(motor, 0);
  double prev = -1;
  for (double dec : {49.0, 60.0, 75.0, 89.5}) {
    const double f = ma::star_design(39, dec, 0.25, kW, motor).near_zero_fraction;
    EXPECT_GT(f, prev) << dec;
    prev = f;
  }
  EXPECT_GT(prev, 0.99);
}
