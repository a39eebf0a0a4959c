// TEME to topocentric look angles.
#include "astro/topocentric.hpp"

#include <erfa.h>
#include <erfam.h>

#include <cmath>

namespace meridian::astro {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kTwoPi = 2 * kPi;
constexpr double kOmegaEarth = 7.292115146706979e-5;  // rad/s, as SGP4's GMST rate
}  // namespace

std::array<double, 3> site_ecef_km(const GeodeticSite& s) {
  double xyz[3];
  eraGd2gc(ERFA_WGS84, s.longitude_rad, s.latitude_rad, s.height_m, xyz);
  return {xyz[0] / 1000.0, xyz[1] / 1000.0, xyz[2] / 1000.0};
}

double jd_utc_from_tai(meridian::time::TaiNs tai) {
  return meridian::time::unix_utc_from_tai(tai) / 86400.0 + 2440587.5;
}

double gmst_rad(double jd_ut1) {
  const double tut1 = (jd_ut1 - 2451545.0) / 36525.0;
  double t = -6.2e-6 * tut1 * tut1 * tut1 + 0.093104 * tut1 * tut1 +
             (876600.0 * 3600 + 8640184.812866) * tut1 + 67310.54841;
  t = std::fmod(t * kPi / 180.0 / 240.0, kTwoPi);
  return t < 0 ? t + kTwoPi : t;
}

void teme_to_ecef(const TemeState& teme, double jd_ut1, std::array<double, 3>& r, std::array<double, 3>& v) {
  const double g = gmst_rad(jd_ut1), c = std::cos(g), s = std::sin(g);
  r = {c * teme.r_km[0] + s * teme.r_km[1], -s * teme.r_km[0] + c * teme.r_km[1], teme.r_km[2]};
  // v_ecef = R v_teme - omega x r_ecef
  v = {c * teme.v_km_s[0] + s * teme.v_km_s[1] + kOmegaEarth * r[1],
       -s * teme.v_km_s[0] + c * teme.v_km_s[1] - kOmegaEarth * r[0], teme.v_km_s[2]};
}

PredictPoint look_from_ecef(const GeodeticSite& site, const std::array<double, 3>& r,
                            const std::array<double, 3>& v, meridian::time::TaiNs tai) {
  const auto st = site_ecef_km(site);
  const double dx = r[0] - st[0], dy = r[1] - st[1], dz = r[2] - st[2];
  const double sl = std::sin(site.latitude_rad), cl = std::cos(site.latitude_rad);
  const double so = std::sin(site.longitude_rad), co = std::cos(site.longitude_rad);
  const double e = -so * dx + co * dy;
  const double n = -sl * co * dx - sl * so * dy + cl * dz;
  const double u = cl * co * dx + cl * so * dy + sl * dz;
  const Look l = look_from_env(e, n, u);
  PredictPoint p;
  p.tai = tai;
  p.az_rad = l.az_rad;
  p.el_rad = l.el_rad;
  p.x_rad = l.x_rad;
  p.y_rad = l.y_rad;
  p.range_km = l.range_km;
  p.range_rate_km_s = (dx * v[0] + dy * v[1] + dz * v[2]) / l.range_km;  // the site is fixed in this frame
  return p;
}

Sgp4Error satellite_look(const Sgp4& sat, const GeodeticSite& site, meridian::time::TaiNs tai,
                         PredictPoint& out) {
  const double jd = jd_utc_from_tai(tai);
  TemeState st;
  const Sgp4Error err = sat.propagate((jd - sat.epoch_jd_utc()) * 1440.0, st);
  if (err != Sgp4Error::kNone && err != Sgp4Error::kDecayed) return err;
  std::array<double, 3> r{}, v{};
  teme_to_ecef(st, jd, r, v);
  out = look_from_ecef(site, r, v, tai);
  return err;
}

std::vector<Pass> satellite_passes(const Sgp4& sat, const GeodeticSite& site, meridian::time::TaiNs from,
                                   meridian::time::TaiNs to, double mask) {
  return passes_of(
      [&](meridian::time::TaiNs t) {
        PredictPoint p;
        return satellite_look(sat, site, t, p) == Sgp4Error::kNone ? p.el_rad : -kPi;
      },
      from, to, mask, 10 * meridian::time::kNsPerSecond);
}

std::vector<Pass> passes_of(const std::function<double(meridian::time::TaiNs)>& el,
                            meridian::time::TaiNs from, meridian::time::TaiNs to, double mask,
                            meridian::time::TaiNs step) {
  std::vector<Pass> out;
  auto crossing = [&](meridian::time::TaiNs a,
                      meridian::time::TaiNs b) {  // el(a) and el(b) on either side of the mask
    const bool rising = el(a) < mask;
    while (b - a > 1'000'000) {
      const meridian::time::TaiNs m = a + (b - a) / 2;
      ((el(m) < mask) == rising ? a : b) = m;
    }
    return a + (b - a) / 2;
  };
  bool up = el(from) >= mask;
  Pass cur;
  if (up) {
    cur.aos = from;
    cur.aos_in_window = false;
  }
  double best = up ? el(from) : -kPi;
  meridian::time::TaiNs best_t = from, prev = from;
  for (meridian::time::TaiNs t = from + step;; t += step) {
    if (t > to) t = to;
    const double e = el(t);
    if (!up && e >= mask) {
      up = true;
      cur = Pass{};
      cur.aos = crossing(prev, t);
      best = e;
      best_t = t;
    } else if (up && e > best) {
      best = e;
      best_t = t;
    }
    if (up && e < mask) {
      cur.los = crossing(prev, t);
      // Refine the culmination by golden-section search around the best sample.
      meridian::time::TaiNs a = std::max(cur.aos, best_t - step), b = std::min(cur.los, best_t + step);
      while (b - a > 1'000'000) {
        const meridian::time::TaiNs m1 = a + (b - a) / 3, m2 = b - (b - a) / 3;
        if (el(m1) < el(m2)) {
          a = m1;
        } else {
          b = m2;
        }
      }
      cur.tca = a + (b - a) / 2;
      cur.max_el_rad = el(cur.tca);
      out.push_back(cur);
      up = false;
    }
    prev = t;
    if (t >= to) break;
  }
  if (up) {
    cur.los = to;
    cur.los_in_window = false;
    cur.tca = best_t;
    cur.max_el_rad = best;
    out.push_back(cur);
  }
  return out;
}

}  // namespace meridian::astro
