// ENV and X/Y predict messages, conversions and the five-point Lagrange interpolation.
#include "astro/env_predict.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

namespace meridian::astro {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr std::size_t kMaxVectors = 75;  // the 1972 report's limit for one pass

[[noreturn]] void fail(const std::string& name, int line, const std::string& field, const std::string& why) {
  throw PredictFileError(name + ":" + std::to_string(line) + ": " + field + ": " + why);
}

double number(const std::string& name, int line, const std::string& field, const std::string& text) {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    fail(name, line, field, "not a number: '" + text + "'");
  }
  if (used != text.size()) fail(name, line, field, "not a number: '" + text + "'");
  if (!std::isfinite(v)) fail(name, line, field, "not finite: '" + text + "'");
  return v;
}

// Shared reader of both formats: header lines "key value", then rows "utc c1 c2 [c3]".
struct Rows {
  std::string satellite;
  int spacing_min = 0;
  int spacing_line = 0;
  struct Row {
    int line;
    meridian::time::TaiNs tai;
    std::vector<double> v;
  };
  std::vector<Row> rows;
};

Rows read_rows(const std::string& name, const std::string& text, const std::vector<std::string>& columns) {
  Rows out;
  std::istringstream in(text);
  std::string raw;
  int line = 0;
  while (std::getline(in, raw)) {
    ++line;
    const auto hash = raw.find('#');
    const std::string body = raw.substr(0, hash);
    std::istringstream ls(body);
    std::vector<std::string> f;
    for (std::string w; ls >> w;) f.push_back(w);
    if (f.empty()) continue;
    if (f[0] == "satellite") {
      out.satellite = body.substr(body.find("satellite") + 9);
      out.satellite.erase(0, out.satellite.find_first_not_of(" \t"));
      out.satellite.erase(out.satellite.find_last_not_of(" \t\r") + 1);
      continue;
    }
    if (f[0] == "spacing_min") {
      if (f.size() != 2) fail(name, line, "spacing_min", "expects one whole number of minutes");
      const double s = number(name, line, "spacing_min", f[1]);
      if (s != std::floor(s) || s < 1 || s > 20)
        fail(name, line, "spacing_min", "must be a whole number of minutes from 1 to 20");
      out.spacing_min = static_cast<int>(s);
      out.spacing_line = line;
      continue;
    }
    if (f[0] == "utc") continue;  // the column header
    if (f.size() != columns.size() + 1) {
      fail(name, line, "row",
           "expects " + std::to_string(columns.size() + 1) + " columns (utc " + columns[0] + " ...), found " +
               std::to_string(f.size()));
    }
    Rows::Row r{line, 0, {}};
    try {
      r.tai = meridian::time::parse_iso_utc(f[0]);
    } catch (const std::exception& e) {
      fail(name, line, "utc", e.what());
    }
    for (std::size_t i = 0; i < columns.size(); ++i) r.v.push_back(number(name, line, columns[i], f[i + 1]));
    out.rows.push_back(r);
  }
  if (out.spacing_min == 0)
    fail(name, line, "spacing_min", "missing: the header must give the spacing in minutes");
  if (out.rows.size() < 5)
    fail(name, line, "rows", "at least five points are needed for the five-point interpolation");
  if (out.rows.size() > kMaxVectors)
    fail(name, out.rows[kMaxVectors].line, "rows", "more than 75 points in one pass");
  const meridian::time::TaiNs step =
      static_cast<meridian::time::TaiNs>(out.spacing_min) * 60 * meridian::time::kNsPerSecond;
  for (std::size_t i = 1; i < out.rows.size(); ++i) {
    if (out.rows[i].tai - out.rows[i - 1].tai != step) {
      fail(name, out.rows[i].line, "utc",
           "points must be exactly spacing_min = " + std::to_string(out.spacing_min) + " min apart");
    }
  }
  return out;
}
}  // namespace

EnvPredict parse_env(const std::string& name, const std::string& text) {
  const Rows r = read_rows(name, text, {"e_km", "n_km", "v_km"});
  EnvPredict p;
  p.satellite = r.satellite;
  p.spacing_min = r.spacing_min;
  for (const auto& row : r.rows) {
    const double range = std::sqrt(row.v[0] * row.v[0] + row.v[1] * row.v[1] + row.v[2] * row.v[2]);
    if (range > 1e6) fail(name, row.line, "e_km", "position beyond 1e6 km");
    if (range < 1e-3) fail(name, row.line, "e_km", "position at the station (zero range)");
    p.vectors.push_back({row.tai, row.v[0], row.v[1], row.v[2]});
  }
  return p;
}

EnvPredict load_env(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw PredictFileError(path + ":1: file: cannot open");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_env(path, ss.str());
}

XyAcquisition parse_xy(const std::string& name, const std::string& text) {
  const Rows r = read_rows(name, text, {"x_deg", "y_deg"});
  XyAcquisition p;
  p.satellite = r.satellite;
  p.spacing_min = r.spacing_min;
  for (const auto& row : r.rows) {
    if (std::abs(row.v[0]) > 90) fail(name, row.line, "x_deg", "must be within [-90, 90]");
    if (std::abs(row.v[1]) > 90) fail(name, row.line, "y_deg", "must be within [-90, 90]");
    p.points.push_back({row.tai, row.v[0] * kDeg, row.v[1] * kDeg});
  }
  return p;
}

Look look_from_env(double e, double n, double v) {
  Look l;
  l.x_rad = std::atan2(e, v);
  l.y_rad = std::atan2(n, std::sqrt(e * e + v * v));
  l.range_km = std::sqrt(e * e + n * n + v * v);
  l.az_rad = std::atan2(e, n);
  if (l.az_rad < 0) l.az_rad += 2 * kPi;
  l.el_rad = std::atan2(v, std::sqrt(e * e + n * n));
  return l;
}

Look look_from_xy(double x, double y) {
  const double n = std::sin(y), e = std::cos(y) * std::sin(x), v = std::cos(y) * std::cos(x);
  Look l = look_from_env(e, n, v);
  l.range_km = 0;
  return l;
}

std::array<double, 5> lagrange5_coefficients(const std::array<double, 5>& a) {
  return {a[2], a[0] / 12 - 2 * a[1] / 3 + 2 * a[3] / 3 - a[4] / 12,
          -a[0] / 24 + 2 * a[1] / 3 - 5 * a[2] / 4 + 2 * a[3] / 3 - a[4] / 24,
          -a[0] / 12 + a[1] / 6 - a[3] / 6 + a[4] / 12,
          a[0] / 24 - a[1] / 6 + a[2] / 4 - a[3] / 6 + a[4] / 24};
}

double lagrange5_value(const std::array<double, 5>& b, double t) {
  return b[0] + t * (b[1] + t * (b[2] + t * (b[3] + t * b[4])));
}

double lagrange5_derivative(const std::array<double, 5>& b, double t) {
  return b[1] + t * (2 * b[2] + t * (3 * b[3] + t * 4 * b[4]));
}

Resampled lagrange5_resample(const std::vector<double>& values, int spacing_min, meridian::time::TaiNs t0) {
  Resampled out;
  out.t0 = t0;
  const std::size_t n = values.size();
  if (n < 5 || spacing_min < 1) return out;
  const long span = 60L * spacing_min;  // seconds between points: 60 T_q values per window
  const long last = span * static_cast<long>(n - 1);
  out.value.reserve(static_cast<std::size_t>(last + 1));
  out.rate_per_s.reserve(static_cast<std::size_t>(last + 1));
  long centre = -1;
  std::array<double, 5> b{};
  for (long k = 0; k <= last; ++k) {
    // Window centred on point c serves n = 0 .. 60 T_q - 1, t = n / (60 T_q) - 1/2, about it; the first and
    // last windows also cover the two intervals at each end.
    long c = (k + span / 2) / span;
    c = std::clamp<long>(c, 2, static_cast<long>(n) - 3);
    if (c != centre) {
      centre = c;
      b = lagrange5_coefficients(
          {values[static_cast<std::size_t>(c - 2)], values[static_cast<std::size_t>(c - 1)],
           values[static_cast<std::size_t>(c)], values[static_cast<std::size_t>(c + 1)],
           values[static_cast<std::size_t>(c + 2)]});
    }
    const double t = static_cast<double>(k - c * span) / static_cast<double>(span);
    out.value.push_back(lagrange5_value(b, t));
    out.rate_per_s.push_back(lagrange5_derivative(b, t) / static_cast<double>(span));
  }
  return out;
}

std::vector<PredictPoint> predict_table_from_env(const EnvPredict& env, EnvInterpolation how) {
  const meridian::time::TaiNs t0 = env.vectors.empty() ? 0 : env.vectors.front().tai;
  const bool vector = how == EnvInterpolation::kVector;
  // Three columns interpolated alike: E, N, V (the vector) or X, Y, R (the report's angles and range).
  std::array<std::vector<double>, 3> col;
  for (const auto& p : env.vectors) {
    const Look l = look_from_env(p.e_km, p.n_km, p.v_km);
    const std::array<double, 3> c = vector ? std::array<double, 3>{p.e_km, p.n_km, p.v_km}
                                           : std::array<double, 3>{l.x_rad, l.y_rad, l.range_km};
    for (std::size_t i = 0; i < 3; ++i) col[i].push_back(c[i]);
  }
  std::array<Resampled, 3> rs;
  for (std::size_t i = 0; i < 3; ++i) rs[i] = lagrange5_resample(col[i], env.spacing_min, t0);
  std::vector<PredictPoint> out;
  out.reserve(rs[0].value.size());
  for (std::size_t k = 0; k < rs[0].value.size(); ++k) {
    const double a = rs[0].value[k], b = rs[1].value[k], c = rs[2].value[k];
    const meridian::time::TaiNs t = t0 + static_cast<meridian::time::TaiNs>(k) * meridian::time::kNsPerSecond;
    if (vector) {
      // Range rate from the vector's derivative: r . dr/dt / |r|.
      const Look l = look_from_env(a, b, c);
      const double dot = a * rs[0].rate_per_s[k] + b * rs[1].rate_per_s[k] + c * rs[2].rate_per_s[k];
      out.push_back(
          {t, l.az_rad, l.el_rad, l.x_rad, l.y_rad, l.range_km, l.range_km > 0 ? dot / l.range_km : 0.0});
    } else {
      const Look l = look_from_xy(a, b);
      out.push_back({t, l.az_rad, l.el_rad, a, b, c, rs[2].rate_per_s[k]});
    }
  }
  return out;
}

namespace {
/// Fifth difference of six consecutive values from i.
double fifth_difference(const std::vector<double>& a, std::size_t i) {
  return a[i + 5] - 5 * a[i + 4] + 10 * a[i + 3] - 10 * a[i + 2] + 5 * a[i + 1] - a[i];
}
constexpr double kLagrange5ErrorFactor = 1.40625 / 120.0;  // max |pi(t)| over |t| <= 1/2, over 5!

/// The angle interpolation's error from X and Y sequences (on the sky: X by cos Y).
double angles_error(const std::vector<double>& x, const std::vector<double>& y) {
  if (x.size() < 6) return std::nan("");
  double worst = 0;
  for (std::size_t i = 0; i + 5 < x.size(); ++i) {
    const double c = std::cos(y[i + 2]);
    worst = std::max(worst, std::hypot(c * fifth_difference(x, i), fifth_difference(y, i)));
  }
  return worst * kLagrange5ErrorFactor;
}
}  // namespace

double env_interpolation_error(const EnvPredict& env, EnvInterpolation how) {
  std::vector<double> a, b, c;
  for (const auto& p : env.vectors) {
    if (how == EnvInterpolation::kVector) {
      a.push_back(p.e_km);
      b.push_back(p.n_km);
      c.push_back(p.v_km);
    } else {
      const Look l = look_from_env(p.e_km, p.n_km, p.v_km);
      a.push_back(l.x_rad);
      b.push_back(l.y_rad);
    }
  }
  if (how == EnvInterpolation::kAngles) return angles_error(a, b);
  if (a.size() < 6) return std::nan("");
  double worst = 0;
  for (std::size_t i = 0; i + 5 < a.size(); ++i) {
    const auto& m = env.vectors[i + 2];
    const double range = std::sqrt(m.e_km * m.e_km + m.n_km * m.n_km + m.v_km * m.v_km);
    const double d = std::sqrt(std::pow(fifth_difference(a, i), 2) + std::pow(fifth_difference(b, i), 2) +
                               std::pow(fifth_difference(c, i), 2));
    worst = std::max(worst, d / range);  // a position error across the line of sight, over the range
  }
  return worst * kLagrange5ErrorFactor;
}

double xy_interpolation_error(const XyAcquisition& xy) {
  std::vector<double> x, y;
  for (const auto& p : xy.points) {
    x.push_back(p.x_rad);
    y.push_back(p.y_rad);
  }
  return angles_error(x, y);
}

std::vector<PredictPoint> predict_table_from_xy(const XyAcquisition& xy) {
  std::vector<double> x, y;
  for (const auto& p : xy.points) {
    x.push_back(p.x_rad);
    y.push_back(p.y_rad);
  }
  const meridian::time::TaiNs t0 = xy.points.empty() ? 0 : xy.points.front().tai;
  const Resampled xs = lagrange5_resample(x, xy.spacing_min, t0);
  const Resampled ys = lagrange5_resample(y, xy.spacing_min, t0);
  std::vector<PredictPoint> out;
  for (std::size_t k = 0; k < xs.value.size(); ++k) {
    const Look l = look_from_xy(xs.value[k], ys.value[k]);
    out.push_back({t0 + static_cast<meridian::time::TaiNs>(k) * meridian::time::kNsPerSecond, l.az_rad,
                   l.el_rad, xs.value[k], ys.value[k], 0, 0});
  }
  return out;
}

}  // namespace meridian::astro
