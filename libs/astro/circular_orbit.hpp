// The 1972 report's reference target (section 4.2): a circular orbit of given height over a spherical,
// non-rotating Earth, passing the station at a given ground cross-track distance at a given time. Pure.
#pragma once
#include <array>

#include "astro/topocentric.hpp"
#include "time/tai.hpp"

namespace meridian::astro {

struct CircularOrbit {
  double height_km = 160.9;
  double cross_track_km = 0.0;      // ground distance of the track from the station (0: overhead)
  double track_az_rad = 0.0;        // direction of motion at closest approach, from north through east
  meridian::time::TaiNs tca = 0;    // time of closest approach
  double earth_radius_km = 6371.0;  // mean radius
  double mu_km3_s2 = 398600.4418;
};

/// Topocentric East, North, Up position (km) of the satellite at t.
std::array<double, 3> circular_enu_km(const CircularOrbit& orbit, meridian::time::TaiNs t);
/// Angular rate of the orbit (rad/s).
double circular_mean_motion(const CircularOrbit& orbit);
/// The look (az/el, X/Y, range, range rate) at t.
PredictPoint circular_look(const CircularOrbit& orbit, meridian::time::TaiNs t);

}  // namespace meridian::astro
