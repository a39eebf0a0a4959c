#include "alarm_catalogue.hpp"

#include <iterator>

namespace meridian::monitor {

namespace {

using S = Severity;
using A = Action;

// Debounce and clear times are the monitor's (its own rules); a service's report is taken as it comes
// (the service debounced it), so they are 0 there.
constexpr AlarmRule kRules[] = {
    // Hydraulics (report 2.9: P1..P5, the filter drops and flows on the health channels).
    {"hyd.supply_low.*", "hydraulic_pump", S::kCritical, A::kStandby, "monitor",
     "P1 of the axis (`p1_N`) below `monitor.supply_min_fraction` of `plant.axis[N].supply_pressure_pa` for "
     "0.5 s",
     "P1 above that limit plus 2 % of the supply for 2 s",
     "hydraulic supply pressure low: check the pump, its drive and the relief valve; the antenna is braked",
     0.5, 2.0},
    {"hyd.pressure_filter.*", "pressure_filter", S::kSerious, A::kNone, "monitor",
     "the pressure filter's resistance dP1/Q1^2 above `monitor.filter_max_factor` times "
     "`plant.axis[N].filter1_k`, "
     "measured while Q1 is at least a tenth of the rated flow, for 2 s",
     "the resistance below 90 % of that limit for 5 s",
     "pressure filter clogging: change the filter element at the next maintenance", 2.0, 5.0},
    {"hyd.return_filter.*", "return_filter", S::kSerious, A::kNone, "monitor",
     "the return filter's resistance dP2/Q2^2 above `monitor.filter_max_factor` times "
     "`plant.axis[N].filter2_k`, "
     "measured while Q2 is at least a tenth of the rated flow, for 2 s",
     "the resistance below 90 % of that limit for 5 s",
     "return filter clogging: change the filter element at the next maintenance", 2.0, 5.0},
    {"oil.warm", "hydraulic_cooling", S::kWarning, A::kNone, "monitor",
     "oil temperature (`oil_temp`) above `monitor.oil_warning_c` for 5 s", "2 degC below that for 10 s",
     "hydraulic oil warm: check the oil cooler and its fan; avoid long fast slews", 5.0, 10.0},
    {"oil.hot", "hydraulic_cooling", S::kCritical, A::kStandby, "monitor",
     "oil temperature above `monitor.oil_critical_c` for 2 s", "2 degC below that for 10 s",
     "hydraulic oil over temperature: the antenna is braked; let the oil cool and check the cooler", 2.0,
     10.0},
    {"oil.cooler", "hydraulic_cooling", S::kWarning, A::kNone, "monitor",
     "the oil cooler's effectiveness ((`oil_temp` - `oil_cooler_out`) / (`oil_temp` - `ambient_temp`), "
     "measured while the oil is `monitor.cooler_min_excess_c` above the air) below "
     "`monitor.cooler_min_fraction` of `plant.oil_cooler_effectiveness` for 30 s",
     "above that limit over 0.9 for 30 s",
     "the oil cooler removes too little heat: check its fan, fins and coolant flow before a long pass", 30.0,
     30.0},
    // Power (report 2.1, 2.2).
    {"power.ac_voltage", "ac_power", S::kSerious, A::kNone, "monitor",
     "mains V_rms (`ac_mains`) outside `plant.mains_v_rms` +/- `monitor.ac_tolerance` for 2 s",
     "inside the band narrowed by 1 % of nominal for 5 s", "mains voltage out of tolerance: check the supply",
     2.0, 5.0},
    {"power.ac_frequency", "ac_power", S::kSerious, A::kNone, "monitor",
     "mains frequency (`ac_mains_freq`) outside `plant.mains_hz` +/- `monitor.ac_frequency_tolerance_hz` for "
     "2 s",
     "inside the band narrowed by 0.1 Hz for 5 s",
     "mains frequency out of tolerance: check the supply or generator", 2.0, 5.0},
    {"power.dc_28v", "dc_power", S::kSerious, A::kNone, "monitor",
     "the 28 V supply's mean (`dc_28v`) off nominal by more than `monitor.dc_tolerance`, or its ripple above "
     "`monitor.dc_ripple_max_v`, for 2 s",
     "inside the band narrowed by 1 % for 5 s", "28 V supply out of tolerance: check the power supply unit",
     2.0, 5.0},
    {"power.dc_p15v", "dc_power", S::kSerious, A::kNone, "monitor", "as `power.dc_28v`, for `dc_p15v`",
     "as `power.dc_28v`", "+15 V supply out of tolerance: check the power supply unit", 2.0, 5.0},
    {"power.dc_n15v", "dc_power", S::kSerious, A::kNone, "monitor", "as `power.dc_28v`, for `dc_n15v`",
     "as `power.dc_28v`", "-15 V supply out of tolerance: check the power supply unit", 2.0, 5.0},
    // Safety chain and hardware.
    {"interlock.open", "interlock", S::kCritical, A::kStandby, "monitor",
     "the hardware reports a safety interlock open (health or encoder sample)", "interlocks closed for 1 s",
     "safety interlock open: the antenna is braked; find out who opened it before closing it", 0.0, 1.0},
    {"breaker.tripped", "breaker", S::kSerious, A::kNone, "monitor", "the hardware reports a breaker tripped",
     "breakers closed for 1 s", "a breaker tripped: find the cause before resetting it", 0.0, 1.0},
    {"link.down", "hardware_link", S::kCritical, A::kNone, "monitor",
     "the gateway reports the hardware link down, or no encoder sample for `monitor.link_timeout_s` while "
     "the "
     "gateway is alive, for 0.5 s (station time: a lockstep run's end, when the sim stops, is not a link "
     "loss)",
     "encoder samples arrive again with the link up for 1 s",
     "hardware link down: the servo brakes on its stale encoder; check the gateway's log and the link", 0.5,
     1.0},
    {"hw.watchdog", "hardware_watchdog", S::kSerious, A::kNone, "monitor",
     "the hardware's drive watchdog tripped (no valid drive for 200 ms) while a servo is alive",
     "the watchdog "
     "rearmed for 1 s",
     "hardware watchdog tripped: drives do not reach the hardware in time; check the servo's loop and the "
     "link",
     0.2, 1.0},
    {"limit.*", "limit_switch", S::kSerious, A::kNone, "monitor",
     "a limit switch of axis N is made (`limit_pos` or `limit_neg` on the encoder sample)",
     "released for 1 s",
     "axis beyond its software limit: drive it back in MANUAL_RATE and find out why it went there", 0.0, 1.0},
    // The station's own health.
    {"service.*.lost", "service", S::kSerious, A::kNone, "monitor",
     "a service's meridian/system/state writer lost its liveliness (1 s lease) or unmatched without a "
     "STOPPED "
     "state: killed, frozen or cut off",
     "the service writes its state again (restarted)",
     "a station service is gone: restart it (the deployment's supervisor restarts it on its own)", 0.0, 0.0},
    {"service.*.restarted", "service", S::kWarning, A::kNone, "monitor",
     "a service's state arrives from another process (pid or host) while the one before never said "
     "goodbye (STOPPED): it crashed, was killed or cut off, and runs again (often too soon for "
     "service.*.lost)",
     "at once: latched until acknowledged",
     "a station service ended without stopping and was started again: read its log for why", 0.0, 0.0},
    {"servo.overruns", "servo_loop", S::kWarning, A::kNone, "monitor",
     "more than `monitor.overruns_max` servo overruns within `monitor.overrun_window_s`",
     "no more than that many within the window",
     "the servo loop misses its period: the machine is overloaded", 0.0, 0.0},
    {"servo.latency", "servo_loop", S::kWarning, A::kNone, "monitor",
     "the servo's compute p99 above `monitor.loop_budget_fraction` of its period for 5 s",
     "below 80 % of that for "
     "10 s",
     "the servo's loop is slow: the machine is overloaded", 5.0, 10.0},
    {"monitor.action_failed", "servo", S::kCritical, A::kNone, "monitor",
     "the servo refused or did not answer within 2 s a safety action the monitor asked for",
     "the safety action is done, or the alarm that asked for it is cleared",
     "a safety action was not carried out: stop the antenna by hand (emergency stop) and check the servo",
     0.0, 0.0},
    // Conditions the services report on meridian/alarm.
    {"servo.fault", "servo", S::kCritical, A::kNone, "meridian-servo",
     "the servo entered FAULT: encoder implausible beyond `stale_brake_s`, drive stall or runaway, watchdog "
     "tripped "
     "while driving, interlock open (the text names the cause and the axis)",
     "the operator's reset is accepted (`meridianctl reset`)",
     "servo in FAULT: brakes set, valves off; remove the cause, then `meridianctl reset`", 0.0, 0.0},
    {"servo.input_brake", "servo", S::kSerious, A::kNone, "meridian-servo",
     "the servo braked for an input stale or invalid beyond `stale_brake_s` (the text gives its age, the "
     "loop's "
     "jitter and overruns)",
     "the servo is in an active mode again with good inputs",
     "the servo braked for a missing input: see the text", 0.0, 0.0},
    {"servo.duplicate", "service", S::kSerious, A::kNone, "meridian-servo",
     "another servo of the antenna started earlier: this one stands by", "the other servo is gone",
     "two servos for one antenna: stop the one that should not run", 0.0, 0.0},
    {"servo.second_encoder", "service", S::kSerious, A::kNone, "meridian-servo",
     "encoder samples of the antenna from a second writer", "never (once per run)",
     "two gateways publish this antenna's encoder: stop the one that should not run", 0.0, 0.0},
    {"time.clock_offset.*", "host_clock", S::kSerious, A::kNone, "monitor",
     "a host's clock differs from the hardware's stamps by more than `monitor.clock_offset_max_s` "
     "(`time.clock_offset.<host>`; real time: its processes' ServiceState stamps of the host's clock "
     "against the encoder frames', each less its least latency over 10 s)",
     "the offset is back within 80 % of the bound",
     "a host's clock is off: the servo misjudges the age of commands stamped there (it may hold or brake); "
     "check chrony or PTP on that host (docs/deploy.md)",
     3.0, 5.0},
    {"launch.crash_loop.*", "service", S::kSerious, A::kNone, "meridian-launcher",
     "a process placed on a host ended `supervision.crash_loop_exits` times within `crash_loop_window_s` "
     "(`launch.crash_loop.<service>`): its host's launcher stopped restarting it (the text names the host, "
     "how it ended and its log file)",
     "the host's launcher starts again (`./meridian up`)",
     "a station process keeps failing: read its log, remove the cause, then restart the host's launcher", 0.0,
     0.0},
    {"launch.frozen.*", "service", S::kSerious, A::kNone, "meridian-launcher",
     "a process placed on a host was alive but silent for `supervision.watchdog_s` (no ServiceState "
     "heartbeat): stopped or stuck whole (`launch.frozen.<service>`); its launcher killed it to be started "
     "again (the text names the process, its pid, the host and the silence). The one way a frozen monitor "
     "is named: its successor takes the alarm over",
     "its next instance has been heard for 5 s (or `watchdog_s` if longer)",
     "a station process froze: read its log around the time; if it recurs, look for what stops it (a "
     "debugger, a stalled disk, memory pressure)",
     0.0, 0.0},
    {"launch.unmatched.*", "service", S::kSerious, A::kNone, "meridian-launcher",
     "with DDS Security, a process placed on a host still lacked an input whose writer of its antenna runs, "
     "after its launcher started it again three times (`launch.unmatched.<service>`; the text names the "
     "process, its host and the topics)",
     "the process has every input",
     "a station process cannot hear one of its inputs: check its and the writer's certificates and "
     "permissions (docs/security.md); restarting the writer's process may cure it",
     0.0, 0.0},
    {"gateway.duplicate", "service", S::kSerious, A::kNone, "meridian-gateway",
     "another gateway of the antenna started earlier: this one stands by", "the other gateway is gone",
     "two gateways for one antenna: stop the one that should not run", 0.0, 0.0},
    {"gateway.second_drive", "service", S::kSerious, A::kNone, "meridian-gateway",
     "drive samples from a second writer", "never (once per run)",
     "two servos write this antenna's drive: stop the one that should not run", 0.0, 0.0},
    {"pointing.table", "pointing", S::kSerious, A::kNone, "meridian-pointing",
     "a predict table was refused (wholly before now, rows not at 1 s, not finite, too short)", "a new plan",
     "a predict table was refused: the plan in flight, if any, stays; see the text", 0.0, 0.0},
    {"pointing.*", "pointing", S::kWarning, A::kNone, "meridian-pointing",
     "a plan announces a stretch it cannot fly as asked (`pointing.<EVENT>.<n>`: RATE, ACCEL, KEYHOLE, "
     "XY_KEYHOLE, "
     "LAG, WRAP_RANGE, LIMIT, END; the plan's severity when higher)",
     "the next plan", "the pass is flown as planned and announced: see the text for the stretch", 0.0, 0.0},
    {"autotrack.signal", "receiver", S::kWarning, A::kNone, "meridian-autotrack",
     "loss of signal (the text gives "
     "the cause)",
     "signal acquired", "loss of signal: the servo coasts, then PROGRAM on the predicts or holds", 0.0, 0.0},
};

constexpr Component kComponents[] = {
    {"pressure_filter", "the hydraulic pressure filter (K_f1)"},
    {"return_filter", "the hydraulic return filter (K_f2)"},
    {"supply_line", "the supply line from the pump to the valve (K_e1)"},
    {"return_line", "the return line from the valve (K_e2)"},
    {"hydraulic_pump", "the pump and its relief valve (P1)"},
    {"hydraulic_motor", "the hydraulic motor, its internal leakage (L_m)"},
    {"damping_valve", "the damping valve across the motor (L_d)"},
    {"servo_valve", "the servo valve (K_s)"},
    {"tachometer", "the tachometer (gain, ripple)"},
    {"bearing_friction", "the axis bearings (breakaway and Coulomb friction)"},
    {"brake", "the axis brake"},
    {"synchro", "the synchro (coarse angle, alignment)"},
    {"encoder", "the encoder"},
    {"receiver", "the tracking receiver (error sensitivity, noise, signal)"},
    {"ac_power", "mains supply"},
    {"dc_power", "the DC supplies"},
    {"hydraulic_cooling", "the oil cooler"},
    {"interlock", "the safety interlock chain"},
    {"breaker", "the breakers"},
    {"hardware_link", "the link between the gateway and the hardware"},
    {"hardware_watchdog", "the hardware's drive watchdog"},
    {"limit_switch", "the limit switches"},
    {"service", "a station process"},
    {"host_clock", "a station host's clock (chrony or PTP)"},
    {"servo_loop", "the servo's loop timing"},
    {"servo", "the servo's own decisions"},
    {"pointing", "the pass plan"},
};

bool matches(std::string_view pattern, std::string_view code) {
  const auto star = pattern.find('*');
  if (star == std::string_view::npos) return pattern == code;
  const auto head = pattern.substr(0, star);
  const auto tail = pattern.substr(star + 1);
  if (code.size() <= head.size() + tail.size()) return false;
  if (code.substr(0, head.size()) != head) return false;
  return code.substr(code.size() - tail.size()) == tail;
}

}  // namespace

const char* severity_name(Severity s) {
  switch (s) {
    case Severity::kInfo:
      return "INFO";
    case Severity::kWarning:
      return "WARNING";
    case Severity::kSerious:
      return "SERIOUS";
    case Severity::kCritical:
      return "CRITICAL";
  }
  return "?";
}

const char* action_name(Action a) {
  switch (a) {
    case Action::kNone:
      return "NONE";
    case Action::kStandby:
      return "STANDBY";
    case Action::kStow:
      return "STOW";
  }
  return "?";
}

std::span<const AlarmRule> catalogue() { return kRules; }
std::span<const Component> components() { return kComponents; }

const AlarmRule* find_rule(std::string_view code) {
  // Exact codes first, then patterns in catalogue order (pointing.table before pointing.*).
  for (const auto& r : kRules)
    if (r.code == code) return &r;
  for (const auto& r : kRules)
    if (matches(r.code, code)) return &r;
  return nullptr;
}

std::string catalogue_markdown() {
  std::string s =
      "# Alarms\n\n"
      "Generated from `services/monitor/alarm_catalogue.cpp` by `meridian-monitor --catalogue`; a test keeps "
      "it\n"
      "current. The monitor (`services/monitor/README.md`) owns every alarm: services report conditions on\n"
      "`meridian/alarm`, the monitor evaluates its own rules on the health, encoder, state and loop topics,\n"
      "debounces, latches and records them (SQLite) and publishes one record per antenna and code on\n"
      "`meridian/monitor/alarm`. A reported condition takes the higher of its own and the catalogue's "
      "severity.\n\n"
      "An alarm is ACTIVE while its condition holds and nobody acknowledged it, ACKED when acknowledged "
      "while it\n"
      "holds, LATCHED when it cleared unacknowledged; it leaves (NORMAL) only acknowledged and clear. A "
      "mute\n"
      "(shelve) has a user, a reason and an end; a muted alarm is still evaluated, recorded and takes its "
      "safety\n"
      "action. The safety action is asked of the servo through its mode command; the servo decides and "
      "answers,\n"
      "and the answer is in the alarm's record (`action_result`).\n\n"
      "`N` in a code is the axis (1 or 2). Debounce: how long the condition holds before it is raised; "
      "clear: how\n"
      "long it is gone before it is cleared (the monitor's own rules; the station file's `monitor.limit` "
      "can\n"
      "replace a channel's band and times).\n\n"
      "| code | component | severity | action | source | raised when | cleared when | debounce / clear s | "
      "operator text |\n"
      "| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  auto fmt = [](double v) {
    std::string t = std::to_string(v);
    while (!t.empty() && t.back() == '0') t.pop_back();
    if (!t.empty() && t.back() == '.') t.pop_back();
    return t;
  };
  for (const auto& r : kRules) {
    std::string code = r.code;
    for (std::size_t p; (p = code.find('*')) != std::string::npos;) code.replace(p, 1, "<name>");
    if (code.starts_with("hyd.") || code == "limit.<name>") code.replace(code.size() - 6, 6, "N");
    s += "| `" + code + "` | " + r.component + " | " + severity_name(r.severity) + " | " +
         action_name(r.action) + " | " + r.source + " | " + r.raises + " | " + r.clears + " | " +
         fmt(r.debounce_s) + " / " + fmt(r.clear_s) + " | " + r.text + " |\n";
  }
  s += "\n## Components\n\n| component | what |\n| --- | --- |\n";
  for (const auto& c : kComponents) s += std::string("| `") + c.name + "` | " + c.what + " |\n";
  return s;
}

}  // namespace meridian::monitor
