// Simulated hardware: frames, commands, watchdog, health and bursts.
#include "hardware_sim.hpp"

#include <cstdio>
#include <stdexcept>

#include <algorithm>
#include <cmath>

namespace meridian::sim {

namespace {
AxisLimitsDeg limits_of(const meridian::config::Station& s, int i) {
  const auto& a = s.mount().axis(i);
  return {a.min_deg(), a.max_deg(), a.limit_switch_margin_deg(), a.end_stop_margin_deg()};
}
meridian::config::PlantAxis plant_of(const meridian::config::Station& s, int i) {
  const auto& p = s.plant();
  if (p.axis_size() == 2) return p.axis(i);
  if (p.axis_size() == 1) return p.axis(0);
  return {};
}
void channel(meridian::hw::HealthFrame& h, const char* name, const char* unit, double value, double ripple) {
  auto* c = h.add_channels();
  c->set_name(name);
  c->set_unit(unit);
  c->set_value(value);
  c->set_ripple(ripple);
}
}  // namespace

HardwareSim::HardwareSim(const meridian::config::Station& station, double period_s, meridian::time::TaiNs t0)
    : period_s_(period_s),
      period_ns_(meridian::time::nanoseconds(period_s)),
      t0_(t0),
      substeps_(std::max(1, static_cast<int>(std::ceil(period_s * station.plant().rate_hz())))),
      axes_{PlantAxisModel(plant_of(station, 0), limits_of(station, 0), station.plant().seed() * 2 + 1),
            PlantAxisModel(plant_of(station, 1), limits_of(station, 1), station.plant().seed() * 2 + 2)},
      mains_v_rms_(station.plant().mains_v_rms()),
      mains_hz_(station.plant().mains_hz()),
      nominal_v_rms_(station.plant().mains_v_rms()),
      nominal_hz_(station.plant().mains_hz()),
      oil_temp_c_(station.plant().start_oil_temp_c()),
      rng_(station.plant().seed()),
      burst_rng_(station.plant().seed() ^ 0x6275727374ULL) {
  // The mains is not locked to the station clock.
  mains_phase_ = std::uniform_real_distribution<double>(0.0, 2.0 * M_PI)(rng_);
}

void HardwareSim::set_initial_angles(double axis1_rad, double axis2_rad) {
  axes_[0].reset(axis1_rad);
  axes_[1].reset(axis2_rad);
}

double HardwareSim::since_valid_drive_s() const {
  if (!ever_valid_) return static_cast<double>(tick_) * period_s_ + kWatchdogS;
  return static_cast<double>(tick_ - last_valid_tick_) * period_s_;
}

meridian::hw::Frame HardwareSim::frame(bool lockstep) {
  meridian::hw::Frame f;
  f.set_tick(tick_);
  f.set_tai_ns(tai());
  f.set_period_s(period_s_);
  f.set_lockstep(lockstep);
  f.set_watchdog_tripped(watchdog_tripped_);
  for (auto& ax : axes_) {
    auto* a = f.add_axis();
    const HydraulicReadings h = ax.hydraulics();
    a->set_encoder_rad(ax.encoder_rad());
    a->set_tach_v(ax.tach_v());
    a->set_limit_pos(ax.limit_pos());
    a->set_limit_neg(ax.limit_neg());
    a->set_brake_engaged(ax.state().brake_level > 0.5);
    a->set_valve_current_ma(h.valve_current_ma + 0.01 * noise_(rng_));
    a->set_synchro_rad(ax.synchro_rad());
    const double pn = 2e4;  // transducer noise, Pa rms
    a->set_p1_pa(h.p1 + pn * noise_(rng_));
    a->set_p2_pa(h.p2 + pn * noise_(rng_));
    a->set_p3_pa(h.p3 + pn * noise_(rng_));
    a->set_p4_pa(h.p4 + pn * noise_(rng_));
    a->set_p5_pa(h.p5 + pn * noise_(rng_));
    a->set_dp1_pa(h.dp1 + 0.1 * pn * noise_(rng_));
    a->set_dp2_pa(h.dp2 + 0.1 * pn * noise_(rng_));
    a->set_q1_m3_s(h.q1 * (1.0 + 0.002 * noise_(rng_)));
    a->set_q2_m3_s(h.q2 * (1.0 + 0.002 * noise_(rng_)));
    a->set_dp_motor_pa(h.motor_dp + pn * noise_(rng_));
  }
  auto* h = f.mutable_health();
  channel(*h, "ac_mains", "V", mains_v_rms_ * (1.0 + 0.002 * noise_(rng_)), 0.0);
  channel(*h, "ac_mains_freq", "Hz", mains_hz_ + 0.01 * noise_(rng_), 0.0);
  channel(*h, "dc_28v", "V", 28.0 + 0.01 * noise_(rng_), 0.05 * dc_ripple_factor_);
  channel(*h, "dc_p15v", "V", 15.0 + 0.005 * noise_(rng_), 0.02 * dc_ripple_factor_);
  channel(*h, "dc_n15v", "V", -15.0 + 0.005 * noise_(rng_), 0.02 * dc_ripple_factor_);
  channel(*h, "oil_temp", "degC", oil_temp_c_, 0.0);
  h->set_oil_temp_c(oil_temp_c_);
  h->set_interlocks_ok(true);
  h->set_breakers_ok(true);
  return f;
}

std::string HardwareSim::apply(const meridian::hw::DriveCommand& c) {
  if (c.axis_size() != 2) return "drive command needs two axes, got " + std::to_string(c.axis_size());
  if (c.answers_tick() > tick_) return "drive answers future tick " + std::to_string(c.answers_tick());
  if (tick_ > c.answers_tick() + 1) return "stale drive for tick " + std::to_string(c.answers_tick());
  for (int i = 0; i < 2; ++i) {
    if (!std::isfinite(c.axis(i).valve_ma()))
      return "non-finite valve drive on axis " + std::to_string(i + 1);
  }
  for (int i = 0; i < 2; ++i) {
    const auto& a = c.axis(i);
    const bool on = a.enable();
    valve_ma_[static_cast<std::size_t>(i)] = on ? a.valve_ma() : 0.0;
    brake_release_[static_cast<std::size_t>(i)] = on && a.brake_release();
  }
  last_valid_tick_ = tick_;
  ever_valid_ = true;
  watchdog_tripped_ = false;
  return "";
}

void HardwareSim::advance() {
  // Hardware watchdog: no valid drive within 200 ms -> zero drive and set the brakes.
  if (since_valid_drive_s() >= kWatchdogS - 1e-9) {
    watchdog_tripped_ = true;
    valve_ma_ = {0, 0};
    brake_release_ = {false, false};
  }
  const double h = period_s_ / substeps_;
  double power_w = 0.0;
  for (int n = 0; n < substeps_; ++n) {
    for (std::size_t i = 0; i < 2; ++i) axes_[i].step(valve_ma_[i], brake_release_[i], h);
  }
  for (auto& ax : axes_) {
    const auto hy = ax.hydraulics();
    power_w += hy.q1 * (hy.p1 - hy.p5);
  }
  // Oil warms with hydraulic power and cools toward 25 degC (time constant ~ 30 min).
  oil_temp_c_ += period_s_ * (power_w * 2e-6 - oil_cooling_factor_ * (oil_temp_c_ - 25.0) / 1800.0);
  ++tick_;
}

double HardwareSim::sample_channel(const std::string& ch, double t_s, bool& known) {
  known = true;
  if (ch == "ac_mains") {
    return mains_v_rms_ * std::sqrt(2.0) * std::sin(2.0 * M_PI * mains_hz_ * t_s + mains_phase_) +
           0.2 * burst_noise_(burst_rng_);
  }
  if (ch == "dc_28v")
    return 28.0 + 0.05 * dc_ripple_factor_ * std::sqrt(2.0) * std::sin(2.0 * M_PI * 6.0 * mains_hz_ * t_s) +
           0.003 * burst_noise_(burst_rng_);
  if (ch == "dc_p15v")
    return 15.0 + 0.02 * dc_ripple_factor_ * std::sqrt(2.0) * std::sin(2.0 * M_PI * 2.0 * mains_hz_ * t_s);
  if (ch == "dc_n15v")
    return -15.0 + 0.02 * dc_ripple_factor_ * std::sqrt(2.0) * std::sin(2.0 * M_PI * 2.0 * mains_hz_ * t_s);
  if (ch == "tach1" || ch == "tach2") return axes_[ch == "tach1" ? 0 : 1].tach_clean_v();
  known = false;
  return 0.0;
}

meridian::hw::RawBurst HardwareSim::burst(const meridian::hw::BurstRequest& r) {
  meridian::hw::RawBurst b;
  b.set_request_id(r.request_id());
  b.set_channel(r.channel());
  b.set_rate_hz(r.rate_hz());
  b.set_first_tai_ns(tai());
  if (!(r.rate_hz() > 0.0 && r.rate_hz() <= 12000.0) || r.count() == 0 || r.count() > 4096) {
    b.set_error("burst needs 0 < rate_hz <= 12000 and 1 <= count <= 4096");
    return b;
  }
  const double t0 = meridian::time::seconds(tai());
  bool known = true;
  for (std::uint32_t i = 0; i < r.count() && known; ++i)
    b.add_samples(sample_channel(r.channel(), t0 + i / r.rate_hz(), known));
  if (!known) {
    b.clear_samples();
    b.set_error("unknown channel '" + r.channel() + "'");
  }
  return b;
}

std::string HardwareSim::inject(int axis, const std::string& parameter, std::optional<double> factor,
                                std::optional<double> value) {
  if (axis == 1 || axis == 2)
    return "axis " + std::to_string(axis) + " " + axes_[axis - 1].inject(parameter, factor, value);
  if (axis != 0) throw std::invalid_argument("axis " + std::to_string(axis) + ": 1, 2, or 0 for the plant");
  if (factor.has_value() == value.has_value())
    throw std::invalid_argument(parameter + ": give a factor or a value, not both or neither");
  struct Knob {
    const char* name;
    double* target;
    double nominal;
    double lo, hi;
  };
  const Knob knobs[] = {{"mains_v_rms", &mains_v_rms_, nominal_v_rms_, 0.0, 1000.0},
                        {"mains_hz", &mains_hz_, nominal_hz_, 1.0, 1000.0},
                        {"dc_ripple", &dc_ripple_factor_, 1.0, 0.0, 1000.0},
                        {"oil_cooling", &oil_cooling_factor_, 1.0, 0.0, 100.0}};
  for (const auto& k : knobs) {
    if (parameter != k.name) continue;
    const double v = factor ? k.nominal * *factor : *value;
    if (!std::isfinite(v) || v < k.lo || v > k.hi)
      throw std::invalid_argument(parameter + " " + std::to_string(v) + " is outside [" +
                                  std::to_string(k.lo) + ", " + std::to_string(k.hi) + "]");
    const double was = *k.target;
    *k.target = v;
    char text[160];
    std::snprintf(text, sizeof text, "plant %s %.4g -> %.4g (nominal %.4g)", k.name, was, v, k.nominal);
    return text;
  }
  throw std::invalid_argument(
      "'" + parameter +
      "' is not a plant fault: mains_v_rms, mains_hz, dc_ripple, oil_cooling (axis 0), or "
      "a plant.axis field with --axis 1|2");
}

}  // namespace meridian::sim
