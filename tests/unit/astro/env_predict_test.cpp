// ENV -> X/Y conversions and the 1972 report's five-point Lagrange interpolation (section 3.3).
#include "astro/env_predict.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <sstream>

namespace ma = meridian::astro;
namespace mt = meridian::time;

namespace {
constexpr double kDeg = M_PI / 180;

// A smooth, independent trajectory: a circular orbit of radius 26560 km (a GPS-like MEO), inclination
// 55 deg, seen from 39 N on a spherical Earth that turns at the sidereal rate. Returns ENV in km.
struct Orbit {
  double r_km = 26560.0, inc = 55 * kDeg, raan = 10 * kDeg, u0 = 0.3;
};

ma::EnvVector truth(double t_s, mt::TaiNs t0, const Orbit& o = {}) {
  const double r = o.r_km, mu = 398600.4418, re = 6378.137, we = 7.2921158553e-5;
  const double n = std::sqrt(mu / (r * r * r)), inc = o.inc, raan = o.raan, u = o.u0 + n * t_s;
  const double xi = r * (std::cos(raan) * std::cos(u) - std::sin(raan) * std::sin(u) * std::cos(inc));
  const double yi = r * (std::sin(raan) * std::cos(u) + std::cos(raan) * std::sin(u) * std::cos(inc));
  const double zi = r * std::sin(u) * std::sin(inc);
  const double th = we * t_s;  // Earth-fixed frame
  const double x = std::cos(th) * xi + std::sin(th) * yi, y = -std::sin(th) * xi + std::cos(th) * yi, z = zi;
  const double lat = 39 * kDeg, lon = -76.8 * kDeg;
  const double sx = re * std::cos(lat) * std::cos(lon), sy = re * std::cos(lat) * std::sin(lon),
               sz = re * std::sin(lat);
  const double dx = x - sx, dy = y - sy, dz = z - sz;
  const double e = -std::sin(lon) * dx + std::cos(lon) * dy;
  const double nn =
      -std::sin(lat) * std::cos(lon) * dx - std::sin(lat) * std::sin(lon) * dy + std::cos(lat) * dz;
  const double v =
      std::cos(lat) * std::cos(lon) * dx + std::cos(lat) * std::sin(lon) * dy + std::sin(lat) * dz;
  return {t0 + mt::nanoseconds(t_s), e, nn, v};
}

std::string env_text(int spacing_min, int count, mt::TaiNs t0, double start_s, const Orbit& o = {}) {
  std::string s = "# test pass\nsatellite MEO-TEST\nspacing_min " + std::to_string(spacing_min) +
                  "\nutc e_km n_km v_km\n";
  char line[256];
  for (int i = 0; i < count; ++i) {
    const auto v = truth(start_s + i * 60.0 * spacing_min, t0, o);
    std::snprintf(line, sizeof line, "%s %.6f %.6f %.6f\n", mt::iso_utc(v.tai).c_str(), v.e_km, v.n_km,
                  v.v_km);
    s += line;
  }
  return s;
}
}  // namespace

TEST(Lagrange5, CoefficientsMatchEquations3_6And3_7) {
  // Eq. (3.7): the polynomial of (3.8) passes through a0..a4 at t = -2..2; and it is eq. (3.6)'s Lagrange
  // form everywhere.
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-10, 10);
  for (int trial = 0; trial < 20; ++trial) {
    const std::array<double, 5> a{u(rng), u(rng), u(rng), u(rng), u(rng)};
    const auto b = ma::lagrange5_coefficients(a);
    for (int k = 0; k < 5; ++k)
      EXPECT_NEAR(ma::lagrange5_value(b, k - 2.0), a[static_cast<std::size_t>(k)], 1e-12);
    for (double t : {-1.7, -0.5, 0.13, 0.5, 1.9}) {
      const double eq36 = (t * t - 1) * t * (t - 2) * a[0] / 24 - (t - 1) * t * (t * t - 4) * a[1] / 6 +
                          (t * t - 1) * (t * t - 4) * a[2] / 4 - (t + 1) * t * (t * t - 4) * a[3] / 6 +
                          (t * t - 1) * t * (t + 2) * a[4] / 24;
      EXPECT_NEAR(ma::lagrange5_value(b, t), eq36, 1e-10);
      const double h = 1e-6;
      EXPECT_NEAR(ma::lagrange5_derivative(b, t),
                  (ma::lagrange5_value(b, t + h) - ma::lagrange5_value(b, t - h)) / (2 * h), 1e-6);
    }
  }
}

TEST(Lagrange5, SlidingWindowIsExactForQuartics) {
  // Any polynomial of degree <= 4 is reproduced exactly by every window, so the resampled series is the
  // polynomial itself at every second, the window changes included.
  auto f = [](double s) { return 1.0 + 2e-3 * s - 3e-6 * s * s + 1e-9 * s * s * s - 2e-13 * s * s * s * s; };
  std::vector<double> v;
  for (int i = 0; i < 9; ++i) v.push_back(f(i * 120.0));
  const auto r = ma::lagrange5_resample(v, 2, 0);
  ASSERT_EQ(r.value.size(), 8u * 120 + 1);
  for (std::size_t k = 0; k < r.value.size(); ++k)
    EXPECT_NEAR(r.value[k], f(static_cast<double>(k)), 1e-9) << k;
}

TEST(EnvPredict, ConversionsOfSection3_3) {
  const auto l = ma::look_from_env(100, 0, 100);
  EXPECT_NEAR(l.x_rad, 45 * kDeg, 1e-12);
  EXPECT_NEAR(l.y_rad, 0, 1e-12);
  EXPECT_NEAR(l.az_rad, 90 * kDeg, 1e-12);
  EXPECT_NEAR(l.el_rad, 45 * kDeg, 1e-12);
  EXPECT_NEAR(l.range_km, 100 * std::sqrt(2.0), 1e-9);
  const auto overhead = ma::look_from_env(0, 0, 160.9);
  EXPECT_NEAR(overhead.x_rad, 0, 1e-12);
  EXPECT_NEAR(overhead.y_rad, 0, 1e-12);
  EXPECT_NEAR(overhead.el_rad, 90 * kDeg, 1e-12);
  // North-west, low: X negative (west), Y positive (north).
  const auto nw = ma::look_from_env(-300, 400, 50);
  EXPECT_LT(nw.x_rad, 0);
  EXPECT_GT(nw.y_rad, 0);
  EXPECT_NEAR(nw.az_rad, std::atan2(-300, 400) + 2 * M_PI, 1e-12);
  // X/Y back to the direction.
  const auto back = ma::look_from_xy(nw.x_rad, nw.y_rad);
  EXPECT_NEAR(back.az_rad, nw.az_rad, 1e-12);
  EXPECT_NEAR(back.el_rad, nw.el_rad, 1e-12);
}

TEST(EnvPredict, InterpolationErrorPerSpacing) {
  // Vectors of a known smooth trajectory at 1, 5 and 20 min spacing, interpolated to 1 s (as vectors, the
  // default) and compared with the trajectory itself. Measured (printed below): worst X/Y error 1.9e-9 deg
  // at 1 min, 4.3e-7 deg at 5 min, 3.7e-4 deg at 20 min; range 0.7 mm, 14 cm, 157 m; range rate 4e-8,
  // 3e-6, 9e-4 km/s.
  const mt::TaiNs t0 = mt::parse_iso_utc("2026-06-01T00:00:00Z");
  struct Bound {
    int spacing;
    int count;
    double angle_deg;
    double range_km;
    double rate_km_s;
  };
  for (const Bound b :
       {Bound{1, 75, 1e-6, 1e-5, 1e-6}, Bound{5, 40, 2e-5, 2e-3, 1e-5}, Bound{20, 12, 5e-3, 0.2, 1e-3}}) {
    const double start = 13 * 3600.0;  // the pass from 13 h: elevation 19 to 82 deg, no horizon in the span
    const auto env = ma::parse_env("meo.env", env_text(b.spacing, b.count, t0, start));
    const auto table = ma::predict_table_from_env(env);
    ASSERT_EQ(table.size(), static_cast<std::size_t>(60 * b.spacing * (b.count - 1) + 1));
    double worst_angle = 0, worst_range = 0, worst_rate = 0;
    for (std::size_t k = 0; k < table.size(); ++k) {
      const auto v = truth(start + static_cast<double>(k), t0);
      const auto l = ma::look_from_env(v.e_km, v.n_km, v.v_km);
      worst_angle =
          std::max({worst_angle, std::abs(table[k].x_rad - l.x_rad), std::abs(table[k].y_rad - l.y_rad)});
      worst_range = std::max(worst_range, std::abs(table[k].range_km - l.range_km));
      const auto v2 = truth(start + static_cast<double>(k) + 0.5, t0),
                 v1 = truth(start + static_cast<double>(k) - 0.5, t0);
      const double rdot = ma::look_from_env(v2.e_km, v2.n_km, v2.v_km).range_km -
                          ma::look_from_env(v1.e_km, v1.n_km, v1.v_km).range_km;
      worst_rate = std::max(worst_rate, std::abs(table[k].range_rate_km_s - rdot));
    }
    std::printf(
        "ENV spacing %2d min: worst X/Y error %.3e deg, range %.3e km, range rate %.3e km/s over %zu s\n",
        b.spacing, worst_angle / kDeg, worst_range, worst_rate, table.size());
    RecordProperty("worst_angle_deg_" + std::to_string(b.spacing) + "min",
                   std::to_string(worst_angle / kDeg));
    EXPECT_LT(worst_angle / kDeg, b.angle_deg) << b.spacing;
    EXPECT_LT(worst_range, b.range_km) << b.spacing;
    EXPECT_LT(worst_rate, b.rate_km_s) << b.spacing;
    EXPECT_EQ(env.satellite, "MEO-TEST");
  }
}

TEST(EnvPredict, MalformedFilesNameFileLineAndField) {
  const mt::TaiNs t0 = mt::parse_iso_utc("2026-06-01T00:00:00Z");
  const std::string good = env_text(5, 8, t0, 0.0);
  auto refusal = [](const std::string& text) {
    try {
      ma::parse_env("p.env", text);
    } catch (const ma::PredictFileError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(refusal(good), "");
  auto replace_line = [&](int line, const std::string& with) {
    std::istringstream in(good);
    std::string out, l;
    for (int i = 1; std::getline(in, l); ++i) out += (i == line ? with : l) + "\n";
    return out;
  };
  EXPECT_NE(refusal(replace_line(3, "spacing_min 25"))
                .find("p.env:3: spacing_min: must be a whole number of minutes from 1 to 20"),
            std::string::npos);
  EXPECT_NE(refusal(replace_line(3, "spacing_min 2.5")).find("p.env:3: spacing_min"), std::string::npos);
  EXPECT_NE(refusal(replace_line(6, "2026-06-01T00:05:00.000Z 1.0 nan 2.0")).find("p.env:6: n_km: not"),
            std::string::npos);
  EXPECT_NE(
      refusal(replace_line(6, "2026-06-01T00:05:00.000Z 1.0 2.0")).find("p.env:6: row: expects 4 columns"),
      std::string::npos);
  EXPECT_NE(
      refusal(replace_line(7, "2026-06-01T00:11:00.000Z 1 2 3")).find("p.env:7: utc: points must be exactly"),
      std::string::npos);
  EXPECT_NE(refusal(replace_line(6, "2026-06-01X00:05:00.000Z 1 2 3")).find("p.env:6: utc:"),
            std::string::npos);
  EXPECT_NE(
      refusal(replace_line(6, "2026-06-01T00:05:00.000Z 1e7 2 3")).find("p.env:6: e_km: position beyond"),
      std::string::npos);
  EXPECT_NE(refusal(env_text(5, 4, t0, 0.0)).find("at least five points"), std::string::npos);
  EXPECT_NE(refusal(env_text(1, 76, t0, 0.0)).find("more than 75 points"), std::string::npos);
  EXPECT_NE(refusal("satellite X\n" + good.substr(good.find("utc"))).find("spacing_min: missing"),
            std::string::npos);
}

TEST(EnvPredict, XyAcquisitionMessage) {
  std::string text = "satellite USB\nspacing_min 1\n";
  for (int i = 0; i < 6; ++i)
    text += mt::iso_utc(mt::parse_iso_utc("2026-06-01T00:00:00Z") + i * 60 * mt::kNsPerSecond) + " " +
            std::to_string(-30.0 + 10 * i) + " " + std::to_string(5.0 - i) + "\n";
  const auto xy = ma::parse_xy("usb.xy", text);
  const auto table = ma::predict_table_from_xy(xy);
  ASSERT_EQ(table.size(), 5u * 60 + 1);
  EXPECT_NEAR(table[150].x_rad, (-30.0 + 10 * 2.5) * kDeg, 1e-9);  // linear data stays linear
  EXPECT_NEAR(table[150].y_rad, (5.0 - 2.5) * kDeg, 1e-9);
  EXPECT_NE(std::string([&] {
              try {
                ma::parse_xy(
                    "usb.xy",
                    "spacing_min 1\n2026-06-01T00:00:00Z 10 0\n2026-06-01T00:01:00Z 95 0\n"
                    "2026-06-01T00:02:00Z 10 0\n2026-06-01T00:03:00Z 10 0\n2026-06-01T00:04:00Z 10 0\n");
              } catch (const ma::PredictFileError& e) {
                return std::string(e.what());
              }
              return std::string();
            }())
                .find("usb.xy:3: x_deg"),
            std::string::npos);
}

TEST(EnvPredict, VectorInterpolationAgainstTheAnglesOnLeoMeoAndGeoPasses) {
  // The 1972 report interpolates X and Y; the same five-point formula on E, N and V, then converted, follows
  // the straight-ish path in space instead of its curved image in angles. Three orbit classes, each pass
  // sampled at 1, 5 and 20 min and interpolated to 1 s both ways, against the trajectory itself at every
  // second above 10 deg elevation (angle on the sky). The error estimated from the vectors alone (their
  // fifth differences) is checked against what was measured.
  const mt::TaiNs t0 = mt::parse_iso_utc("2026-06-01T00:00:00Z");
  struct Case {
    const char* name;
    Orbit orbit;
  };
  const double lon = -76.8 * kDeg;
  const Case cases[] = {{"LEO", {6778.0, 51.6 * kDeg, 40 * kDeg, 0.0}},
                        {"MEO", {}},
                        {"GEO", {42164.17, 0.05 * kDeg, 0.0, lon + 0.5 * kDeg}}};
  auto sky_angle = [](const ma::Look& a, const ma::Look& b) {
    // atan2(|a x b|, a . b): exact to rounding for small angles, where acos is not.
    const double ax = std::cos(a.el_rad) * std::sin(a.az_rad), ay = std::cos(a.el_rad) * std::cos(a.az_rad),
                 az = std::sin(a.el_rad);
    const double bx = std::cos(b.el_rad) * std::sin(b.az_rad), by = std::cos(b.el_rad) * std::cos(b.az_rad),
                 bz = std::sin(b.el_rad);
    const double cx = ay * bz - az * by, cy = az * bx - ax * bz, cz = ax * by - ay * bx;
    return std::atan2(std::sqrt(cx * cx + cy * cy + cz * cz), ax * bx + ay * by + az * bz);
  };
  for (const auto& c : cases) {
    // The first pass above 10 deg within two days, and its culmination.
    double rise = -1, culm = 0, best = -1;
    for (double t = 0; t < 2 * 86400; t += 10) {
      const auto v = truth(t, t0, c.orbit);
      const double el = ma::look_from_env(v.e_km, v.n_km, v.v_km).el_rad;
      if (el > 10 * kDeg) {
        if (rise < 0) rise = t;
        if (el > best) {
          best = el;
          culm = t;
        }
      } else if (rise >= 0) {
        break;
      }
    }
    ASSERT_GE(rise, 0) << c.name;
    for (int spacing : {1, 5, 20}) {
      // Centred on culmination, as many points as the pass takes (at least seven: the five the formula
      // needs and two for the error's estimate, vectors below the horizon included; at most the format's
      // 75; GEO: a two-hour stretch).
      const double pass_s = c.orbit.r_km > 40000 ? 7200 : 2 * (culm - rise);
      const int count = std::clamp(static_cast<int>(pass_s / (60.0 * spacing)) + 3, 7, 75);
      const double start = culm - 60.0 * spacing * (count - 1) / 2;
      const auto env = ma::parse_env("pass.env", env_text(spacing, count, t0, start, c.orbit));
      double worst[2] = {0, 0};
      double worst_all[2] = {0, 0};
      int n_above = 0;
      for (const auto how : {ma::EnvInterpolation::kVector, ma::EnvInterpolation::kAngles}) {
        const int h = how == ma::EnvInterpolation::kVector ? 0 : 1;
        const auto table = ma::predict_table_from_env(env, how);
        for (std::size_t k = 0; k < table.size(); ++k) {
          const auto v = truth(start + static_cast<double>(k), t0, c.orbit);
          const auto l = ma::look_from_env(v.e_km, v.n_km, v.v_km);
          ma::Look got;
          got.az_rad = table[k].az_rad;
          got.el_rad = table[k].el_rad;
          const double err = sky_angle(got, l);
          if (l.el_rad > 0) worst_all[h] = std::max(worst_all[h], err);
          if (l.el_rad < 10 * kDeg) continue;
          worst[h] = std::max(worst[h], err);
          if (h == 0) ++n_above;
          if (h == 0) {
            // Range and range rate from the vector.
            const auto v2 = truth(start + k + 0.05, t0, c.orbit), v1 = truth(start + k - 0.05, t0, c.orbit);
            const double rdot = (ma::look_from_env(v2.e_km, v2.n_km, v2.v_km).range_km -
                                 ma::look_from_env(v1.e_km, v1.n_km, v1.v_km).range_km) /
                                0.1;
            if (spacing == 1) {
              EXPECT_NEAR(table[k].range_km, l.range_km, 1e-3) << c.name;
              EXPECT_NEAR(table[k].range_rate_km_s, rdot, 1e-5) << c.name;
            }
          }
        }
      }
      const double est_v = ma::env_interpolation_error(env, ma::EnvInterpolation::kVector);
      const double est_a = ma::env_interpolation_error(env, ma::EnvInterpolation::kAngles);
      std::printf(
          "%s %2d min (%2d points, %4d s above 10 deg): vector %.2e deg (estimated %.2e), angles %.2e deg "
          "(estimated %.2e)\n",
          c.name, spacing, count, n_above, worst[0] / kDeg, est_v / kDeg, worst[1] / kDeg, est_a / kDeg);
      RecordProperty(std::string(c.name) + "_" + std::to_string(spacing) + "min_vector_deg",
                     std::to_string(worst[0] / kDeg));
      RecordProperty(std::string(c.name) + "_" + std::to_string(spacing) + "min_angles_deg",
                     std::to_string(worst[1] / kDeg));
      ASSERT_GT(n_above, 0);
      // The vector is never worse than the angles by more than rounding, and far better where it matters.
      EXPECT_LE(worst[0], worst[1] + 1e-9) << c.name << " " << spacing;
      // The estimate from the vectors alone is of the right size (within a factor of ten either way, or
      // both below a micro-degree), so that a warning for a coarse file means something.
      for (int h = 0; h < 2; ++h) {
        const double est = h == 0 ? est_v : est_a;
        if (worst_all[h] < 1e-6 * kDeg && est < 1e-6 * kDeg) continue;
        EXPECT_GT(est, 0.1 * worst_all[h]) << c.name << " " << spacing << (h ? " angles" : " vector");
        EXPECT_LT(est, 10 * worst_all[h] + 1e-6 * kDeg)
            << c.name << " " << spacing << (h ? " angles" : " vector");
      }
    }
  }
}
