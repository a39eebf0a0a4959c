// Hydraulic axis plant.
#include "plant.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "config/station.hpp"

namespace meridian::sim {

namespace {
constexpr double kDeg = 0.017453292519943295;
constexpr int kTachRipplePerRev =
    36;  // ripple cycles per motor revolution referred to the axis (gear x poles)
double sgn(double v) { return (v > 0) - (v < 0); }
}  // namespace

PlantAxisModel::PlantAxisModel(const meridian::config::PlantAxis& p, const AxisLimitsDeg& limits,
                               std::uint64_t seed)
    : p_(p), nominal_(p), limits_(limits), rng_(seed) {
  derive();
  reset(0.0);
}

void PlantAxisModel::derive() {
  const double w = 2.0 * M_PI * p_.locked_rotor_hz();
  k_s_ = p_.load_inertia_kg_m2() * w * w;
  c_s_ = 2.0 * p_.structure_damping() * std::sqrt(k_s_ * p_.load_inertia_kg_m2());
  k_stop_ = 20.0 * k_s_;
}

std::string PlantAxisModel::inject(const std::string& parameter, std::optional<double> factor,
                                   std::optional<double> value) {
  if (factor.has_value() == value.has_value())
    throw std::invalid_argument(parameter + ": give a factor or a value, not both or neither");
  if (factor && !(std::isfinite(*factor) && *factor >= 0))
    throw std::invalid_argument(parameter + ": factor must be a finite number >= 0");
  if (parameter == "encoder_stuck_bit") {
    const double bits = p_.encoder_bits();
    const double b = value ? *value : (*factor == 1.0 ? -1.0 : std::nan(""));
    if (!(b == -1.0 || (b >= 0 && b < bits && b == std::floor(b))))
      throw std::invalid_argument("encoder_stuck_bit: value is a bit from 0 to " +
                                  std::to_string(p_.encoder_bits() - 1) + ", or -1 (factor 1) to free it");
    const int was = stuck_bit_;
    stuck_bit_ = static_cast<int>(b);
    return "encoder_stuck_bit " + std::to_string(was) + " -> " + std::to_string(stuck_bit_);
  }
  const auto* fd = meridian::config::PlantAxis::descriptor()->FindFieldByName(parameter);
  if (!fd || fd->cpp_type() != google::protobuf::FieldDescriptor::CPPTYPE_DOUBLE || fd->is_repeated())
    throw std::invalid_argument(
        "'" + parameter + "' is not a fault: a plant.axis number of the station file, or encoder_stuck_bit");
  const auto* r = p_.GetReflection();
  const double nominal = nominal_.GetReflection()->GetDouble(nominal_, fd);
  const double was = r->GetDouble(p_, fd);
  const double now = factor ? nominal * *factor : *value;
  if (const auto why = meridian::config::range_violation(fd, now); !why.empty())
    throw std::invalid_argument(parameter + " " + why);
  r->SetDouble(&p_, fd, now);
  derive();
  char text[160];
  std::snprintf(text, sizeof text, "%s %.4g -> %.4g (nominal %.4g)", parameter.c_str(), was, now, nominal);
  return text;
}

void PlantAxisModel::reset(double angle_rad) {
  s_ = AxisState{};
  s_.motor_angle_rad = angle_rad;
  s_.load_angle_rad = angle_rad;
  s_.brake_level = 1.0;
  s_.stuck = true;
}

PlantAxisModel::Deriv PlantAxisModel::derivative(const AxisState& x, double valve_cmd_ma,
                                                 double brake_target) const {
  Deriv d{};
  const double rated = p_.valve_rated_ma();
  d.div = (std::clamp(valve_cmd_ma, -rated, rated) - x.valve_current_ma) / p_.valve_time_constant_s();
  d.dbr = (brake_target - x.brake_level) / p_.brake_time_constant_s();

  // Supply side: pump pressure less the line drop at the present flow (K_e1), return line (K_e2, K_f2).
  const double q1 = supply_flow_estimate_;  // flows settle far faster than a step: last step's value
  const double p2 = p_.supply_pressure_pa() - p_.line1_k() * q1 * q1;
  const double q2 = return_flow_estimate_;
  const double p5 = (p_.filter2_k() + p_.line2_k()) * q2 * q2;
  const double p_low = p5 + p_.return_pressure_pa();
  const double ps = std::max(p2 - p_low, 0.0);
  const double iv = x.valve_current_ma;
  const double q_valve = p_.valve_gain() * iv * std::sqrt(std::max(ps - sgn(iv) * x.load_pressure_pa, 0.0));
  const double p_high = p_low + std::abs(x.load_pressure_pa);
  const double leak = p_.motor_leakage_m3_s_pa() * p_high * sgn(x.load_pressure_pa) +
                      p_.damping_leakage_m3_s_pa() * x.load_pressure_pa;
  // Crossport relief valves bleed across the motor above the relief pressure (hydraulic lock limit).
  const double over = std::abs(x.load_pressure_pa) - p_.relief_pressure_pa();
  const double relief = over > 0.0 ? sgn(x.load_pressure_pa) * p_.relief_conductance_m3_s_pa() * over : 0.0;
  const double compliance = p_.oil_volume_m3() / (2.0 * p_.bulk_modulus_pa());
  d.dpl = (q_valve - leak - relief - p_.motor_displacement_m3_rad() * x.motor_rate_rad_s) / compliance;

  const double spring =
      k_s_ * (x.motor_angle_rad - x.load_angle_rad) + c_s_ * (x.motor_rate_rad_s - x.load_rate_rad_s);
  const double drive = p_.motor_displacement_m3_rad() * x.load_pressure_pa - spring -
                       p_.viscous_friction_nm_s() * x.motor_rate_rad_s;
  const double coulomb = p_.coulomb_friction_nm() + x.brake_level * p_.brake_torque_nm();
  const double breakaway = p_.static_friction_nm() + x.brake_level * p_.brake_torque_nm();
  double friction = 0.0;
  if (x.stuck) {
    friction = std::abs(drive) <= breakaway ? drive : sgn(drive) * coulomb;
  } else {
    friction = sgn(x.motor_rate_rad_s) * coulomb;
  }
  const bool held = x.stuck && std::abs(drive) <= breakaway;
  d.dtm = held ? 0.0 : x.motor_rate_rad_s;
  d.dwm = held ? 0.0 : (drive - friction) / p_.motor_inertia_kg_m2();

  // End stops act on the structure beyond the software limits.
  double stop = 0.0;
  const double hi = (limits_.max_deg + limits_.stop_margin_deg) * kDeg;
  const double lo = (limits_.min_deg - limits_.stop_margin_deg) * kDeg;
  const double c_stop = 2.0 * 0.5 * std::sqrt(k_stop_ * p_.load_inertia_kg_m2());
  if (x.load_angle_rad > hi)
    stop = -k_stop_ * (x.load_angle_rad - hi) - c_stop * std::max(x.load_rate_rad_s, 0.0);
  if (x.load_angle_rad < lo)
    stop = -k_stop_ * (x.load_angle_rad - lo) - c_stop * std::min(x.load_rate_rad_s, 0.0);
  d.dtl = x.load_rate_rad_s;
  d.dwl = (spring + stop) / p_.load_inertia_kg_m2();
  return d;
}

void PlantAxisModel::step(double valve_ma, bool brake_release, double dt_s) {
  const double brake_target = brake_release ? 0.0 : 1.0;
  auto add = [](const AxisState& x, const Deriv& d, double h) {
    AxisState y = x;
    y.motor_angle_rad += h * d.dtm;
    y.motor_rate_rad_s += h * d.dwm;
    y.load_angle_rad += h * d.dtl;
    y.load_rate_rad_s += h * d.dwl;
    y.load_pressure_pa += h * d.dpl;
    y.valve_current_ma += h * d.div;
    y.brake_level += h * d.dbr;
    return y;
  };
  const Deriv k1 = derivative(s_, valve_ma, brake_target);
  const Deriv k2 = derivative(add(s_, k1, dt_s / 2), valve_ma, brake_target);
  const Deriv k3 = derivative(add(s_, k2, dt_s / 2), valve_ma, brake_target);
  const Deriv k4 = derivative(add(s_, k3, dt_s), valve_ma, brake_target);
  Deriv k{};
  k.dtm = (k1.dtm + 2 * k2.dtm + 2 * k3.dtm + k4.dtm) / 6;
  k.dwm = (k1.dwm + 2 * k2.dwm + 2 * k3.dwm + k4.dwm) / 6;
  k.dtl = (k1.dtl + 2 * k2.dtl + 2 * k3.dtl + k4.dtl) / 6;
  k.dwl = (k1.dwl + 2 * k2.dwl + 2 * k3.dwl + k4.dwl) / 6;
  k.dpl = (k1.dpl + 2 * k2.dpl + 2 * k3.dpl + k4.dpl) / 6;
  k.div = (k1.div + 2 * k2.div + 2 * k3.div + k4.div) / 6;
  k.dbr = (k1.dbr + 2 * k2.dbr + 2 * k3.dbr + k4.dbr) / 6;
  const double before = s_.motor_rate_rad_s;
  s_ = add(s_, k, dt_s);
  s_.brake_level = std::clamp(s_.brake_level, 0.0, 1.0);
  // Karnopp stick-slip: a motor that crosses zero speed sticks until the drive exceeds breakaway.
  if (s_.stuck) {
    s_.stuck = s_.motor_rate_rad_s == 0.0;
  } else if (sgn(before) != sgn(s_.motor_rate_rad_s) || s_.motor_rate_rad_s == 0.0) {
    s_.motor_rate_rad_s = 0.0;
    s_.stuck = true;
  }
  const HydraulicReadings h = hydraulics();
  supply_flow_estimate_ = std::abs(h.q1);
  return_flow_estimate_ = std::abs(h.q2);
}

HydraulicReadings PlantAxisModel::hydraulics() const {
  // Steady-flow view of the circuit of the 1972 report's figure 2.2, consistent with derivative():
  //   Q1 = L_m P3 + L_d (P3 - P4) + D_m w_m,  P1 - P2 = K_e1 Q1^2,  dP1 = K_f1 Q1^2,
  //   Q2 = Q1 - L_m P3 (case drain),  dP2 = K_f2 Q2^2,  P5 - dP2 = K_e2 Q2^2.
  HydraulicReadings h;
  const double pl = s_.load_pressure_pa;
  const double q_motor = std::abs(p_.motor_displacement_m3_rad() * s_.motor_rate_rad_s);
  double q1 = supply_flow_estimate_;
  for (int it = 0; it < 3; ++it) {
    const double p5 = (p_.filter2_k() + p_.line2_k()) * q1 * q1;
    const double p3 = p5 + p_.return_pressure_pa() + std::abs(pl);
    q1 = q_motor + p_.motor_leakage_m3_s_pa() * p3 + p_.damping_leakage_m3_s_pa() * std::abs(pl);
  }
  h.q1 = q1;
  h.p1 = p_.supply_pressure_pa();
  h.dp1 = p_.filter1_k() * h.q1 * h.q1;
  h.p2 = h.p1 - p_.line1_k() * h.q1 * h.q1;
  const double p5_guess = (p_.filter2_k() + p_.line2_k()) * q1 * q1;
  const double p_high = p5_guess + p_.return_pressure_pa() + std::abs(pl);
  h.q2 = h.q1 - p_.motor_leakage_m3_s_pa() * p_high;
  h.dp2 = p_.filter2_k() * h.q2 * h.q2;
  h.p5 = h.dp2 + p_.line2_k() * h.q2 * h.q2;
  const double p_low = h.p5 + p_.return_pressure_pa();
  h.p3 = p_low + std::max(pl, 0.0);
  h.p4 = p_low + std::max(-pl, 0.0);
  h.motor_dp = h.p3 - h.p4;
  h.valve_current_ma = s_.valve_current_ma;
  return h;
}

double PlantAxisModel::tach_clean_v() const {
  const double ripple =
      p_.tach_ripple_frac() * std::sqrt(2.0) * std::sin(kTachRipplePerRev * s_.motor_angle_rad);
  return p_.tach_gain_v_rad_s() * s_.motor_rate_rad_s * (1.0 + ripple);
}

double PlantAxisModel::tach_v() { return tach_clean_v() + p_.tach_noise_v() * noise_(rng_); }

double PlantAxisModel::encoder_rad() const {
  const double lsb = 2.0 * M_PI / std::ldexp(1.0, static_cast<int>(p_.encoder_bits()));
  auto count = static_cast<long long>(std::round(s_.load_angle_rad / lsb));
  if (stuck_bit_ >= 0) count |= (1LL << stuck_bit_);  // a stuck bit (negative counts: two's complement)
  return static_cast<double>(count) * lsb;
}

bool PlantAxisModel::limit_pos() const {
  return s_.load_angle_rad > (limits_.max_deg + limits_.switch_margin_deg) * kDeg;
}
bool PlantAxisModel::limit_neg() const {
  return s_.load_angle_rad < (limits_.min_deg - limits_.switch_margin_deg) * kDeg;
}
double PlantAxisModel::synchro_rad() const { return s_.load_angle_rad + p_.synchro_offset_deg() * kDeg; }

}  // namespace meridian::sim
