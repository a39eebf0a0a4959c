// The 1956 star-trajectory model.
#include "astro/star_trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <functional>

namespace meridian::astro {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

// Refines a maximum of f near x0 (bracket [lo, hi]) by golden-section search.
double refine_max(const std::function<double(double)>& f, double lo, double hi) {
  const double r = 0.5 * (std::sqrt(5.0) - 1.0);
  double a = lo, b = hi;
  double x1 = b - r * (b - a), x2 = a + r * (b - a);
  double f1 = f(x1), f2 = f(x2);
  for (int i = 0; i < 100 && b - a > 1e-12; ++i) {
    if (f1 < f2) {
      a = x1;
      x1 = x2;
      f1 = f2;
      x2 = a + r * (b - a);
      f2 = f(x2);
    } else {
      b = x2;
      x2 = x1;
      f2 = f1;
      x1 = b - r * (b - a);
      f1 = f(x1);
    }
  }
  return 0.5 * (a + b);
}

// Argmax of f over [lo, hi]: a dense scan, then golden-section refinement around the best sample.
double argmax(const std::function<double(double)>& f, double lo, double hi, int samples = 20000) {
  double best = lo, best_v = -INFINITY;
  for (int i = 0; i <= samples; ++i) {
    const double x = lo + (hi - lo) * i / samples;
    const double v = f(x);
    if (v > best_v) {
      best_v = v;
      best = x;
    }
  }
  const double step = (hi - lo) / samples;
  return refine_max(f, std::max(lo, best - step), std::min(hi, best + step));
}
}  // namespace

StarGeometry star_geometry(double phi, double delta) {
  return {std::cos(phi) * std::tan(delta), std::sin(phi), std::cos(phi - delta),
          2.0 * std::cos(phi) * std::cos(delta)};
}

double azimuth(const StarGeometry& g, double h) {
  const double az = std::atan2(-std::sin(h), g.a - g.b * std::cos(h));
  return az < 0 ? az + 2 * kPi : az;
}

double azimuth_rate_per_ha(const StarGeometry& g, double h) {
  const double m = g.a - g.b * std::cos(h);
  return (g.b - g.a * std::cos(h)) / (std::sin(h) * std::sin(h) + m * m);
}

double azimuth_accel_per_ha2(const StarGeometry& g, double h) {
  const double m = g.a - g.b * std::cos(h);
  const double p = g.b - g.a * std::cos(h);
  const double q = std::sin(h) * std::sin(h) + m * m;
  const double dp = g.a * std::sin(h);
  const double dq = 2 * std::sin(h) * std::cos(h) + 2 * m * g.b * std::sin(h);
  return (dp * q - p * dq) / (q * q);
}

double elevation(const StarGeometry& g, double h) {
  const double s = std::sin(h / 2);
  return std::asin(std::clamp(g.c - g.d * s * s, -1.0, 1.0));
}

double elevation_rate_per_ha(const StarGeometry& g, double h) {
  return -g.d * std::sin(h) / (2 * std::cos(elevation(g, h)));
}

double elevation_accel_per_ha2(const StarGeometry& g, double h) {
  const double el = elevation(g, h);
  const double ce = std::cos(el);
  return -g.d / (2 * ce * ce) * (ce * std::cos(h) + std::sin(h) * std::sin(el) * elevation_rate_per_ha(g, h));
}

StarDesign star_design(double latitude_deg, double declination_deg, double error_deg, double omega,
                       double motor_max_rate_rad_s) {
  StarDesign r;
  r.latitude_deg = latitude_deg;
  r.declination_deg = declination_deg;
  r.error_deg = error_deg;
  r.omega_rad_s = omega;
  const double phi = latitude_deg * kDeg, delta = declination_deg * kDeg;
  const StarGeometry g = star_geometry(phi, delta);
  r.geometry = g;
  // Eq. (15): sin^2(H/2) = (1 + tan phi tan delta) / 2 at the horizon.
  const double arg = (1.0 + std::tan(phi) * std::tan(delta)) / 2.0;
  if (arg <= 0.0) {
    r.rises = false;
    return r;
  }
  r.circumpolar = arg >= 1.0;
  const double hr = r.circumpolar ? kPi : 2.0 * std::asin(std::sqrt(arg));
  r.rise_hour_angle_deg = hr / kDeg;
  r.max_el_deg = 90.0 - std::abs(latitude_deg - declination_deg);
  r.through_zenith = std::abs(g.b - g.a) < 1e-12;
  // Eq. (9): the azimuth rate at transit.
  r.az_rate_at_transit_rad_s = r.through_zenith ? INFINITY : omega / (g.b - g.a);
  r.max_az_rate_rad_s = std::abs(r.az_rate_at_transit_rad_s);
  const double lo = -hr, hi = hr;
  auto abs_az_rate = [&](double h) { return std::abs(azimuth_rate_per_ha(g, h)) * omega; };
  const double h_rate = argmax(abs_az_rate, lo, hi);
  const double max_rate = std::max(abs_az_rate(h_rate), r.max_az_rate_rad_s);
  r.max_az_rate_rad_s = max_rate;
  r.max_az_rate_deg_min = max_rate / kDeg * 60.0;
  if (!r.through_zenith) {
    const double h_acc = argmax([&](double h) { return std::abs(azimuth_accel_per_ha2(g, h)); }, lo, hi);
    r.max_az_accel_deg_s2 = std::abs(azimuth_accel_per_ha2(g, h_acc)) * omega * omega / kDeg;
    r.max_az_accel_hour_angle_deg = h_acc / kDeg;
  }
  // Elevation: the rate peaks where eq. (24) holds; the acceleration's positive maximum is at the horizon
  // (eq. 28), its largest magnitude at transit. Kept a hair inside the horizon, where cos h -> 1 anyway.
  const double inner = hr * (1.0 - 1e-9);
  const double h_er = argmax([&](double h) { return std::abs(elevation_rate_per_ha(g, h)); }, -inner, 0.0);
  r.max_el_rate_deg_min = std::abs(elevation_rate_per_ha(g, h_er)) * omega / kDeg * 60.0;
  r.max_el_rate_hour_angle_deg = std::abs(h_er) / kDeg;
  r.max_el_rate_elevation_deg = elevation(g, h_er) / kDeg;
  const double h_ea = argmax([&](double h) { return elevation_accel_per_ha2(g, h); }, -inner, 0.0);
  r.max_el_accel_deg_min2 = elevation_accel_per_ha2(g, h_ea) * omega * omega / kDeg * 3600.0;
  r.max_el_accel_hour_angle_deg = std::abs(h_ea) / kDeg;
  const double h_ea_abs =
      argmax([&](double h) { return std::abs(elevation_accel_per_ha2(g, h)); }, -inner, 0.0);
  r.max_abs_el_accel_deg_min2 =
      std::abs(elevation_accel_per_ha2(g, h_ea_abs)) * omega * omega / kDeg * 3600.0;
  // Near-zero azimuth rate: below 1 % of the maximum, the floor of a 100:1 motor.
  r.motor_max_rate_rad_s = motor_max_rate_rad_s > 0 ? motor_max_rate_rad_s : max_rate;
  if (std::isfinite(r.motor_max_rate_rad_s) && r.motor_max_rate_rad_s > 0) {
    const int n = 20000;
    const double floor = 0.01 * r.motor_max_rate_rad_s;
    bool in = false;
    double start = 0, total = 0;
    for (int i = 0; i <= n; ++i) {
      const double h = lo + (hi - lo) * i / n;
      const bool below = abs_az_rate(h) < floor;
      if (below && !in) start = h;
      if ((!below || i == n) && in) {
        r.near_zero_rate.push_back({start / kDeg, h / kDeg});
        total += h - start;
      }
      in = below;
    }
    r.near_zero_fraction = total / (hi - lo);
  }
  // Eq. (30): omega_1 = max rate / allowed error.
  r.bandwidth_rad_s = max_rate / (error_deg * kDeg);
  return r;
}

}  // namespace meridian::astro
