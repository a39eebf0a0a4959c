// Per-axis command shaper: the servo's position/rate command obeys software limits with braking
// distance, and rate and acceleration limits, in every mode.
#pragma once

namespace meridian::control {

/// Limits of one axis in the axis frame. Radians, rad/s, rad/s^2.
struct AxisLimitsRad {
  double min_rad = -1.0;
  double max_rad = 1.0;
  double max_rate_rad_s = 0.1;
  double max_accel_rad_s2 = 0.1;
};

/// Commanded motion of one axis this tick.
struct AxisCommand {
  double position_rad = 0.0;
  double velocity_rad_s = 0.0;
  double accel_rad_s2 = 0.0;
  bool limited = false;  // a position, rate or acceleration limit changed what was asked
};

/// Shapes targets into a command that never leaves [min, max] and never asks more than the rate and
/// acceleration limits: near a limit it brakes so that it stops at it (braking distance v^2/(2a)).
/// Safe in the periodic path.
class AxisShaper {
 public:
  AxisShaper() = default;
  explicit AxisShaper(const AxisLimitsRad& limits) : limits_(limits) {}

  /// Restart from a known position and velocity (mode change, enable): bumpless.
  void reset(double position_rad, double velocity_rad_s = 0.0);

  /// Move toward target_rad, arriving with velocity target_velocity_rad_s (a moving target: the
  /// feed-forward of a trajectory). dt in seconds.
  AxisCommand step_position(double target_rad, double target_velocity_rad_s, double dt_s);

  /// Follow a rate. dt in seconds.
  AxisCommand step_rate(double rate_rad_s, double dt_s);

  /// Stop as fast as the acceleration limit allows.
  AxisCommand step_stop(double dt_s) { return step_rate(0.0, dt_s); }

  const AxisCommand& last() const { return last_; }
  const AxisLimitsRad& limits() const { return limits_; }

 private:
  AxisCommand advance(double desired_velocity, double dt_s, bool limited);

  AxisLimitsRad limits_{};
  AxisCommand last_{};
};

}  // namespace meridian::control
