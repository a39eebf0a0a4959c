// Observed places through ERFA, against independent, lower-precision computations.
#include "astro/sky.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace ma = meridian::astro;
namespace mt = meridian::time;

namespace {
constexpr double kDeg = M_PI / 180;

// The Astronomical Almanac's low-precision Sun (about 0.01 deg, 1950-2050): RA/Dec from the mean anomaly
// and ecliptic longitude, then the hour angle from GMST, then az/el by spherical trigonometry.
void almanac_sun(double jd, double lat, double lon, double& az, double& el) {
  const double n = jd - 2451545.0;
  const double L = std::fmod(280.460 + 0.9856474 * n, 360.0) * kDeg;
  const double g = std::fmod(357.528 + 0.9856003 * n, 360.0) * kDeg;
  const double lambda = L + (1.915 * std::sin(g) + 0.020 * std::sin(2 * g)) * kDeg;
  const double eps = (23.439 - 0.0000004 * n) * kDeg;
  const double ra = std::atan2(std::cos(eps) * std::sin(lambda), std::cos(lambda));
  const double dec = std::asin(std::sin(eps) * std::sin(lambda));
  const double gmst = std::fmod(280.46061837 + 360.98564736629 * n, 360.0) * kDeg;
  const double ha = gmst + lon - ra;
  el = std::asin(std::sin(lat) * std::sin(dec) + std::cos(lat) * std::cos(dec) * std::cos(ha));
  az = std::atan2(-std::cos(dec) * std::sin(ha),
                  std::sin(dec) * std::cos(lat) - std::cos(dec) * std::sin(lat) * std::cos(ha));
  if (az < 0) az += 2 * M_PI;
}
}  // namespace

TEST(Sky, SunAgainstTheAlmanacFormula) {
  const ma::GeodeticSite site{39 * kDeg, -76.8 * kDeg, 50};
  for (const char* when :
       {"2026-06-21T16:00:00Z", "2026-12-13T19:00:00Z", "2027-03-20T12:00:00Z", "2030-09-01T22:30:00Z"}) {
    const auto t = mt::parse_iso_utc(when);
    const auto p = ma::sun_look(site, t);
    double az = 0, el = 0;
    almanac_sun(ma::jd_utc_from_tai(t), site.latitude_rad, site.longitude_rad, az, el);
    EXPECT_NEAR(p.el_rad, el, 0.02 * kDeg) << when;
    EXPECT_NEAR(std::remainder(p.az_rad - az, 2 * M_PI), 0.0, 0.03 * kDeg / std::max(0.2, std::cos(el)))
        << when;
    EXPECT_NEAR(p.range_km, 1.496e8, 0.025e8) << when;
  }
}

TEST(Sky, StarTransitsAtNinetyMinusLatitudeMinusDeclination) {
  // The 1956 geometry: a star of declination delta culminates at 90 - |phi - delta|. ERFA's observed
  // place adds precession (about 0.35 deg in declination for 2026 vs J2000 at this RA), nutation and
  // aberration, all below 0.5 deg; refraction is off.
  const ma::GeodeticSite site{39 * kDeg, -76.8 * kDeg, 50};
  const double ra = 100 * kDeg, dec = 29 * kDeg;
  double best = -1;
  const auto t0 = mt::parse_iso_utc("2026-12-13T00:00:00Z");
  for (int m = 0; m < 24 * 60; m += 2)
    best = std::max(best, ma::star_look(ra, dec, 0, 0, site, t0 + m * 60 * mt::kNsPerSecond).el_rad);
  EXPECT_NEAR(best / kDeg, 80.0, 0.5);
  // Refraction lifts a low star: at 5 deg by about 0.16 deg in standard air (Bennett's formula).
  const auto low = ma::star_look(ra, dec, 0, 0, site, t0, {});
  ma::Weather air{1013.25, 10.0, 0.0, 0.55};
  const auto refracted = ma::star_look(ra, dec, 0, 0, site, t0, air);
  if (low.el_rad > 2 * kDeg && low.el_rad < 30 * kDeg) {
    const double h = low.el_rad / kDeg;
    const double bennett = 1.0 / std::tan((h + 7.31 / (h + 4.4)) * kDeg) / 60.0;
    EXPECT_NEAR((refracted.el_rad - low.el_rad) / kDeg, bennett, 0.2 * bennett);
  }
  EXPECT_GE(refracted.el_rad, low.el_rad);
}

TEST(Sky, MoonIsNearTheEarth) {
  const ma::GeodeticSite site{39 * kDeg, -76.8 * kDeg, 50};
  const auto p = ma::moon_look(site, mt::parse_iso_utc("2026-12-13T19:00:00Z"));
  EXPECT_GT(p.range_km, 350000);
  EXPECT_LT(p.range_km, 410000);
  EXPECT_GE(p.el_rad, -M_PI / 2);
  EXPECT_LE(p.el_rad, M_PI / 2);
}
