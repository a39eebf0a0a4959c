// Mount geometry, the pointing model's terms against their definitions, refraction.
#include <gtest/gtest.h>

#include <cmath>

#include "astro/env_predict.hpp"
#include "pointing/mount.hpp"

namespace mp = meridian::pointing;
namespace {
constexpr double kDeg = M_PI / 180.0;
constexpr double kArcsec = kDeg / 3600.0;
}  // namespace

TEST(Mount, XyRoundTripAndTheReportsDefinition) {
  for (double x = -85; x <= 85; x += 17) {
    for (double y = -85; y <= 85; y += 17) {
      const auto d = mp::direction_from_xy(x * kDeg, y * kDeg);
      EXPECT_NEAR(d.e * d.e + d.n * d.n + d.u * d.u, 1.0, 1e-15);
      const auto a = mp::axes_from_direction(mp::MountKind::kXy, d);
      EXPECT_NEAR(a[0], x * kDeg, 1e-12);
      EXPECT_NEAR(a[1], y * kDeg, 1e-12);
      // libs/astro's ENV conversion (X = atan(E/V), Y = atan(N/sqrt(E^2+V^2))) on the same vector.
      const auto l = meridian::astro::look_from_env(d.e * 1000, d.n * 1000, d.u * 1000);
      EXPECT_NEAR(l.x_rad, a[0], 1e-12);
      EXPECT_NEAR(l.y_rad, a[1], 1e-12);
      double az = 0, el = 0;
      mp::azel_from_direction(d, az, el);
      EXPECT_NEAR(std::remainder(az - l.az_rad, 2 * M_PI), 0.0, 1e-9);
      EXPECT_NEAR(el, l.el_rad, 1e-12);
    }
  }
}

TEST(Mount, AzElRoundTripWrapAndOverTheTop) {
  for (double az = -170; az <= 180; az += 35) {
    for (double el = 0; el <= 89; el += 11) {
      const auto d = mp::direction_from_azel(az * kDeg, el * kDeg);
      const auto a = mp::axes_from_direction(mp::MountKind::kAzEl, d, az * kDeg);
      EXPECT_NEAR(a[0], az * kDeg, 1e-12);
      EXPECT_NEAR(a[1], el * kDeg, 1e-12);
      // The wrap: the same direction a turn away when the axis is near +360.
      const auto w = mp::axes_from_direction(mp::MountKind::kAzEl, d, az * kDeg + 2 * M_PI + 0.3);
      EXPECT_NEAR(w[0], az * kDeg + 2 * M_PI, 1e-12);
      // The other branch points at the same direction with el beyond 90.
      const auto o = mp::axes_from_direction(mp::MountKind::kAzEl, d, 0.0, true);
      EXPECT_GE(o[1], 90 * kDeg);
      EXPECT_LT(mp::separation(mp::direction_from_axes(mp::MountKind::kAzEl, o[0], o[1]), d), 1e-12);
    }
  }
}

TEST(Mount, SeparationIsAccurateAtSmallAngles) {
  const auto a = mp::direction_from_azel(0.3, 0.7);
  const auto b = mp::direction_from_azel(0.3, 0.7 + 1e-9);
  EXPECT_NEAR(mp::separation(a, b), 1e-9, 1e-15);
}

TEST(PointingModel, EachTermAgainstItsDefinition) {
  const double v = 30 * kArcsec;
  const double a1 = 40 * kDeg, a2 = 60 * kDeg;
  auto delta = [&](mp::PointingModel m) {
    const auto r = mp::apply_model(m, {a1, a2});
    return std::array<double, 2>{r[0] - a1, r[1] - a2};
  };
  mp::PointingModel m;
  m = {};
  m.ia = v;
  EXPECT_NEAR(delta(m)[0], -v, 1e-15);  // index: a constant offset of axis 1
  EXPECT_NEAR(delta(m)[1], 0, 1e-15);
  m = {};
  m.ie = v;
  EXPECT_NEAR(delta(m)[1], v, 1e-15);
  m = {};
  m.ca = v;  // collimation: constant on the sky, sec(a2) on the axis
  EXPECT_NEAR(delta(m)[0], -v / std::cos(a2), 1e-15);
  EXPECT_NEAR(std::abs(delta(m)[0]) * std::cos(a2), v, 1e-15);
  m = {};
  m.npae = v;
  EXPECT_NEAR(delta(m)[0], -v * std::tan(a2), 1e-15);
  m = {};
  m.an = v;  // axis 1 tilted north: at a1 = 0 the whole tilt shows in a2, at a1 = 90 in a1 (tan a2)
  EXPECT_NEAR(mp::apply_model(m, {0.0, a2})[1] - a2, -v, 1e-15);
  EXPECT_NEAR(mp::apply_model(m, {0.0, a2})[0], 0.0, 1e-15);
  EXPECT_NEAR(mp::apply_model(m, {M_PI / 2, a2})[0] - M_PI / 2, -v * std::tan(a2), 1e-15);
  EXPECT_NEAR(mp::apply_model(m, {M_PI / 2, a2})[1] - a2, 0.0, 1e-15);
  m = {};
  m.aw = v;  // axis 1 tilted west: the same a quarter turn on
  EXPECT_NEAR(mp::apply_model(m, {M_PI / 2, a2})[1] - a2, v, 1e-15);
  EXPECT_NEAR(mp::apply_model(m, {0.0, a2})[0], -v * std::tan(a2), 1e-15);
  m = {};
  m.ecec = v;
  EXPECT_NEAR(delta(m)[1], v * std::cos(a2), 1e-15);
  EXPECT_NEAR(mp::apply_model(m, {a1, 0.0})[1], v, 1e-15);  // largest at the horizon
  m = {};
  m.tf = v;  // tube flexure: the demand sags less than the structure, so it is raised ... by -TF cos
  EXPECT_NEAR(delta(m)[1], -v * std::cos(a2), 1e-15);
  EXPECT_NEAR(mp::apply_model(m, {a1, M_PI / 2})[1] - M_PI / 2, 0.0, 1e-15);  // none at the zenith
}

TEST(PointingModel, InverseUndoesTheModel) {
  const mp::PointingModel m{20 * kArcsec, -15 * kArcsec, 8 * kArcsec,  5 * kArcsec,
                            12 * kArcsec, -9 * kArcsec,  30 * kArcsec, 10 * kArcsec};
  for (double a1 = -3; a1 <= 3; a1 += 0.7) {
    for (double a2 = 0.05; a2 < 1.45; a2 += 0.2) {
      const auto enc = mp::apply_model(m, {a1, a2});
      const auto back = mp::invert_model(m, enc);
      EXPECT_NEAR(back[0], a1, 1e-12);
      EXPECT_NEAR(back[1], a2, 1e-12);
    }
  }
}

TEST(Refraction, LiftsByATanZPlusBTan3Z) {
  const double A = 2.9e-4, B = -3.3e-7;  // about what ERFA's refco gives at sea level
  for (double el : {10.0, 30.0, 60.0, 89.0}) {
    const auto g = mp::direction_from_azel(1.0, el * kDeg);
    const auto r = mp::refract(g, A, B);
    double az = 0, e = 0;
    mp::azel_from_direction(r, az, e);
    const double tz = std::tan(M_PI / 2 - el * kDeg);
    EXPECT_NEAR(e - el * kDeg, A * tz + B * tz * tz * tz, 1e-12);
    EXPECT_NEAR(az, 1.0, 1e-12);
  }
}
