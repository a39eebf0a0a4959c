// TEME -> Earth-fixed -> topocentric: checked by geometry that does not go through the same code.
#include "astro/topocentric.hpp"

#include <erfa.h>
#include <erfam.h>
#include <gtest/gtest.h>

#include <cmath>

namespace ma = meridian::astro;
namespace mt = meridian::time;

namespace {
const std::string kIss =
    "1 25544U 98067A   08264.51782528 -.00002182  00000-0 -11606-4 0  2927\n"
    "2 25544  51.6416 247.4627 0006703 130.5360 325.0288 15.72125391563537\n";
}

TEST(Topocentric, SatelliteIsAtTheZenithOfItsSubPoint) {
  // Put the site at the satellite's own geodetic sub-point (ERFA eraGc2gd, WGS-84): the satellite must be
  // at 90 deg elevation and at a range equal to its height above the ellipsoid.
  const ma::Sgp4 sat(ma::parse_tle("iss", kIss)[0]);
  for (double minutes : {0.0, 17.0, 45.5, 1440.0}) {
    const double jd = sat.epoch_jd_utc() + minutes / 1440.0;
    ma::TemeState st;
    ASSERT_EQ(sat.propagate(minutes, st), ma::Sgp4Error::kNone);
    std::array<double, 3> r{}, v{};
    ma::teme_to_ecef(st, jd, r, v);
    double xyz[3] = {r[0] * 1000, r[1] * 1000, r[2] * 1000}, lon = 0, lat = 0, h = 0;
    ASSERT_EQ(eraGc2gd(ERFA_WGS84, xyz, &lon, &lat, &h), 0);
    const mt::TaiNs tai = mt::tai_from_unix_utc((jd - 2440587.5) * 86400.0);
    const auto p = ma::look_from_ecef(ma::GeodeticSite{lat, lon, 0.0}, r, v, tai);
    EXPECT_NEAR(p.el_rad, M_PI / 2, 1e-9) << minutes;
    EXPECT_NEAR(p.range_km, h / 1000.0, 1e-6) << minutes;
    EXPECT_NEAR(p.x_rad, 0.0, 1e-9);
    EXPECT_NEAR(p.y_rad, 0.0, 1e-9);
    EXPECT_GT(h, 300e3);                          // the ISS's altitude
    EXPECT_LT(std::abs(lat), 51.7 * M_PI / 180);  // never beyond its inclination
  }
}

TEST(Topocentric, RangeRateIsTheDerivativeOfRange) {
  const ma::Sgp4 sat(ma::parse_tle("iss", kIss)[0]);
  const ma::GeodeticSite site{39 * M_PI / 180, -76.8 * M_PI / 180, 50};
  const mt::TaiNs t0 = mt::parse_iso_utc("2008-09-21T00:28:07Z");
  ma::PredictPoint a, b, c;
  ASSERT_EQ(ma::satellite_look(sat, site, t0 - mt::kNsPerSecond / 2, a), ma::Sgp4Error::kNone);
  ASSERT_EQ(ma::satellite_look(sat, site, t0, b), ma::Sgp4Error::kNone);
  ASSERT_EQ(ma::satellite_look(sat, site, t0 + mt::kNsPerSecond / 2, c), ma::Sgp4Error::kNone);
  EXPECT_NEAR(b.range_rate_km_s, c.range_km - a.range_km, 1e-4);
  // The GMST of J2000.0 (2000-01-01 12:00 UT1) is 280.46061837 deg (IAU 1982).
  EXPECT_NEAR(ma::gmst_rad(2451545.0) * 180 / M_PI, 280.46061837, 1e-6);
}

TEST(Topocentric, PassesRiseCulminateAndSet) {
  // Over a day the ISS passes a mid-latitude site several times; each pass rises through 0 deg at AOS, sets
  // at LOS, and its maximum is the largest elevation of a 1 s scan of the pass.
  const ma::Sgp4 sat(ma::parse_tle("iss", kIss)[0]);
  const ma::GeodeticSite site{39 * M_PI / 180, -76.8 * M_PI / 180, 50};
  const auto passes = ma::satellite_passes(sat, site, mt::parse_iso_utc("2008-09-20T12:00:00Z"),
                                           mt::parse_iso_utc("2008-09-21T12:00:00Z"));
  ASSERT_GE(passes.size(), 4u);
  for (const auto& p : passes) {
    ASSERT_LT(p.aos, p.tca);
    ASSERT_LT(p.tca, p.los);
    ma::PredictPoint at;
    ASSERT_EQ(ma::satellite_look(sat, site, p.aos, at), ma::Sgp4Error::kNone);
    EXPECT_NEAR(at.el_rad, 0.0, 1e-5);
    ASSERT_EQ(ma::satellite_look(sat, site, p.los, at), ma::Sgp4Error::kNone);
    EXPECT_NEAR(at.el_rad, 0.0, 1e-5);
    double scan = -1;
    for (auto t = p.aos; t <= p.los; t += mt::kNsPerSecond) {
      ma::satellite_look(sat, site, t, at);
      scan = std::max(scan, at.el_rad);
    }
    EXPECT_NEAR(p.max_el_rad, scan, 1e-5);
    EXPECT_GE(p.max_el_rad, scan - 1e-9);
    EXPECT_LT(mt::seconds(p.los - p.aos), 15 * 60.0);  // a LEO pass lasts minutes
  }
}
