// Stars, radio sources, the Sun and the Moon as a station sees them: ICRS -> observed azimuth and
// elevation through ERFA (eraAtco13: precession-nutation, aberration, light deflection, diurnal effects,
// refraction from the weather; none when pressure is 0). UT1-UTC and polar motion are taken as zero (no
// IERS data offline: at most 0.9 s of rotation, 0.2 arcsec of pole). Pure.
#pragma once
#include "astro/env_predict.hpp"
#include "astro/topocentric.hpp"
#include "time/tai.hpp"

namespace meridian::astro {

struct Weather {
  double pressure_hpa = 0.0;  // 0: no refraction
  double temperature_c = 10.0;
  double relative_humidity = 0.5;
  double wavelength_um = 1.0e5;  // > 100 um: ERFA's radio refraction model
};

/// ICRS RA/Dec (rad) with proper motion (dRA/dt and dDec/dt, rad/year; epoch J2000) to observed az/el and
/// X/Y. Throws std::runtime_error if ERFA refuses the date. Range columns are zero.
PredictPoint star_look(double ra_rad, double dec_rad, double pmra_rad_yr, double pmdec_rad_yr,
                       const GeodeticSite& site, meridian::time::TaiNs tai, const Weather& weather = {});
/// The Sun and the Moon (ERFA eraEpv00 and eraMoon98), observed from the site; range in km from the site.
PredictPoint sun_look(const GeodeticSite& site, meridian::time::TaiNs tai, const Weather& weather = {});
PredictPoint moon_look(const GeodeticSite& site, meridian::time::TaiNs tai, const Weather& weather = {});

}  // namespace meridian::astro
