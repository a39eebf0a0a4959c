#include "readiness.hpp"

#include <algorithm>
#include <cmath>

#include "diag/readiness.hpp"

namespace meridian::monitor {

using json = nlohmann::json;
using meridian::time::seconds;

namespace {

double mean(const std::vector<double>& v) {
  if (v.empty()) return NAN;
  double s = 0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

/// The mean spacing of the stamps, s.
double interval(const std::vector<double>& t) {
  return t.size() < 2 ? 0.0 : (t.back() - t.front()) / static_cast<double>(t.size() - 1);
}

struct Figure {
  const char* name;    // the quantity's name in the report
  const char* symbol;  // as the report writes it
  const char* component;
  double lo, hi;  // the band, as a factor of nominal
  const char* remedy;
};

// The band each identified figure must lie in, as a factor of its nominal value, and what a figure
// outside it means.
constexpr Figure kHydraulic[] = {
    {"kf1", "K_f1", "pressure_filter", 0.5, 1.5, "pressure filter clogged: change the element"},
    {"kf2", "K_f2", "return_filter", 0.5, 1.5, "return filter clogged: change the element"},
    {"ke1", "K_e1", "supply_line", 0.5, 1.5, "supply line restricted: inspect the line and its fittings"},
    {"ke2", "K_e2", "return_line", 0.5, 1.5, "return line restricted: inspect the line and its fittings"},
    {"lm", "L_m", "hydraulic_motor", 0.3, 3.0, "hydraulic motor leaking internally: overhaul or replace it"},
    {"ld", "L_d", "damping_valve", 0.5, 2.0, "damping valve out of adjustment or leaking: readjust it"},
    {"ks", "K_s", "servo_valve", 0.8, 1.25, "servo valve gain off: recalibrate or replace the valve"},
};

}  // namespace

ReadinessRun::ReadinessRun(const meridian::config::Station& station) : station_(station) {
  const double limit = station.servo().manual_rate_limit_deg_s();
  const double fast = std::min(station.monitor().readiness_fast_deg_s(), limit);
  fast_rad_s_ = fast * meridian::config::kDegToRad;
  slow_rad_s_ = fast_rad_s_ / 4.0;
}

ServoAsk ReadinessRun::start(TaiNs now) {
  phase_ = Phase::kFastSettle;
  phase_start_ = now;
  ServoAsk a;
  a.rate_rad_s[0] = a.rate_rad_s[1] = fast_rad_s_;
  return a;
}

void ReadinessRun::add(Window& w, const FrameSample& s) {
  w.t.push_back(static_cast<double>(s.t) * 1e-9);
  for (int i = 0; i < 2; ++i) {
    w.theta[i].push_back(s.angle_rad[i]);
    w.tach[i].push_back(s.tach_v[i]);
  }
  for (const auto& [k, v] : s.channel) w.ch[k].push_back(v);
  for (const auto& [k, v] : s.ripple) w.rip[k].push_back(v);
}

std::optional<ServoAsk> ReadinessRun::frame(const FrameSample& s) {
  if (phase_ == Phase::kDone) return std::nullopt;
  const double in_phase = seconds(s.t - phase_start_);
  if ((phase_ == Phase::kFastSettle || phase_ == Phase::kSlowSettle) && !s.manual_rate &&
      in_phase > ask_timeout_s_) {
    abort("the servo did not enter MANUAL_RATE within " + std::to_string(static_cast<int>(ask_timeout_s_)) +
          " s");
    ServoAsk stop;
    stop.standby = true;
    return stop;
  }
  if (!s.available) {
    abort("an axis became unavailable during the run");
    ServoAsk stop;
    stop.standby = true;
    return stop;
  }
  if ((phase_ == Phase::kFast || phase_ == Phase::kSlow) && !s.manual_rate) {
    abort("the servo left MANUAL_RATE during the run (a safety action, an operator or a fault)");
    return std::nullopt;
  }
  switch (phase_) {
    case Phase::kFastSettle:
      if (s.manual_rate && in_phase >= settle_s_) {
        phase_ = Phase::kFast;
        phase_start_ = s.t;
      }
      return std::nullopt;
    case Phase::kFast:
      add(fast_, s);
      if (in_phase < collect_s_) return std::nullopt;
      phase_ = Phase::kSlowSettle;
      phase_start_ = s.t;
      {
        ServoAsk a;
        a.rate_rad_s[0] = a.rate_rad_s[1] = slow_rad_s_;
        return a;
      }
    case Phase::kSlowSettle:
      if (s.manual_rate && in_phase >= settle_s_) {
        phase_ = Phase::kSlow;
        phase_start_ = s.t;
      }
      return std::nullopt;
    case Phase::kSlow:
      add(slow_, s);
      if (in_phase < collect_s_) return std::nullopt;
      evaluate();
      phase_ = Phase::kDone;
      {
        ServoAsk stop;
        stop.standby = true;
        return stop;
      }
    case Phase::kDone:
      break;
  }
  return std::nullopt;
}

void ReadinessRun::abort(const std::string& why) {
  if (phase_ == Phase::kDone) return;
  aborted_ = why;
  phase_ = Phase::kDone;
  report_ = {{"verdict", "NOT_READY"},
             {"tests", json::array()},
             {"diagnosis", json::array()},
             {"message", "NOT_READY: the readiness run stopped: " + why}};
}

void ReadinessRun::evaluate() {
  json tests = json::array();
  struct Finding {
    std::string component;
    int axis;
    std::string evidence, remedy;
    double score;
    bool serious;
  };
  std::vector<Finding> findings;
  auto verdict_of = [](bool ok) { return ok ? "PASS" : "FAIL"; };
  const double dt_fast = interval(fast_.t), dt_slow = interval(slow_.t);
  for (int i = 0; i < 2; ++i) {
    const int axis = i + 1;
    const std::string n = std::to_string(axis);
    const auto pa = meridian::config::plant_axis(station_, i);
    // 2.3: tach gain and ripple at the fast rate. The tach's volts pair with the encoder's steps after
    // theta_0.
    std::vector<double> tach(fast_.tach[i].begin() + (fast_.tach[i].empty() ? 0 : 1), fast_.tach[i].end());
    const auto tf = meridian::diag::tach_gain_and_ripple(tach, fast_.theta[i], dt_fast);
    const double g_nom = station_.servo().tach_gain_v_rad_s();
    const bool g_ok = std::abs(tf.gain_v_per_rad_s / g_nom - 1.0) <= 0.1;
    const double ripple_max = 0.05 * std::abs(tf.velocity_rad_s);
    const bool r_ok = tf.ripple_rad_s <= ripple_max;
    tests.push_back(
        {{"test", "tachometer gain and ripple"},
         {"section", "2.3"},
         {"axis", axis},
         {"quantities",
          {{"tach_gain_v_per_rad_s", tf.gain_v_per_rad_s}, {"tach_ripple_rad_s", tf.ripple_rad_s}}},
         {"limits",
          {{"tach_gain_v_per_rad_s", {0.9 * g_nom, 1.1 * g_nom}}, {"tach_ripple_rad_s", {0.0, ripple_max}}}},
         {"verdict", verdict_of(g_ok && r_ok)}});
    if (!g_ok)
      findings.push_back({"tachometer", axis,
                          "tach gain " + std::to_string(tf.gain_v_per_rad_s) + " V/(rad/s) against nominal " +
                              std::to_string(g_nom),
                          "tachometer gain off: recalibrate or replace the tachometer",
                          std::abs(std::log(tf.gain_v_per_rad_s / g_nom)), true});
    if (!r_ok)
      findings.push_back(
          {"tachometer", axis,
           "tach ripple " + std::to_string(tf.ripple_rad_s) + " rad/s above " + std::to_string(ripple_max),
           "tachometer ripple high: check its brushes and coupling", std::log(tf.ripple_rad_s / ripple_max),
           false});
    // 2.4: the rate loop at the low rate, as the encoder sees it.
    const double lr = meridian::diag::velocity_ripple(slow_.theta[i], dt_slow);
    const double lr_max = 0.2 * slow_rad_s_;
    tests.push_back({{"test", "low rate performance (rate loop)"},
                     {"section", "2.4"},
                     {"axis", axis},
                     {"quantities",
                      {{"low_rate_velocity_rad_s", meridian::diag::mean_velocity(slow_.theta[i], dt_slow)},
                       {"low_rate_ripple_rad_s", lr}}},
                     {"limits", {{"low_rate_ripple_rad_s", {0.0, lr_max}}}},
                     {"verdict", verdict_of(lr <= lr_max)}});
    if (lr > lr_max)
      findings.push_back({"bearing_friction", axis,
                          "low-rate ripple " + std::to_string(lr) + " rad/s above " + std::to_string(lr_max),
                          "the axis does not run smoothly at low rate: check bearings and friction",
                          std::log(lr / lr_max), false});
    // 2.9: the hydraulic constants from the two runs (the motor rate is the axis rate: D_m is referred to
    // the axis).
    auto point = [&](const Window& w, double dt) {
      meridian::diag::HydraulicPoint p;
      auto m = [&](const std::string& k) { return w.ch.count(k) ? mean(w.ch.at(k)) : NAN; };
      p.p1 = m("p1_" + n);
      p.p2 = m("p2_" + n);
      p.p3 = m("p3_" + n);
      p.p4 = m("p4_" + n);
      p.p5 = m("p5_" + n);
      p.dp1 = m("dp1_" + n);
      p.dp2 = m("dp2_" + n);
      p.q1 = m("q1_" + n);
      p.q2 = m("q2_" + n);
      p.valve_ma = m("valve_current_" + n);
      p.motor_rate_rad_s = meridian::diag::mean_velocity(w.theta[i], dt);
      return p;
    };
    const auto hf = meridian::diag::hydraulic(point(fast_, dt_fast), point(slow_, dt_slow),
                                              pa.motor_displacement_m3_rad());
    json q = json::object(), lim = json::object();
    bool h_ok = hf.valid;
    if (hf.valid) {
      const double measured[] = {hf.kf1, hf.kf2, hf.ke1, hf.ke2, hf.lm, hf.ld, hf.ks};
      const double nominal[] = {pa.filter1_k(),
                                pa.filter2_k(),
                                pa.line1_k(),
                                pa.line2_k(),
                                pa.motor_leakage_m3_s_pa(),
                                pa.damping_leakage_m3_s_pa(),
                                pa.valve_gain()};
      // L_m is judged only where the two readings separate it from L_d: with a 1 % error in the flows
      // moving it by less than 20 %. Else it is reported, not judged (the runs' pressures scale alike).
      const bool lm_judged = hf.lm_sensitivity * 0.01 < 0.2;
      const bool ld_judged = hf.ld_sensitivity * 0.01 < 0.2;
      q["lm_sensitivity"] = hf.lm_sensitivity;
      q["ld_sensitivity"] = hf.ld_sensitivity;
      for (std::size_t k = 0; k < std::size(kHydraulic); ++k) {
        const auto& f = kHydraulic[k];
        q[f.name] = measured[k];
        if ((std::string(f.name) == "lm" && !lm_judged) || (std::string(f.name) == "ld" && !ld_judged))
          continue;
        lim[f.name] = {f.lo * nominal[k], f.hi * nominal[k]};
        const double ratio = measured[k] / nominal[k];
        if (!(ratio >= f.lo && ratio <= f.hi)) {
          h_ok = false;
          char ev[200];
          std::snprintf(ev, sizeof ev, "%s %.4g against nominal %.4g (x%.2f)", f.symbol, measured[k],
                        nominal[k], ratio);
          findings.push_back(
              {f.component, axis, ev, f.remedy, std::abs(std::log(std::max(ratio, 1e-12))), true});
        }
      }
      q["kh"] = hf.kh;
    } else {
      findings.push_back({"hydraulic_pump", axis, "the hydraulic figures could not be computed: " + hf.why,
                          "check the hydraulic supply and its transducers", 10.0, true});
    }
    tests.push_back({{"test", "hydraulic drive system"},
                     {"section", "2.9"},
                     {"axis", axis},
                     {"quantities", q},
                     {"limits", lim},
                     {"verdict", verdict_of(h_ok)},
                     {"rates_rad_s", {fast_rad_s_, slow_rad_s_}}});
  }
  // 2.1 / 2.2: the station's power, from the channels' means and ripples over both runs.
  auto all = [&](const std::string& k, bool rip) {
    std::vector<double> v;
    for (const Window* w : {&fast_, &slow_}) {
      const auto& src = rip ? w->rip : w->ch;
      if (src.count(k)) v.insert(v.end(), src.at(k).begin(), src.at(k).end());
    }
    return mean(v);
  };
  const auto& mo = station_.monitor();
  const double v = all("ac_mains", false), hz = all("ac_mains_freq", false);
  const double v_nom = station_.plant().mains_v_rms(), hz_nom = station_.plant().mains_hz();
  json pq = {{"ac_v_rms", v}, {"ac_frequency_hz", hz}};
  json pl = {{"ac_v_rms", {v_nom * (1 - mo.ac_tolerance()), v_nom * (1 + mo.ac_tolerance())}},
             {"ac_frequency_hz",
              {hz_nom - mo.ac_frequency_tolerance_hz(), hz_nom + mo.ac_frequency_tolerance_hz()}}};
  bool p_ok =
      std::abs(v / v_nom - 1) <= mo.ac_tolerance() && std::abs(hz - hz_nom) <= mo.ac_frequency_tolerance_hz();
  if (!p_ok)
    findings.push_back({"ac_power", 0, "mains " + std::to_string(v) + " V " + std::to_string(hz) + " Hz",
                        "mains out of tolerance: check the supply",
                        std::abs(std::log(v / v_nom)) + std::abs(hz / hz_nom - 1), true});
  for (const auto& [name, nominal] :
       {std::pair{"dc_28v", 28.0}, std::pair{"dc_p15v", 15.0}, std::pair{"dc_n15v", -15.0}}) {
    const double m = all(name, false), r = all(name, true);
    pq[std::string(name) + "_mean"] = m;
    pq[std::string(name) + "_ripple"] = r;
    const bool ok = std::abs(m / nominal - 1) <= mo.dc_tolerance() && r <= mo.dc_ripple_max_v();
    if (!ok) {
      p_ok = false;
      findings.push_back(
          {"dc_power", 0,
           std::string(name) + " mean " + std::to_string(m) + " V, ripple " + std::to_string(r) + " V",
           "DC supply out of tolerance: check the power supply unit",
           std::abs(std::log(std::abs(m / nominal))) + r / mo.dc_ripple_max_v(), true});
    }
  }
  tests.push_back({{"test", "AC and DC power"},
                   {"section", "2.1, 2.2"},
                   {"axis", 0},
                   {"quantities", pq},
                   {"limits", pl},
                   {"verdict", verdict_of(p_ok)}});
  // The diagnosis: the most deviant first.
  std::stable_sort(findings.begin(), findings.end(),
                   [](const Finding& a, const Finding& b) { return a.score > b.score; });
  json diagnosis = json::array();
  bool serious = false, any = false;
  std::string message;
  for (const auto& f : findings) {
    any = true;
    serious = serious || f.serious;
    diagnosis.push_back({{"component", f.component},
                         {"axis", f.axis},
                         {"evidence", f.evidence},
                         {"severity", f.serious ? "SERIOUS" : "WARNING"}});
    message += (message.empty() ? "" : "; ") +
               (f.axis ? "axis " + std::to_string(f.axis) + ": " : std::string()) + f.remedy + " (" +
               f.evidence + ")";
  }
  const std::string verdict = serious ? "NOT_READY" : any ? "DEGRADED" : "READY";
  report_ = {{"verdict", verdict},
             {"tests", tests},
             {"diagnosis", diagnosis},
             {"message", verdict + ": " + (message.empty() ? "every figure within its limits" : message)}};
}

}  // namespace meridian::monitor
