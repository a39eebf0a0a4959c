// The 1956 NRL report's geometric model of a star tracked by an El-Az mount: azimuth and elevation as
// functions of hour angle, their rates and accelerations, rise and set, and the azimuth servo bandwidth
// the tracking error allows (eq. 30). Pure; angles in radians unless named _deg.
#pragma once
#include <vector>

namespace meridian::astro {

/// Sidereal rate of the Earth, rad/s (the 1956 report uses the solar 2 pi / 86400 = 7.272e-5).
constexpr double kSiderealRateRadS = 7.2921158553e-5;
constexpr double kSolarRateRadS = 2.0 * 3.14159265358979323846 / 86400.0;

/// The 1956 report's constants: A = cos(phi) tan(delta), B = sin(phi) (eq. 5), C = cos(phi - delta),
/// D = 2 cos(phi) cos(delta) (eq. 12).
struct StarGeometry {
  double a = 0, b = 0, c = 0, d = 0;
};
StarGeometry star_geometry(double latitude_rad, double declination_rad);

/// Azimuth from north through east, eq. (5) resolved to the right quadrant: tan(theta) = -sin H / (A - B cos
/// H).
double azimuth(const StarGeometry& g, double hour_angle_rad);
/// d(theta)/dH and d2(theta)/dH2 (multiply by omega, omega^2 for time derivatives); eqs. (7)-(10) in a
/// form without the 0/0 at transit.
double azimuth_rate_per_ha(const StarGeometry& g, double hour_angle_rad);
double azimuth_accel_per_ha2(const StarGeometry& g, double hour_angle_rad);
/// Elevation, eq. (12): sin h = C - D sin^2(H/2); and its derivatives per hour angle, eqs. (19), (20).
double elevation(const StarGeometry& g, double hour_angle_rad);
double elevation_rate_per_ha(const StarGeometry& g, double hour_angle_rad);
double elevation_accel_per_ha2(const StarGeometry& g, double hour_angle_rad);

struct HourAngleInterval {
  double from_deg = 0, to_deg = 0;
};

/// Everything `meridianctl design` reports. Rates per second or minute as named; hour angles in degrees,
/// negative before transit.
struct StarDesign {
  double latitude_deg = 0, declination_deg = 0, error_deg = 0, omega_rad_s = kSiderealRateRadS;
  StarGeometry geometry;
  bool rises = true;                    // false: never above the horizon
  bool circumpolar = false;             // true: never sets (rise_hour_angle_deg = 180)
  bool through_zenith = false;          // transit at the zenith: the azimuth rate is unbounded there
  double rise_hour_angle_deg = 0;       // eq. (15), positive
  double az_rate_at_transit_rad_s = 0;  // eq. (9), signed: negative when transit is north of the zenith
  double max_az_rate_rad_s = 0;         // its magnitude, the largest azimuth rate of the pass
  double max_az_rate_deg_min = 0;
  double max_az_accel_deg_s2 = 0;  // largest |d2 theta/dt2| above the horizon
  double max_az_accel_hour_angle_deg = 0;
  double max_el_deg = 0;           // at transit, 90 - |phi - delta|
  double max_el_rate_deg_min = 0;  // largest |dh/dt| above the horizon (eq. 24's solution)
  double max_el_rate_hour_angle_deg = 0;
  double max_el_rate_elevation_deg = 0;
  double max_el_accel_deg_min2 = 0;  // largest positive d2h/dt2 above the horizon (eq. 28: at the horizon)
  double max_el_accel_hour_angle_deg = 0;
  double max_abs_el_accel_deg_min2 = 0;  // largest |d2h/dt2| (at transit, decelerating)
  double motor_max_rate_rad_s = 0;       // the 100:1 motor's top speed: the star's own max rate unless given
  std::vector<HourAngleInterval> near_zero_rate;  // |az rate| below 1 % of the motor's top speed
  double near_zero_fraction = 0;                  // their share of the time above the horizon
  double bandwidth_rad_s = 0;                     // eq. (30): omega_1 = max |az rate| / error
};

/// The 1956 report as a tool. omega_rad_s: the stars' apparent rate (sidereal by default). motor_max_rate_rad_s:
/// the top speed the near-zero-rate regions are judged against (0: this star's maximum azimuth rate; the
/// report's items (c), (d) judge every star against a mount designed for the fastest one). Not for the
/// periodic path.
StarDesign star_design(double latitude_deg, double declination_deg, double error_deg,
                       double omega_rad_s = kSiderealRateRadS, double motor_max_rate_rad_s = 0.0);

}  // namespace meridian::astro
