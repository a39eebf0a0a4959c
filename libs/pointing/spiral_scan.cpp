// Spiral scan.
#include "pointing/spiral_scan.hpp"

#include <cmath>

#include "dds/fields.hpp"

namespace meridian::pointing {

namespace {
constexpr double kPi = 3.14159265358979323846;
}

SpiralScan::SpiralScan(double v, double r_max) {
  a_ = std::sqrt(2.0 / (5.0 * kPi)) * std::sqrt(v * r_max);
  w_ = std::sqrt(10.0 * kPi) * std::sqrt(v / r_max);
  z_max_ = 5.0 * kPi / w_;
}

void SpiralScan::offset(double t, double& x, double& y) const {
  if (!(t > 0.0) || t >= duration_s()) {
    x = y = 0.0;
    return;
  }
  const double z = std::sqrt(t);
  x = a_ * z * std::cos(w_ * z);
  y = a_ * z * std::sin(w_ * z);
}

void SpiralScan::rate(double t, double& vx, double& vy) const {
  if (!(t > 0.0) || t >= duration_s()) {
    vx = vy = 0.0;
    return;
  }
  const double z = std::sqrt(t), zdot = 0.5 / z;
  vx = a_ * zdot * (std::cos(w_ * z) - w_ * z * std::sin(w_ * z));
  vy = a_ * zdot * (std::sin(w_ * z) + w_ * z * std::cos(w_ * z));
}

std::string SpiralScan::check(double v, double r, const char* v_field, const char* r_field) {
  namespace fields = meridian::dds::fields;
  return fields::first_of(fields::outside(v_field, v, 0.0, kMaxVelocityRadS, "rad/s"),
                          fields::outside(r_field, r, 0.0, kMaxRadiusRad, "rad"));
}

}  // namespace meridian::pointing
