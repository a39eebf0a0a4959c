// Simulated hardware: frames, commands, watchdog, health and bursts.
#include "hardware_sim.hpp"

#include <cstdio>
#include <stdexcept>

#include <algorithm>
#include <cmath>
#include <functional>
#include <iterator>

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
      ambient_c_(station.plant().ambient_temp_c()),
      cooler_effectiveness_(station.plant().oil_cooler_effectiveness()),
      rng_(station.plant().seed()),
      thermal_rng_(station.plant().seed() ^ 0x636f6f6c6572ULL),
      burst_rng_(station.plant().seed() ^ 0x6275727374ULL),
      burst_seed_(station.plant().seed() ^ 0x7265636f7264ULL) {
  // The mains is not locked to the station clock.
  mains_phase_ = std::uniform_real_distribution<double>(0.0, 2.0 * M_PI)(rng_);
}

void HardwareSim::set_initial_angles(double axis1_rad, double axis2_rad) {
  axes_[0].reset(axis1_rad);
  axes_[1].reset(axis2_rad);
  history_.clear();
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
  // The cooler's outlet: the true effectiveness takes its share of the oil's excess over ambient off the
  // flow through it; each sensor reads to some 0.02 degC.
  const double effectiveness = std::min(1.0, cooler_effectiveness_ * oil_cooling_factor_);
  channel(*h, "oil_cooler_out", "degC",
          oil_temp_c_ - effectiveness * (oil_temp_c_ - ambient_c_) + 0.02 * thermal_noise_(thermal_rng_),
          0.0);
  channel(*h, "ambient_temp", "degC", ambient_c_ + 0.02 * thermal_noise_(thermal_rng_), 0.0);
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
  const meridian::time::TaiNs t_k = tai();
  if (history_.empty()) remember(t_k);
  for (int n = 0; n < substeps_; ++n) {
    for (std::size_t i = 0; i < 2; ++i) axes_[i].step(valve_ma_[i], brake_release_[i], h);
    remember(t_k + period_ns_ * (n + 1) / substeps_);
  }
  fill_recordings();
  for (auto& ax : axes_) {
    const auto hy = ax.hydraulics();
    power_w += hy.q1 * (hy.p1 - hy.p5);
  }
  // Oil warms with hydraulic power and cools toward the ambient air (time constant ~ 30 min with the
  // cooler's nominal effectiveness; a failing cooler, oil_cooling below 1, takes longer).
  oil_temp_c_ += period_s_ * (power_w * 2e-6 - oil_cooling_factor_ * (oil_temp_c_ - ambient_c_) / 1800.0);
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
  known = false;
  return 0.0;
}

void HardwareSim::remember(meridian::time::TaiNs t) {
  // The plant's channels at every integration step, kept for kHistoryS: a recording may start before it
  // was asked (a transient recorder's pre-trigger), so when the ask arrives does not change what it holds.
  PlantSample p;
  p.t = t;
  for (std::size_t i = 0; i < 2; ++i) {
    p.v[i][0] = axes_[i].tach_clean_v();
    p.v[i][1] = axes_[i].encoder_rad();
    p.v[i][2] = axes_[i].hydraulics().motor_dp;
  }
  history_.push_back(p);
  while (history_.size() > 2 && history_.front().t < t - meridian::time::nanoseconds(kHistoryS))
    history_.pop_front();
}

void HardwareSim::fill_recordings() {
  // Each recording takes the samples whose stamps the plant has reached: analogue channels interpolated
  // between the integration steps, the encoder's count held from the step at or before the stamp. The
  // transducer noise is drawn from the recording's own stream (seeded by its start and channel), so it
  // does not depend on when the ask arrived or what else was recorded.
  if (history_.empty()) return;
  const meridian::time::TaiNs newest = history_.back().t;
  for (auto& r : recordings_) {
    for (;;) {
      const auto k = static_cast<std::uint32_t>(r.burst.samples_size());
      if (k >= r.count) break;
      const auto t = r.start + static_cast<meridian::time::TaiNs>(std::llround(k * 1e9 / r.burst.rate_hz()));
      if (t > newest) break;
      // history_ is in time order: the last entry at or before t.
      auto it = std::upper_bound(history_.begin(), history_.end(), t,
                                 [](meridian::time::TaiNs x, const PlantSample& p) { return x < p.t; });
      const PlantSample& lo = it == history_.begin() ? *it : *std::prev(it);
      const PlantSample& hi = it == history_.end() ? lo : *it;
      const double a0 = lo.v[r.axis][r.kind];
      double v = a0;
      if (r.kind != 1 && hi.t > lo.t && t > lo.t)
        v = a0 +
            (hi.v[r.axis][r.kind] - a0) * static_cast<double>(t - lo.t) / static_cast<double>(hi.t - lo.t);
      if (r.kind != 1) {
        const auto& pa = axes_[static_cast<std::size_t>(r.axis)].params();
        v += (r.kind == 0 ? pa.tach_noise_v() : kPressureNoisePa) * r.noise(r.rng);
      }
      r.burst.add_samples(v);
    }
  }
  for (auto it = recordings_.begin(); it != recordings_.end();) {
    if (static_cast<std::uint32_t>(it->burst.samples_size()) >= it->count) {
      recorded_.push_back(std::move(it->burst));
      it = recordings_.erase(it);
    } else {
      ++it;
    }
  }
}

std::vector<meridian::hw::RawBurst> HardwareSim::take_recorded() {
  std::vector<meridian::hw::RawBurst> out;
  out.swap(recorded_);
  return out;
}

std::optional<meridian::hw::RawBurst> HardwareSim::burst(const meridian::hw::BurstRequest& r) {
  meridian::hw::RawBurst b;
  b.set_request_id(r.request_id());
  b.set_channel(r.channel());
  b.set_rate_hz(r.rate_hz());
  b.set_first_tai_ns(tai());
  if (!(r.rate_hz() > 0.0 && r.rate_hz() <= 12000.0) || r.count() == 0 || r.count() > 4096) {
    b.set_error("burst needs 0 < rate_hz <= 12000 and 1 <= count <= 4096");
    return b;
  }
  // A plant channel: recorded from its start as the plant moves.
  const std::string& ch = r.channel();
  int kind = -1;
  std::string rest;
  for (const auto& [prefix, k] : {std::pair<const char*, int>{"tach", 0}, {"encoder", 1}, {"dp_motor", 2}}) {
    const std::string pre(prefix);
    if (ch.size() == pre.size() + 1 && ch.compare(0, pre.size(), pre) == 0) {
      kind = k;
      rest = ch.substr(pre.size());
    }
  }
  if (kind >= 0) {
    if (rest != "1" && rest != "2") {
      b.set_error("unknown channel '" + ch + "': the axis is 1 or 2");
      return b;
    }
    const double plant_hz = static_cast<double>(substeps_) / period_s_;
    if (r.rate_hz() > plant_hz + 1e-9) {
      b.set_error("recording '" + ch + "' at " + std::to_string(r.rate_hz()) + " Hz: above the plant's " +
                  std::to_string(plant_hz) + " Hz");
      return b;
    }
    if (recordings_.size() >= kMaxRecordings) {
      b.set_error("recording '" + ch + "': " + std::to_string(kMaxRecordings) +
                  " recordings under way already");
      return b;
    }
    if (r.start_tai_ns() > tai() + meridian::time::nanoseconds(kMaxRecordingLeadS)) {
      b.set_error("recording '" + ch + "' starts more than " + std::to_string(int(kMaxRecordingLeadS)) +
                  " s ahead");
      return b;
    }
    if (history_.empty()) remember(tai());
    Recording rec;
    rec.axis = rest == "1" ? 0 : 1;
    rec.kind = kind;
    rec.count = r.count();
    // From the asked stamp; 0 is now; one before the kept history from the oldest kept.
    rec.start = r.start_tai_ns() == 0 ? tai() : std::max(r.start_tai_ns(), history_.front().t);
    rec.rng.seed(burst_seed_ ^ static_cast<std::uint64_t>(rec.start) ^ (std::hash<std::string>{}(ch) << 1));
    b.set_first_tai_ns(rec.start);
    rec.burst = std::move(b);
    recordings_.push_back(std::move(rec));
    fill_recordings();  // what the history holds already
    return std::nullopt;
  }
  // A supply: sampled from the asked stamp (0, or ahead: now; one before the kept history: from the
  // oldest kept), with noise of its own by stamp and channel, so that when the ask arrives changes neither.
  const meridian::time::TaiNs start =
      r.start_tai_ns() == 0 || r.start_tai_ns() > tai()
          ? tai()
          : std::max(r.start_tai_ns(), tai() - meridian::time::nanoseconds(kHistoryS));
  b.set_first_tai_ns(start);
  burst_rng_.seed(burst_seed_ ^ static_cast<std::uint64_t>(start) ^ (std::hash<std::string>{}(ch) << 2));
  burst_noise_.reset();
  const double t0 = meridian::time::seconds(start);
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
