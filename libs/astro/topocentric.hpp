// From SGP4's TEME frame to a station's sky: TEME -> Earth-fixed through GMST (IAU 1982, as SGP4 is
// defined with; polar motion neglected), the station on WGS-84, topocentric East-North-Up, and the look
// angles (azimuth, elevation, X/Y), range and range rate. Pure.
#pragma once
#include <array>
#include <functional>
#include <vector>

#include "astro/env_predict.hpp"
#include "astro/sgp4.hpp"
#include "time/tai.hpp"

namespace meridian::astro {

struct GeodeticSite {
  double latitude_rad = 0, longitude_rad = 0, height_m = 0;
};

/// WGS-84 Earth-fixed position of the site, km (ERFA eraGd2gc).
std::array<double, 3> site_ecef_km(const GeodeticSite& site);

/// Julian date (UTC) of a TAI stamp.
double jd_utc_from_tai(meridian::time::TaiNs tai);

/// GMST (IAU 1982) in radians for a UT1 (here UTC) Julian date.
double gmst_rad(double jd_ut1);

/// TEME -> Earth-fixed (pseudo-Earth-fixed: no polar motion), position km and velocity km/s.
void teme_to_ecef(const TemeState& teme, double jd_ut1, std::array<double, 3>& r_km,
                  std::array<double, 3>& v_km_s);

/// Look angles and range of an Earth-fixed target (km, km/s) from a site.
PredictPoint look_from_ecef(const GeodeticSite& site, const std::array<double, 3>& r_km,
                            const std::array<double, 3>& v_km_s, meridian::time::TaiNs tai);

/// A satellite's predict at one time. Returns the SGP4 error (kNone when the point is valid).
Sgp4Error satellite_look(const Sgp4& sat, const GeodeticSite& site, meridian::time::TaiNs tai,
                         PredictPoint& out);

/// A pass above an elevation mask.
struct Pass {
  meridian::time::TaiNs aos = 0, tca = 0, los = 0;
  double max_el_rad = 0;
  bool aos_in_window = true, los_in_window = true;  // false when the window cut the pass
};

/// Passes of any target whose elevation el(t) is given, over [from, to]: a scan every `step`, crossings
/// refined to 1 ms by bisection, culmination by golden-section search.
std::vector<Pass> passes_of(const std::function<double(meridian::time::TaiNs)>& el,
                            meridian::time::TaiNs from, meridian::time::TaiNs to, double mask_rad,
                            meridian::time::TaiNs step);

/// Passes of a satellite over [from, to], found on a 10 s scan and refined to 1 ms by bisection.
std::vector<Pass> satellite_passes(const Sgp4& sat, const GeodeticSite& site, meridian::time::TaiNs from,
                                   meridian::time::TaiNs to, double mask_rad = 0.0);

}  // namespace meridian::astro
