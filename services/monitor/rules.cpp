#include "rules.hpp"

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "diag/readiness.hpp"

namespace meridian::monitor {

namespace {

std::string num(double v) { return fmt::format("{:.4g}", v); }

}  // namespace

Rules::Rules(const meridian::config::Station& station) {
  const auto& m = station.monitor();
  filter_factor_ = m.filter_max_factor();
  link_timeout_s_ = m.link_timeout_s();
  overrun_window_s_ = m.overrun_window_s();
  overruns_max_ = m.overruns_max();
  budget_fraction_ = m.loop_budget_fraction();
  for (int i = 0; i < 2; ++i) {
    const auto pa = meridian::config::plant_axis(station, i);
    const std::string n = std::to_string(i + 1);
    Limit supply;
    supply.code = "hyd.supply_low." + n;
    supply.channel = "p1_" + n;
    supply.min = m.supply_min_fraction() * pa.supply_pressure_pa();
    supply.hysteresis = 0.02 * pa.supply_pressure_pa();
    supply.unit = "Pa";
    limits_.push_back(supply);
    const double q_rated = pa.valve_gain() * pa.valve_rated_ma() * std::sqrt(pa.supply_pressure_pa());
    filters_.push_back({"hyd.pressure_filter." + n, "dp1_" + n, "q1_" + n, pa.filter1_k(), 0.1 * q_rated});
    filters_.push_back({"hyd.return_filter." + n, "dp2_" + n, "q2_" + n, pa.filter2_k(), 0.1 * q_rated});
  }
  cooler_min_ = m.cooler_min_fraction() * station.plant().oil_cooler_effectiveness();
  cooler_excess_c_ = m.cooler_min_excess_c();
  Limit warm{"oil.warm", "oil_temp", std::nullopt, m.oil_warning_c(), std::nullopt, 2.0, -1, -1, "degC"};
  Limit hot{"oil.hot", "oil_temp", std::nullopt, m.oil_critical_c(), std::nullopt, 2.0, -1, -1, "degC"};
  limits_.push_back(warm);
  limits_.push_back(hot);
  const double v = station.plant().mains_v_rms(), hz = station.plant().mains_hz();
  limits_.push_back({"power.ac_voltage", "ac_mains", v * (1 - m.ac_tolerance()), v * (1 + m.ac_tolerance()),
                     std::nullopt, 0.01 * v, -1, -1, "V"});
  limits_.push_back({"power.ac_frequency", "ac_mains_freq", hz - m.ac_frequency_tolerance_hz(),
                     hz + m.ac_frequency_tolerance_hz(), std::nullopt, 0.1, -1, -1, "Hz"});
  struct Dc {
    const char* code;
    const char* channel;
    double nominal;
  };
  for (const Dc d : {Dc{"power.dc_28v", "dc_28v", 28.0}, Dc{"power.dc_p15v", "dc_p15v", 15.0},
                     Dc{"power.dc_n15v", "dc_n15v", -15.0}}) {
    const double a = std::abs(d.nominal);
    limits_.push_back({d.code, d.channel, d.nominal - m.dc_tolerance() * a, d.nominal + m.dc_tolerance() * a,
                       m.dc_ripple_max_v(), 0.01 * a, -1, -1, "V"});
  }
  // The station file's limits replace the derived one of the same code, or add one.
  for (int i = 0; i < m.limit_size(); ++i) {
    const auto& l = m.limit(i);
    if (!find_rule(l.code()))
      throw std::invalid_argument("monitor.limit[" + std::to_string(i) + "].code: '" + l.code() +
                                  "' is not in the alarm catalogue (docs/alarms.md)");
    Limit x;
    x.code = l.code();
    x.channel = l.channel();
    if (l.has_min()) x.min = l.min();
    if (l.has_max()) x.max = l.max();
    if (l.has_ripple_max()) x.ripple_max = l.ripple_max();
    x.hysteresis = l.hysteresis();
    x.debounce_s = l.has_debounce_s() ? l.debounce_s() : -1;
    x.clear_s = l.has_clear_s() ? l.clear_s() : -1;
    bool replaced = false;
    for (auto& y : limits_) {
      if (y.code == x.code) {
        x.unit = y.unit;
        y = x;
        replaced = true;
      }
    }
    if (!replaced) limits_.push_back(x);
  }
}

std::vector<Observation> Rules::health(const std::vector<ChannelReading>& channels, bool interlocks_ok,
                                       bool breakers_ok, const AlarmBook& book) {
  std::vector<Observation> out;
  auto find = [&](const std::string& name) -> const ChannelReading* {
    for (const auto& c : channels)
      if (c.name == name) return &c;
    return nullptr;
  };
  for (const auto& l : limits_) {
    const auto* c = find(l.channel);
    if (!c) continue;  // a channel this hardware does not have
    const bool was = book.active(l.code);
    // Raised outside the band; cleared only inside the band narrowed by the hysteresis.
    const double h = was ? l.hysteresis : 0.0;
    std::string why;
    if (!std::isfinite(c->value)) {
      why = l.channel + " is not a finite number";
    } else if (l.min && c->value < *l.min + h) {
      why = fmt::format("{} {} {} below its minimum {} {}", l.channel, num(c->value), l.unit, num(*l.min),
                        l.unit);
    } else if (l.max && c->value > *l.max - h) {
      why = fmt::format("{} {} {} above its maximum {} {}", l.channel, num(c->value), l.unit, num(*l.max),
                        l.unit);
    } else if (l.ripple_max && c->ripple > *l.ripple_max - (was ? 0.1 * *l.ripple_max : 0.0)) {
      why = fmt::format("{} ripple {} {} above {} {}", l.channel, num(c->ripple), l.unit, num(*l.ripple_max),
                        l.unit);
    }
    const auto* rule = find_rule(l.code);
    const std::string text = why.empty() ? "" : why + ": " + (rule ? rule->text : "");
    out.push_back(
        {l.code, !why.empty(), rule ? rule->severity : Severity::kWarning, text, l.debounce_s, l.clear_s});
  }
  for (const auto& f : filters_) {
    const auto* dp = find(f.dp);
    const auto* q = find(f.q);
    if (!dp || !q) continue;
    // The resistance is measured only with flow enough to show it; between, the last measurement stands.
    if (std::isfinite(dp->value) && std::isfinite(q->value) && std::abs(q->value) >= f.q_min)
      filter_last_[f.code] = dp->value / (q->value * q->value);
    const auto it = filter_last_.find(f.code);
    if (it == filter_last_.end()) continue;
    const double limit = filter_factor_ * f.k_nominal * (book.active(f.code) ? 0.9 : 1.0);
    const bool holds = it->second > limit;
    const auto* rule = find_rule(f.code);
    out.push_back(
        {f.code, holds, rule->severity,
         holds ? fmt::format("{}/{}^2 = {} Pa/(m3/s)^2, nominal {}, limit {}: {}", f.dp, f.q, num(it->second),
                             num(f.k_nominal), num(filter_factor_ * f.k_nominal), rule->text)
               : ""});
  }
  if (const auto* oil = find("oil_temp"), *out_c = find("oil_cooler_out"), *air = find("ambient_temp");
      oil && out_c && air) {
    if (const auto e =
            meridian::diag::cooler_effectiveness(oil->value, out_c->value, air->value, cooler_excess_c_))
      cooler_last_ = e;
    if (cooler_last_) {
      const double limit = cooler_min_ / (book.active("oil.cooler") ? 0.9 : 1.0);
      const bool holds = *cooler_last_ < limit;
      const auto* rule = find_rule("oil.cooler");
      out.push_back({"oil.cooler", holds, rule->severity,
                     holds ? fmt::format("oil cooler effectiveness {:.3f} ((oil_temp - oil_cooler_out) / "
                                         "(oil_temp - ambient_temp)) below {:.3f}: {}",
                                         *cooler_last_, cooler_min_, rule->text)
                           : ""});
    }
  }
  out.push_back({"interlock.open", !interlocks_ok, Severity::kCritical,
                 interlocks_ok ? ""
                               : std::string("the hardware reports an interlock open: ") +
                                     find_rule("interlock.open")->text});
  out.push_back({"breaker.tripped", !breakers_ok, Severity::kSerious,
                 breakers_ok ? ""
                             : std::string("the hardware reports a breaker tripped: ") +
                                   find_rule("breaker.tripped")->text});
  return out;
}

std::vector<Observation> Rules::encoder(const bool limit_pos[2], const bool limit_neg[2],
                                        bool watchdog_tripped, bool servo_alive) const {
  std::vector<Observation> out;
  for (int i = 0; i < 2; ++i) {
    const bool made = limit_pos[i] || limit_neg[i];
    out.push_back({"limit." + std::to_string(i + 1), made, Severity::kSerious,
                   made ? fmt::format("axis {} {} limit switch made: {}", i + 1,
                                      limit_pos[i] ? "upper" : "lower", find_rule("limit.1")->text)
                        : ""});
  }
  const bool wd = watchdog_tripped && servo_alive;
  out.push_back(
      {"hw.watchdog", wd, Severity::kSerious,
       wd ? std::string("hardware watchdog tripped with a servo alive: ") + find_rule("hw.watchdog")->text
          : ""});
  return out;
}

Observation Rules::link(TaiNs now, TaiNs newest_encoder, bool gateway_alive, bool link_up,
                        const std::string& gateway_says) const {
  const double age = newest_encoder == 0 ? 0.0 : meridian::time::seconds(now - newest_encoder);
  const bool silent = gateway_alive && newest_encoder != 0 && age > link_timeout_s_;
  const bool holds = silent || !link_up;
  std::string text;
  if (silent)
    text = fmt::format("no encoder sample for {:.1f} s (limit {:.1f} s): {}", age, link_timeout_s_,
                       find_rule("link.down")->text);
  else if (!link_up)
    text = std::string("the gateway reports the hardware link down") +
           (gateway_says.empty() ? std::string() : " (" + gateway_says + ")") + ": " +
           find_rule("link.down")->text;
  return {"link.down", holds, Severity::kCritical, text};
}

std::vector<Observation> Rules::servo_loop(TaiNs now, std::uint64_t overruns, double compute_p99_s,
                                           double period_s, const AlarmBook& book) {
  std::vector<Observation> out;
  // Overruns counted over the window: the counter now against the oldest one inside the window.
  if (!overruns_.empty() && overruns < overruns_.back().second) overruns_.clear();  // the servo restarted
  overruns_.emplace_back(now, overruns);
  const auto window = meridian::time::nanoseconds(overrun_window_s_);
  while (overruns_.size() > 1 && now - overruns_[1].first >= window) overruns_.pop_front();
  const std::uint64_t in_window = overruns - overruns_.front().second;
  const bool many = in_window > overruns_max_;
  out.push_back({"servo.overruns", many, Severity::kWarning,
                 many ? fmt::format("{} servo overruns within {:.0f} s (at most {}): {}", in_window,
                                    overrun_window_s_, overruns_max_, find_rule("servo.overruns")->text)
                      : ""});
  if (period_s > 0 && std::isfinite(compute_p99_s)) {
    const double budget = budget_fraction_ * period_s * (book.active("servo.latency") ? 0.8 : 1.0);
    const bool slow = compute_p99_s > budget;
    out.push_back({"servo.latency", slow, Severity::kWarning,
                   slow ? fmt::format("servo compute p99 {:.1f} ms above {:.1f} ms: {}", compute_p99_s * 1e3,
                                      budget_fraction_ * period_s * 1e3, find_rule("servo.latency")->text)
                        : ""});
  }
  return out;
}

}  // namespace meridian::monitor
