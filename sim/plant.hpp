// One axis of a hydraulic antenna drive: servo valve, hydraulic motor with leakage and compressibility,
// two-mass structure (first locked-rotor mode near 5 Hz), Coulomb and breakaway friction, brakes with a
// finite deceleration, end stops; tachometer and encoder as the hardware reads them. Pure: time passed in.
#pragma once
#include <cstdint>
#include <optional>
#include <random>
#include <string>

#include "config.pb.h"

namespace meridian::sim {

/// Hydraulic quantities of the 1972 report's section 2.9, gauge pressures in Pa, flows in m^3/s.
struct HydraulicReadings {
  double p1 = 0, p2 = 0, p3 = 0, p4 = 0, p5 = 0;
  double dp1 = 0, dp2 = 0;
  double q1 = 0, q2 = 0;
  double valve_current_ma = 0;
  double motor_dp = 0;  // P3 - P4
};

struct AxisState {
  double motor_angle_rad = 0;  // referred to the axis
  double motor_rate_rad_s = 0;
  double load_angle_rad = 0;  // the structure at the encoder: what the axis angle is
  double load_rate_rad_s = 0;
  double load_pressure_pa = 0;  // P3 - P4
  double valve_current_ma = 0;  // spool, after the valve's first-order lag
  double brake_level = 1;       // 0 released .. 1 fully applied
  bool stuck = true;            // static friction holds the motor
};

struct AxisLimitsDeg {
  double min_deg = -180, max_deg = 180;
  double switch_margin_deg = 1, stop_margin_deg = 2;
};

class PlantAxisModel {
 public:
  PlantAxisModel(const meridian::config::PlantAxis& p, const AxisLimitsDeg& limits, std::uint64_t seed);

  /// Places the axis at rest at angle_rad with brakes applied.
  void reset(double angle_rad);
  /// Integrates dt_s with valve command valve_ma and the brake asked released or not (RK4, one step).
  void step(double valve_ma, bool brake_release, double dt_s);

  const AxisState& state() const { return s_; }
  /// Sets the whole state (tests and scenario initial conditions).
  void set_state(const AxisState& s) { s_ = s; }
  HydraulicReadings hydraulics() const;
  /// Tachometer volts now (gain, ripple with motor angle, noise).
  double tach_v();
  /// Tachometer volts without noise (for bursts and tests).
  double tach_clean_v() const;
  /// Encoder angle, quantised to the encoder's bits.
  double encoder_rad() const;
  bool limit_pos() const;
  bool limit_neg() const;
  double synchro_rad() const;
  /// Stiffness that puts the locked-rotor mode at the configured frequency, N m/rad.
  double structure_stiffness() const { return k_s_; }
  const meridian::config::PlantAxis& params() const { return p_; }

  /// A fault: the PlantAxis field `parameter` (idl/config.proto) set to its nominal (station file) value
  /// times `factor`, or to `value`, within the field's declared range; or "encoder_stuck_bit" (value: the
  /// bit, 0 the least significant, stuck at 1; -1 frees it). Factor 1 undoes a fault. Returns what
  /// changed, e.g. "supply_pressure_pa 1.38e+07 -> 6.9e+06"; throws std::invalid_argument naming the
  /// parameter and why. The nominal values (the station file's) never change.
  std::string inject(const std::string& parameter, std::optional<double> factor, std::optional<double> value);

 private:
  void derive();  // the quantities computed from the parameters
  struct Deriv {
    double dtm, dwm, dtl, dwl, dpl, div, dbr;
  };
  Deriv derivative(const AxisState& x, double valve_cmd_ma, double brake_target) const;
  double supply_flow_estimate_ = 0;
  double return_flow_estimate_ = 0;

  meridian::config::PlantAxis p_;
  meridian::config::PlantAxis nominal_;
  int stuck_bit_ = -1;
  AxisLimitsDeg limits_;
  AxisState s_{};
  double k_s_ = 0, c_s_ = 0;
  double k_stop_ = 0;
  std::mt19937_64 rng_;
  std::normal_distribution<double> noise_{0.0, 1.0};
};

}  // namespace meridian::sim
