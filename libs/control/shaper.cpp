// Rate, acceleration and position limiting with braking distance.
#include "control/shaper.hpp"

#include <algorithm>
#include <cmath>

namespace meridian::control {

void AxisShaper::reset(double position_rad, double velocity_rad_s) {
  last_ =
      AxisCommand{std::clamp(position_rad, limits_.min_rad, limits_.max_rad),
                  std::clamp(velocity_rad_s, -limits_.max_rate_rad_s, limits_.max_rate_rad_s), 0.0, false};
}

namespace {
// Largest speed from which a stop within `room` is possible when the speed changes by at most a*dt per
// tick and position advances by v*dt: v^2/(2a) + v dt/2 <= room, and never more than room/dt.
double braking_speed(double room, double a, double dt) {
  if (room <= 0.0) return 0.0;
  const double h = 0.5 * a * dt;
  return std::min(-h + std::sqrt(h * h + 2.0 * a * room), room / dt);
}
}  // namespace

AxisCommand AxisShaper::step_position(double target_rad, double target_velocity_rad_s, double dt_s) {
  bool limited = false;
  double target = target_rad;
  if (target > limits_.max_rad || target < limits_.min_rad) {
    target = std::clamp(target, limits_.min_rad, limits_.max_rad);
    limited = true;
  }
  // Gap between the target now and where the target's own velocity alone would take the command this
  // tick; close it as fast as a stop on it allows. Converged, the command moves at the target velocity.
  const double d = target - last_.position_rad - target_velocity_rad_s * dt_s;
  const double closing = braking_speed(std::abs(d), limits_.max_accel_rad_s2, dt_s);
  return advance(target_velocity_rad_s + std::copysign(closing, d), dt_s, limited);
}

AxisCommand AxisShaper::step_rate(double rate_rad_s, double dt_s) { return advance(rate_rad_s, dt_s, false); }

AxisCommand AxisShaper::advance(double desired_velocity, double dt_s, bool limited) {
  const double vmax = limits_.max_rate_rad_s;
  const double a = limits_.max_accel_rad_s2;
  double v = desired_velocity;
  if (std::abs(v) > vmax) {
    v = std::copysign(vmax, v);
    limited = true;
  }
  // Braking distance: after this tick the axis must still be able to stop inside the limits.
  const double v_up = braking_speed(limits_.max_rad - last_.position_rad, a, dt_s);
  const double v_down = braking_speed(last_.position_rad - limits_.min_rad, a, dt_s);
  if (v > v_up) {
    v = v_up;
    limited = true;
  }
  if (v < -v_down) {
    v = -v_down;
    limited = true;
  }
  // Acceleration limit.
  const double dv_max = a * dt_s;
  const double dv = v - last_.velocity_rad_s;
  if (std::abs(dv) > dv_max * (1.0 + 1e-9)) {
    v = last_.velocity_rad_s + std::copysign(dv_max, dv);
    limited = true;
  }
  double p = last_.position_rad + v * dt_s;
  if (p > limits_.max_rad) {
    p = limits_.max_rad;
    v = std::min(v, 0.0);
    limited = true;
  } else if (p < limits_.min_rad) {
    p = limits_.min_rad;
    v = std::max(v, 0.0);
    limited = true;
  }
  last_ = AxisCommand{p, v, (v - last_.velocity_rad_s) / dt_s, limited};
  return last_;
}

}  // namespace meridian::control
