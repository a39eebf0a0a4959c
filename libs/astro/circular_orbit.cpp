// Analytic circular pass.
#include "astro/circular_orbit.hpp"

#include <cmath>

#include "astro/env_predict.hpp"

namespace meridian::astro {

double circular_mean_motion(const CircularOrbit& o) {
  const double r = o.earth_radius_km + o.height_km;
  return std::sqrt(o.mu_km3_s2 / (r * r * r));
}

std::array<double, 3> circular_enu_km(const CircularOrbit& o, meridian::time::TaiNs t) {
  const double R = o.earth_radius_km, r = R + o.height_km;
  const double beta = o.cross_track_km / R;  // cross-track angle at the Earth's centre
  const double th = circular_mean_motion(o) * meridian::time::seconds(t - o.tca);
  // Unit vectors at the Earth's centre in the station's E, N, U axes: along track, to its right, up.
  const double te = std::sin(o.track_az_rad), tn = std::cos(o.track_az_rad);
  const double ce = std::cos(o.track_az_rad), cn = -std::sin(o.track_az_rad);
  // Closest approach direction u1 = sin(beta) c + cos(beta) up; position r (cos th u1 + sin th t).
  const double u1e = std::sin(beta) * ce, u1n = std::sin(beta) * cn, u1u = std::cos(beta);
  const double ct = std::cos(th), st = std::sin(th);
  return {r * (ct * u1e + st * te), r * (ct * u1n + st * tn), r * ct * u1u - R};
}

PredictPoint circular_look(const CircularOrbit& o, meridian::time::TaiNs t) {
  const auto p = circular_enu_km(o, t);
  const auto q = circular_enu_km(o, t + 1'000'000);  // 1 ms on, for the range rate
  const Look l = look_from_env(p[0], p[1], p[2]);
  const double r1 = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
  return {t, l.az_rad, l.el_rad, l.x_rad, l.y_rad, l.range_km, (r1 - l.range_km) / 1e-3};
}

}  // namespace meridian::astro
