// Rate, acceleration and position limiting with braking distance.
#include "control/shaper.hpp"

#include <algorithm>
#include <cmath>

namespace meridian::control {

void AxisShaper::reset(double position_rad, double velocity_rad_s) {
  last_ = AxisCommand{std::clamp(position_rad, limits_.min_rad, limits_.max_rad),
                      std::clamp(velocity_rad_s, -limits_.max_rate_rad_s, limits_.max_rate_rad_s), 0.0, false};
}

AxisCommand AxisShaper::step_position(double target_rad, double target_velocity_rad_s, double dt_s) {
  bool limited = false;
  double target = target_rad;
  if (target > limits_.max_rad || target < limits_.min_rad) {
    target = std::clamp(target, limits_.min_rad, limits_.max_rad);
    limited = true;
  }
  const double a = limits_.max_accel_rad_s2;
  // Predict where the target is after this tick, then ask for the velocity that closes the gap with
  // a deceleration the axis can give: v = v_target + sign(d) sqrt(2 a |d|), and no more than |d|/dt.
  const double d = target - last_.position_rad - target_velocity_rad_s * dt_s;
  const double closing = std::min(std::sqrt(2.0 * a * std::abs(d)), std::abs(d) / dt_s);
  const double desired = target_velocity_rad_s + std::copysign(closing, d);
  return advance(desired, dt_s, limited);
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
  // Braking distance: the velocity after this tick must still allow a stop inside the limits.
  const double room_up = std::max(0.0, limits_.max_rad - last_.position_rad);
  const double room_down = std::max(0.0, last_.position_rad - limits_.min_rad);
  const double v_up = std::min(std::sqrt(2.0 * a * room_up), room_up / dt_s);
  const double v_down = std::min(std::sqrt(2.0 * a * room_down), room_down / dt_s);
  if (v > v_up) {
    v = v_up;
    limited = true;
  }
  if (v < -v_down) {
    v = -v_down;
    limited = true;
  }
  // Acceleration limit; when braking for a limit it takes precedence over the limit above only as far
  // as the axis can physically decelerate, which the braking-distance rule already allowed for.
  const double dv_max = a * dt_s;
  const double dv = v - last_.velocity_rad_s;
  double v_new = v;
  if (std::abs(dv) > dv_max * (1.0 + 1e-9)) {
    v_new = last_.velocity_rad_s + std::copysign(dv_max, dv);
    limited = true;
  }
  double p = last_.position_rad + 0.5 * (last_.velocity_rad_s + v_new) * dt_s;
  if (p > limits_.max_rad) {
    p = limits_.max_rad;
    v_new = std::min(v_new, 0.0);
    limited = true;
  } else if (p < limits_.min_rad) {
    p = limits_.min_rad;
    v_new = std::max(v_new, 0.0);
    limited = true;
  }
  last_ = AxisCommand{p, v_new, (v_new - last_.velocity_rad_s) / dt_s, limited};
  return last_;
}

}  // namespace meridian::control
