// Mount geometry and pointing model.
#include "pointing/mount.hpp"

#include <algorithm>
#include <cmath>

namespace meridian::pointing {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kTwoPi = 2.0 * kPi;
}  // namespace

Direction direction_from_azel(double az, double el) {
  return {std::cos(el) * std::sin(az), std::cos(el) * std::cos(az), std::sin(el)};
}

void azel_from_direction(const Direction& d, double& az, double& el) {
  az = std::atan2(d.e, d.n);
  el = std::atan2(d.u, std::hypot(d.e, d.n));
}

Direction direction_from_xy(double x, double y) {
  return {std::cos(y) * std::sin(x), std::sin(y), std::cos(y) * std::cos(x)};
}

void xy_from_direction(const Direction& d, double& x, double& y) {
  x = std::atan2(d.e, d.u);
  y = std::atan2(d.n, std::hypot(d.e, d.u));
}

double separation(const Direction& a, const Direction& b) {
  // atan2(|a x b|, a.b): well conditioned at small angles, unlike acos.
  const double cx = a.n * b.u - a.u * b.n, cy = a.u * b.e - a.e * b.u, cz = a.e * b.n - a.n * b.e;
  return std::atan2(std::sqrt(cx * cx + cy * cy + cz * cz), a.e * b.e + a.n * b.n + a.u * b.u);
}

std::array<double, 2> axes_from_direction(MountKind kind, const Direction& d, double near, bool over) {
  std::array<double, 2> a{};
  if (kind == MountKind::kXy) {
    xy_from_direction(d, a[0], a[1]);
    return a;
  }
  azel_from_direction(d, a[0], a[1]);
  if (over) {
    a[0] += kPi;
    a[1] = kPi - a[1];
  }
  a[0] += kTwoPi * std::round((near - a[0]) / kTwoPi);
  return a;
}

Direction direction_from_axes(MountKind kind, double a1, double a2) {
  return kind == MountKind::kXy ? direction_from_xy(a1, a2) : direction_from_azel(a1, a2);
}

namespace {
std::array<double, 2> correction(const PointingModel& m, double a1, double a2) {
  const double c2 = std::cos(a2), t2 = std::tan(a2);
  const double s1 = std::sin(a1), c1 = std::cos(a1);
  return {-m.ia - m.ca / c2 - m.npae * t2 - m.an * s1 * t2 - m.aw * c1 * t2,
          m.ie - m.an * c1 + m.aw * s1 + (m.ecec - m.tf) * c2};
}
}  // namespace

std::array<double, 2> apply_model(const PointingModel& m, const std::array<double, 2>& t) {
  if (m.empty()) return t;
  const auto d = correction(m, t[0], t[1]);
  return {t[0] + d[0], t[1] + d[1]};
}

std::array<double, 2> invert_model(const PointingModel& m, const std::array<double, 2>& enc) {
  if (m.empty()) return enc;
  std::array<double, 2> t = enc;
  for (int i = 0; i < 50; ++i) {
    const auto d = correction(m, t[0], t[1]);
    const std::array<double, 2> next{enc[0] - d[0], enc[1] - d[1]};
    const double step = std::abs(next[0] - t[0]) + std::abs(next[1] - t[1]);
    t = next;
    if (step < 1e-14) break;
  }
  return t;
}

Direction refract(const Direction& g, double refa, double refb) {
  if (refa == 0.0 && refb == 0.0) return g;
  const double h = std::hypot(g.e, g.n);
  const double el = std::atan2(g.u, h);
  const double z = std::min(kPi / 2 - el, kPi / 2 - 3.0 * kPi / 180.0);
  const double tz = std::tan(z);
  const double dz = refa * tz + refb * tz * tz * tz;
  const double el_app = el + dz;
  const double az = std::atan2(g.e, g.n);
  return direction_from_azel(az, el_app);
}

}  // namespace meridian::pointing
