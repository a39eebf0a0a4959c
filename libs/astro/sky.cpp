// ERFA-based observed places.
#include "astro/sky.hpp"

#include <erfa.h>
#include <erfam.h>

#include <cmath>
#include <stdexcept>

namespace meridian::astro {

namespace {
constexpr double kAuKm = 149597870.7;

PredictPoint observe(double ra, double dec, double pmra, double pmdec, double px_arcsec,
                     const GeodeticSite& site, meridian::time::TaiNs tai, const Weather& w) {
  const double jd = jd_utc_from_tai(tai);
  double aob = 0, zob = 0, hob = 0, dob = 0, rob = 0, eo = 0;
  const int j =
      eraAtco13(ra, dec, pmra, pmdec, px_arcsec, 0.0, 2400000.5, jd - 2400000.5, 0.0, site.longitude_rad,
                site.latitude_rad, site.height_m, 0.0, 0.0, w.pressure_hpa, w.temperature_c,
                w.relative_humidity, w.wavelength_um, &aob, &zob, &hob, &dob, &rob, &eo);
  if (j < 0) throw std::runtime_error("ERFA eraAtco13 refused the date " + meridian::time::iso_utc(tai));
  const double el = M_PI / 2 - zob;
  const double e = std::cos(el) * std::sin(aob), n = std::cos(el) * std::cos(aob), u = std::sin(el);
  const Look l = look_from_env(e, n, u);
  PredictPoint p;
  p.tai = tai;
  p.az_rad = aob < 0 ? aob + 2 * M_PI : aob;
  p.el_rad = el;
  p.x_rad = l.x_rad;
  p.y_rad = l.y_rad;
  return p;
}

// Barycentric direction and distance (AU) of a body from its barycentric position.
PredictPoint body(const double pb[3], const GeodeticSite& site, meridian::time::TaiNs tai, const Weather& w) {
  double r = 0, u[3];
  eraPn(const_cast<double*>(pb), &r, u);
  double ra = 0, dec = 0;
  eraC2s(u, &ra, &dec);
  // Annual parallax of a body r AU from the barycentre: 1/r radians.
  PredictPoint p = observe(eraAnp(ra), dec, 0.0, 0.0, 1.0 / r * ERFA_DR2AS, site, tai, w);
  // Topocentric range from the site's barycentric position.
  const double jd_tt = 2400000.5 + (meridian::time::seconds(tai) + 32.184) / 86400.0 + 40587.0;
  double pvh[2][3], pvb[2][3];
  eraEpv00(jd_tt, 0.0, pvh, pvb);
  double site_gc[3];
  eraGd2gc(ERFA_WGS84, site.longitude_rad, site.latitude_rad, site.height_m, site_gc);
  // The site's offset from the geocentre matters for the Moon's range (up to 6378 km); rotate it roughly
  // with the Earth for the range only (the angles above are exact).
  const double d[3] = {pb[0] - pvb[0][0], pb[1] - pvb[0][1], pb[2] - pvb[0][2]};
  const double geo_km = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) * kAuKm;
  const double site_r_km =
      std::sqrt(site_gc[0] * site_gc[0] + site_gc[1] * site_gc[1] + site_gc[2] * site_gc[2]) / 1000.0;
  p.range_km =
      std::sqrt(geo_km * geo_km + site_r_km * site_r_km - 2 * geo_km * site_r_km * std::sin(p.el_rad));
  return p;
}
}  // namespace

PredictPoint star_look(double ra, double dec, double pmra, double pmdec, const GeodeticSite& site,
                       meridian::time::TaiNs tai, const Weather& w) {
  return observe(ra, dec, pmra, pmdec, 0.0, site, tai, w);
}

PredictPoint sun_look(const GeodeticSite& site, meridian::time::TaiNs tai, const Weather& w) {
  const double jd_tt = 2400000.5 + (meridian::time::seconds(tai) + 32.184) / 86400.0 + 40587.0;
  double pvh[2][3], pvb[2][3];
  eraEpv00(jd_tt, 0.0, pvh, pvb);
  // Sun barycentric = Earth barycentric - Earth heliocentric.
  const double sun[3] = {pvb[0][0] - pvh[0][0], pvb[0][1] - pvh[0][1], pvb[0][2] - pvh[0][2]};
  return body(sun, site, tai, w);
}

PredictPoint moon_look(const GeodeticSite& site, meridian::time::TaiNs tai, const Weather& w) {
  const double jd_tt = 2400000.5 + (meridian::time::seconds(tai) + 32.184) / 86400.0 + 40587.0;
  double pvh[2][3], pvb[2][3], pvm[2][3];
  eraEpv00(jd_tt, 0.0, pvh, pvb);
  eraMoon98(jd_tt, 0.0, pvm);  // geocentric, GCRS, AU
  const double moon[3] = {pvb[0][0] + pvm[0][0], pvb[0][1] + pvm[0][1], pvb[0][2] + pvm[0][2]};
  return body(moon, site, tai, w);
}

}  // namespace meridian::astro
