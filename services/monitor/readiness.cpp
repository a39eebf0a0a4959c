#include "readiness.hpp"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>

#include "diag/burst_analysis.hpp"
#include "diag/readiness.hpp"
#include "pointing/mount.hpp"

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

std::string say(const char* f, ...) __attribute__((format(printf, 1, 2)));
std::string say(const char* f, ...) {
  char buf[300];
  va_list ap;
  va_start(ap, f);
  std::vsnprintf(buf, sizeof buf, f, ap);
  va_end(ap);
  return buf;
}

/// The standard error of the mean of `v` (NaN for fewer than two values).
double standard_error(const std::vector<double>& v) {
  if (v.size() < 2) return NAN;
  const double m = mean(v);
  double ss = 0;
  for (double x : v) ss += (x - m) * (x - m);
  const auto n = static_cast<double>(v.size());
  return std::sqrt(ss / (n - 1) / n);
}

/// The k-th of n consecutive, equal parts of `v`.
std::vector<double> part(const std::vector<double>& v, std::size_t k, std::size_t n) {
  const std::size_t a = v.size() * k / n, b = v.size() * (k + 1) / n;
  return {v.begin() + static_cast<std::ptrdiff_t>(a), v.begin() + static_cast<std::ptrdiff_t>(b)};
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

// Fewer samples than this between the creep's start and the break: the break is not located.
constexpr std::size_t kBreakawayMinSamples = 6;
// The report's sampling: 2.5, 1000 tach samples at 800 Hz after the brakes; 2.6, 500 pairs at 100 Hz.
constexpr double kBrakeRecordHz = 800, kCreepRecordHz = 100, kBreakawayRecordHz = 800;
constexpr std::uint32_t kBrakeRecordCount = 1000, kBreakawayRecordCount = 4000;
// 2.6 starts from a structure whose ringing has died away: at least this many of its decay times.
constexpr double kRestDecayTimes = 5.0;
// 2.1 / 2.2: 300 samples at 12 kHz of the mains and of each DC supply.
constexpr double kPowerBurstHz = 12000;
constexpr std::uint32_t kPowerBurstCount = 300;
// An ask the servo has not taken is made again this often (until ask_timeout_s_), s.
constexpr double kReaskS = 1.0;
// The hydraulic runs are cut into this many blocks to see the leakages' scatter (2.9).
constexpr std::size_t kLeakageBlocks = 4;
// How long the asks wait for the monitor's mode writer to match the servo before they time out as usual.
constexpr double kUnheardMaxS = 300.0;
// How long past a recording's own length the run waits for it before judging from the frames, s.
constexpr double kRecordingGraceS = 5.0;
// A run stopped early measures each axis's supply pressure P1 over this much of its last frames, s: as long
// as hyd.supply_low's debounce (0.5 s), so that a run stopped by that alarm has a low supply in most of
// the frames it takes the median of (over 1 s the median was the nominal pressure's whenever the run had
// seen one frame fewer of the loss than the alarm).
constexpr double kSupplyWindowS = 0.5;
constexpr const char* kPumpRemedy =
    "the pump does not deliver its pressure: check the pump, its drive and its relief valve";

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

std::string pump_evidence(double p1, double p1_nom) {
  return say("supply pressure P1 %.4g Pa against nominal %.4g (x%.2f)", p1, p1_nom, p1 / p1_nom);
}

const char* mode_name(SeenMode m) {
  switch (m) {
    case SeenMode::kStandby:
      return "STANDBY";
    case SeenMode::kManualRate:
      return "MANUAL_RATE";
    case SeenMode::kManualPosition:
      return "MANUAL_POSITION";
    case SeenMode::kTest:
      return "TEST";
    case SeenMode::kOther:
      break;
  }
  return "another mode";
}

}  // namespace

ReadinessRun::ReadinessRun(const meridian::config::Station& station) : station_(station) {
  const auto& mo = station.monitor();
  const double limit = station.servo().manual_rate_limit_deg_s();
  const double fast = std::min(mo.readiness_fast_deg_s(), limit);
  fast_rad_s_ = fast * meridian::config::kDegToRad;
  slow_rad_s_ = fast_rad_s_ / 4.0;
  creep_rad_s_ = std::min(mo.readiness_creep_deg_s(), limit) * meridian::config::kDegToRad;
  step_rad_ = mo.readiness_step_deg() * meridian::config::kDegToRad;
  // The rest before 2.6: the structure's first mode (motor locked) rings down as exp(-t / tau), tau =
  // 1 / (zeta 2 pi f) by the nominal plant, and a count of ringing is some 20 % of the breakaway torque
  // that the encoder cannot see.
  for (int i = 0; i < 2; ++i) {
    const auto pa = meridian::config::plant_axis(station, i);
    const double decay_s = 1.0 / (std::max(pa.structure_damping(), 1e-3) * 2.0 * M_PI * pa.locked_rotor_hz());
    rest_min_s_ = std::clamp(kRestDecayTimes * decay_s, rest_min_s_, rest_max_s_);
  }
  // The brake hold test: the drive against the set brakes that, by the nominal plant, holds the motors at
  // the test torque. The motor stands still, so the valve's flow all goes into the leakages:
  //   K_s i sqrt(P_s - P_r - p) = L_m (P_r + p) + L_d p,  p = T / D_m.
  for (int i = 0; i < 2; ++i) {
    const auto pa = meridian::config::plant_axis(station, i);
    hold_torque_nm_[i] = mo.brake_test_fraction() * (pa.static_friction_nm() + pa.brake_torque_nm());
    const double p = hold_torque_nm_[i] / pa.motor_displacement_m3_rad();
    const double head = pa.supply_pressure_pa() - pa.return_pressure_pa() - p;
    if (!(hold_torque_nm_[i] > 0) || head < 0.1 * pa.supply_pressure_pa())
      continue;  // not reachable: not run
    const double ma =
        (pa.motor_leakage_m3_s_pa() * (pa.return_pressure_pa() + p) + pa.damping_leakage_m3_s_pa() * p) /
        (pa.valve_gain() * std::sqrt(head));
    hold_ma_[i] = std::min(ma, station.servo().drive_limit_ma());
  }
  hold_s_ = std::max(hold_ma_[0], hold_ma_[1]) / station.servo().brake_test_ramp_ma_s() +
            station.servo().brake_test_hold_s();
  brake_tested_ = hold_ma_[0] == 0 && hold_ma_[1] == 0;
  if (station.receiver().has_boresight()) {
    // The tower's axis angles by the nominal mount (its errors are what 2.7's null shows).
    const auto& b = station.receiver().boresight();
    const auto kind = station.mount().type() == meridian::config::XY ? meridian::pointing::MountKind::kXy
                                                                     : meridian::pointing::MountKind::kAzEl;
    const auto axes = meridian::pointing::axes_from_direction(
        kind, meridian::pointing::direction_from_azel(b.az_deg() * meridian::config::kDegToRad,
                                                      b.el_deg() * meridian::config::kDegToRad));
    tower_rad_[0] = axes[0];
    tower_rad_[1] = axes[1];
    offset_rad_ = b.offset_deg() * meridian::config::kDegToRad;
    has_tower_ = true;
  }
}

ServoAsk ReadinessRun::start(TaiNs now) {
  phase_start_ = now;
  entered_ = false;
  ServoAsk a;
  if (has_tower_) {
    phase_ = Phase::kToTower;
    a.mode = SeenMode::kManualPosition;
    a.value[0] = tower_rad_[0];
    a.value[1] = tower_rad_[1];
  } else {
    phase_ = Phase::kRest;  // STANDBY
  }
  last_ask_ = a;
  last_ask_at_ = now;
  return a;
}

bool ReadinessRun::arrived(const FrameSample& s, const double target[2]) const {
  // The servo's own band for arrived (STOW): 2.7 averages the angles it then holds.
  const double band = station_.servo().settle_band_deg() * meridian::config::kDegToRad;
  return std::abs(s.angle_rad[0] - target[0]) < band && std::abs(s.angle_rad[1] - target[1]) < band;
}

ServoAsk ReadinessRun::to_slow_run(const FrameSample& s) {
  return go(Phase::kSlowSettle, s, SeenMode::kManualRate, slow_rad_s_, slow_rad_s_);
}

ServoAsk ReadinessRun::to_rest(const FrameSample& s) {
  rest_.t.clear();
  for (auto& th : rest_.theta) th.clear();
  return go(Phase::kRest, s, SeenMode::kStandby, 0, 0);
}

ServoAsk ReadinessRun::go(Phase next, const FrameSample& s, SeenMode mode, double v0, double v1) {
  phase_ = next;
  phase_start_ = s.t;
  entered_ = false;
  ServoAsk a;
  a.mode = mode;
  a.value[0] = v0;
  a.value[1] = v1;
  last_ask_ = a;
  last_ask_at_ = s.t;
  return a;
}

ReadinessRun::Window ReadinessRun::block(const Window& w, std::size_t k, std::size_t n) {
  Window b;
  b.t = part(w.t, k, n);
  for (int i = 0; i < 2; ++i) {
    b.theta[i] = part(w.theta[i], k, n);
    b.tach[i] = part(w.tach[i], k, n);
    b.error[i] = part(w.error[i], k, n);
  }
  for (const auto& [key, v] : w.ch) b.ch[key] = part(v, k, n);
  for (const auto& [key, v] : w.rip) b.rip[key] = part(v, k, n);
  return b;
}

void ReadinessRun::add(Window& w, const FrameSample& s) {
  w.t.push_back(static_cast<double>(s.t) * 1e-9);
  for (int i = 0; i < 2; ++i) {
    w.theta[i].push_back(s.angle_rad[i]);
    w.tach[i].push_back(s.tach_v[i]);
  }
  for (const auto& [k, v] : s.channel) w.ch[k].push_back(v);
  for (const auto& [k, v] : s.ripple) w.rip[k].push_back(v);
  if (s.have_receiver)  // error volts are averaged on their own (2.7): a frame without them adds none
    for (int i = 0; i < 2; ++i) w.error[i].push_back(s.error_v[i]);
}

void ReadinessRun::unheard(TaiNs now) {
  if (phase_ == Phase::kDone || entered_) return;
  if (unheard_last_ != 0 && now > unheard_last_) unheard_s_ += seconds(now - unheard_last_);
  unheard_last_ = now;
  if (unheard_s_ > kUnheardMaxS) return;
  phase_start_ = now;
  last_ask_at_ = now - meridian::time::nanoseconds(kReaskS);
}

std::optional<ServoAsk> ReadinessRun::frame(const FrameSample& s) {
  if (phase_ == Phase::kDone) return std::nullopt;
  for (int i = 0; i < 2; ++i) {  // what a run stopped early still measures (abort)
    const auto it = s.channel.find("p1_" + std::to_string(i + 1));
    if (it == s.channel.end() || !std::isfinite(it->second)) continue;
    auto& recent = p1_recent_[i];
    recent.emplace_back(s.t, it->second);
    while (!recent.empty() && seconds(s.t - recent.front().first) > kSupplyWindowS) recent.pop_front();
  }
  ServoAsk stop;  // STANDBY
  if (!s.available) {
    abort("an axis became unavailable during the run");
    return stop;
  }
  // The mode this phase's ask puts the servo in.
  SeenMode want = SeenMode::kManualRate;
  if (phase_ == Phase::kBrake || phase_ == Phase::kRest || phase_ == Phase::kAwaitRecordings)
    want = SeenMode::kStandby;
  if (phase_ == Phase::kHold || phase_ == Phase::kToTower || phase_ == Phase::kTowerNull ||
      phase_ == Phase::kTowerOffset || phase_ == Phase::kTowerOffsetCollect)
    want = SeenMode::kManualPosition;
  if (phase_ == Phase::kPositionStep || phase_ == Phase::kBrakeHold) want = SeenMode::kTest;
  if (!entered_) {
    if (s.mode != want) {
      if (phase_ == Phase::kBrake) add(brake_, s);  // the speed before the brakes
      if (seconds(s.t - phase_start_) <= ask_timeout_s_) {
        // The servo may refuse an ask for a moment (an encoder sample late on a loaded machine): the same
        // ask again every second. Not a TEST step, which is relative: a second one could add to the first.
        // The brake hold test may be asked again: the servo takes it from STANDBY only.
        if ((want == SeenMode::kTest && !last_ask_.brake_test) || seconds(s.t - last_ask_at_) < kReaskS)
          return std::nullopt;
        last_ask_at_ = s.t;
        return last_ask_;
      }
      abort(std::string("the servo did not enter ") + mode_name(want) + " within " +
            std::to_string(static_cast<int>(ask_timeout_s_)) + " s");
      return stop;
    }
    entered_ = true;
    entered_at_ = s.t;
  } else if (s.mode != want) {
    // The servo ends the brake hold test by itself, braked: held, or at once on a slip.
    if (phase_ == Phase::kBrakeHold && s.mode == SeenMode::kStandby) {
      hold_end_at_ = s.t;
      collected_.insert(Phase::kBrakeHold);
      servo_slipped_axis_ = s.brake_test_slipped_axis;
      return finish(s);
    }
    abort(std::string("the servo left ") + mode_name(want) + " for " + mode_name(s.mode) +
          " during the run (a safety action, an operator or a fault)");
    return s.mode == SeenMode::kStandby ? std::nullopt : std::optional<ServoAsk>(stop);
  }
  const double in_phase = seconds(s.t - phase_start_), since = seconds(s.t - entered_at_);
  switch (phase_) {
    case Phase::kToTower:
    case Phase::kTowerOffset: {
      // 2.7: onto the tower (then off it), settled for settle_s before the volts are taken.
      const double off[2] = {tower_rad_[0] + offset_rad_, tower_rad_[1] + offset_rad_};
      const double* target = phase_ == Phase::kToTower ? tower_rad_ : off;
      if (!arrived(s, target)) entered_at_ = s.t;  // the settling starts on arrival
      if (seconds(s.t - entered_at_) >= settle_s_) {
        phase_ = phase_ == Phase::kToTower ? Phase::kTowerNull : Phase::kTowerOffsetCollect;
        phase_start_ = s.t;
      } else if (in_phase > tower_max_s_) {
        abort("the antenna did not settle on the boresight tower within " +
              std::to_string(static_cast<int>(tower_max_s_)) + " s");
        return stop;
      }
      return std::nullopt;
    }
    case Phase::kTowerNull:
      add(tower_null_, s);
      if (in_phase < tower_collect_s_) return std::nullopt;
      return go(Phase::kTowerOffset, s, SeenMode::kManualPosition, tower_rad_[0] + offset_rad_,
                tower_rad_[1] + offset_rad_);
    case Phase::kTowerOffsetCollect:
      add(tower_offset_, s);
      if (in_phase < tower_collect_s_) return std::nullopt;
      collected_.insert(phase_);
      return to_rest(s);
    case Phase::kSlowSettle:
    case Phase::kFastSettle:
      if (since >= settle_s_) {
        phase_ = phase_ == Phase::kSlowSettle ? Phase::kSlow : Phase::kFast;
        phase_start_ = s.t;
      }
      return std::nullopt;
    case Phase::kSlow:
      add(slow_, s);
      // 2.1 / 2.2 as the report takes them: a burst of the mains and of each DC supply, 300 samples at
      // 12 kHz, while the drive runs.
      if (slow_.t.size() == 1)
        for (const char* ch : {"ac_mains", "dc_28v", "dc_p15v", "dc_n15v"})
          ask_record("power", ch, kPowerBurstHz, kPowerBurstCount, s.t);
      if (in_phase < collect_s_) return std::nullopt;
      collected_.insert(phase_);
      return go(Phase::kFastSettle, s, SeenMode::kManualRate, fast_rad_s_, fast_rad_s_);
    case Phase::kFast:
      add(fast_, s);
      if (in_phase < collect_s_) return std::nullopt;
      collected_.insert(phase_);
      // 2.5 as the report takes it: the tach at 800 Hz through the stop, recorded by the hardware.
      for (const char* ch : {"tach1", "tach2"})
        ask_record("brake", ch, kBrakeRecordHz, kBrakeRecordCount, s.t - meridian::time::nanoseconds(0.1));
      return go(Phase::kBrake, s, SeenMode::kStandby, 0, 0);
    case Phase::kBrake:
      // 2.5: from the ask (the constant speed before the brakes) until the antenna has stopped; the brakes
      // are set from the first frame the servo reports STANDBY.
      if (brake_at_ < 0) brake_at_ = static_cast<long>(brake_.t.size());
      add(brake_, s);
      if (since < brake_s_) return std::nullopt;
      collected_.insert(phase_);
      return go(Phase::kHold, s, SeenMode::kManualPosition, s.angle_rad[0], s.angle_rad[1]);
    case Phase::kRest: {
      // 2.6 starts the run from rest, before any stop has set the structure ringing (its spring torque
      // adds to the drive on a stuck motor: a count of ringing is some 20 % of the breakaway torque):
      // STANDBY for rest_min_s_ at least, and until the encoders have stayed within two counts for the
      // last half second (or rest_max_s_).
      add(rest_, s);
      bool quiet = rest_.t.size() >= 10 && since >= rest_min_s_;
      for (int i = 0; i < 2 && quiet; ++i) {
        const double lsb =
            2.0 * M_PI /
            std::ldexp(1.0, static_cast<int>(meridian::config::plant_axis(station_, i).encoder_bits()));
        const auto& th = rest_.theta[i];
        const auto [lo, hi] = std::minmax_element(th.end() - 10, th.end());
        quiet = *hi - *lo <= 4.0 * lsb;
      }
      if (!quiet && in_phase < rest_max_s_) return std::nullopt;
      if (ask_creep_at_ != 0) {
        // The brakes last, on a structure at rest again, so that no run before sees the test: the encoder
        // and the motor pressure at 100 Hz from creep_rest_s_ before the ask to a second past its end.
        brake_tested_ = true;
        const auto count =
            static_cast<std::uint32_t>(std::ceil((creep_rest_s_ + hold_s_ + 1.0) * kCreepRecordHz));
        for (const char* ch : {"encoder1", "encoder2", "dp_motor1", "dp_motor2", "tach1", "tach2"})
          ask_record("hold", ch, kCreepRecordHz, std::min<std::uint32_t>(count, 4096),
                     s.t - meridian::time::nanoseconds(creep_rest_s_));
        ask_hold_at_ = s.t;
        ServoAsk a = go(Phase::kBrakeHold, s, SeenMode::kTest, hold_ma_[0], hold_ma_[1]);
        a.brake_test = true;
        last_ask_ = a;
        return a;
      }
      // 2.6: encoder and motor pressure pairs as the report takes them, at 800 Hz rather than its 100 Hz
      // (the break lasts a few milliseconds), with the tach that shows the motor turn, recorded from rest
      // (the last creep_rest_s_ of it) through the break.
      for (const char* ch : {"encoder1", "encoder2", "dp_motor1", "dp_motor2", "tach1", "tach2"})
        ask_record("creep", ch, kBreakawayRecordHz, kBreakawayRecordCount,
                   s.t - meridian::time::nanoseconds(creep_rest_s_));
      ask_creep_at_ = s.t;
      // The rest the creep starts from (a structure that still rings widens it).
      for (int i = 0; i < 2; ++i) {
        const auto& th = rest_.theta[i];
        const std::size_t from = th.size() > 10 ? th.size() - 10 : 0;
        const std::vector<double> last(th.begin() + static_cast<long>(from), th.end());
        creep_start_[i] = last.empty() ? s.angle_rad[i] : mean(last);
        creep_band_[i] = 0;
        for (double x : last) creep_band_[i] = std::max(creep_band_[i], std::abs(x - creep_start_[i]));
      }
      return go(Phase::kCreep, s, SeenMode::kManualRate, creep_rad_s_, creep_rad_s_);
    }
    case Phase::kBrakeHold:
      // The servo ends the test (above); it must within the test's own length.
      if (since > hold_s_ + ask_timeout_s_) {
        abort("the servo did not end the brake hold test within " +
              std::to_string(static_cast<int>(hold_s_ + ask_timeout_s_)) + " s");
        return stop;
      }
      return std::nullopt;
    case Phase::kCreep: {
      // 2.6: from rest, the drive builds as the command creeps away, until each axis breaks away.
      add(creep_, s);
      bool moved = true;
      for (int i = 0; i < 2; ++i) {
        const double lsb =
            2.0 * M_PI /
            std::ldexp(1.0, static_cast<int>(meridian::config::plant_axis(station_, i).encoder_bits()));
        moved = moved && std::abs(s.angle_rad[i] - creep_start_[i]) > creep_band_[i] + 8.0 * lsb;
      }
      if (!moved && since < creep_max_s_) return std::nullopt;
      collected_.insert(phase_);
      return go(Phase::kRateStep, s, SeenMode::kManualRate, slow_rad_s_, slow_rad_s_);
    }
    case Phase::kRateStep:
      // 2.10: the rate loop's response to a step from the creep to the slow rate.
      add(rate_step_, s);
      if (in_phase < rate_step_s_) return std::nullopt;
      collected_.insert(phase_);
      return to_slow_run(s);  // already at the slow rate: it settles and 2.4/2.9 take their samples
    case Phase::kHold:
      if (since < settle_s_) return std::nullopt;
      for (int i = 0; i < 2; ++i) hold_angle_[i] = s.angle_rad[i];
      return go(Phase::kPositionStep, s, SeenMode::kTest, step_rad_, step_rad_);
    case Phase::kPositionStep:
      // 2.11: the position loop's response to the TEST step.
      add(position_step_, s);
      if (since < position_step_s_) return std::nullopt;
      collected_.insert(phase_);
      if (!brake_tested_) return to_rest(s);  // then the brake hold test
      return finish(s);
    case Phase::kAwaitRecordings:
      if (!awaited_s_.empty() && in_phase < await_max_s_) return std::nullopt;
      evaluate();  // what did not come is judged from the frames, and the report says so
      phase_ = Phase::kDone;
      return std::nullopt;
    case Phase::kDone:
      break;
  }
  return std::nullopt;
}

std::optional<ServoAsk> ReadinessRun::finish(const FrameSample& s) {
  if (!awaited_s_.empty()) {  // recordings still coming in: the antenna waits in STANDBY
    await_max_s_ = kRecordingGraceS;
    for (const auto& [key, length_s] : awaited_s_)
      await_max_s_ = std::max(await_max_s_, length_s + kRecordingGraceS);
    return go(Phase::kAwaitRecordings, s, SeenMode::kStandby, 0, 0);
  }
  evaluate();
  phase_ = Phase::kDone;
  return ServoAsk{};  // STANDBY
}

void ReadinessRun::ask_record(const std::string& what, const char* channel, double rate_hz,
                              std::uint32_t count, TaiNs from) {
  RecordAsk a;
  a.key = what + "/" + channel;
  a.channel = channel;
  a.rate_hz = rate_hz;
  a.count = count;
  a.start = from;
  record_asks_.push_back(a);
  awaited_s_[a.key] = count / rate_hz;
}

std::vector<RecordAsk> ReadinessRun::take_record_asks() {
  std::vector<RecordAsk> out;
  out.swap(record_asks_);
  return out;
}

void ReadinessRun::recorded(const std::string& key, Recorded r) {
  if (!awaited_s_.erase(key)) return;  // not asked, or answered already
  recorded_[key] = std::move(r);
}

const Recorded* ReadinessRun::recording(const std::string& key) const {
  const auto it = recorded_.find(key);
  if (it == recorded_.end() || !it->second.error.empty() || it->second.samples.empty() ||
      !(it->second.rate_hz > 0))
    return nullptr;
  return &it->second;
}

std::string ReadinessRun::recording_why(const std::string& key) const {
  const auto it = recorded_.find(key);
  if (it == recorded_.end()) return "the hardware sent no recording of " + key;
  if (!it->second.error.empty())
    return "the hardware refused the recording of " + key + ": " + it->second.error;
  return "the recording of " + key + " is empty";
}

void ReadinessRun::abort(const std::string& why) {
  if (phase_ == Phase::kDone) return;
  aborted_ = why;
  phase_ = Phase::kDone;
  // The figures of every phase it finished (judged as in a whole run), the others listed as not
  // measured; the verdict is NOT_READY whatever they say: the antenna was not proven ready.
  evaluate();
  json tests = report_["tests"], diagnosis = report_["diagnosis"];
  std::string found = report_["message"].get<std::string>();
  found = found.substr(found.find(": ") + 2);
  std::string message = "NOT_READY: the readiness run stopped: " + why + "; " +
                        (diagnosis.empty() ? std::string("what it measured is within its limits") : found);
  // Each axis's supply pressure is there to be read in every frame, whatever phase the run stopped in: P1
  // over the last half second (the median: the frame the drive stopped in may be a transient) against the
  // nominal supply, as 2.9 takes it. A pump that lost its pressure, whose CRITICAL alarm braked the
  // antenna under the run, is named from it.
  const double p_tol = station_.monitor().supply_tolerance();
  for (int i = 0; i < 2; ++i) {
    if (p1_recent_[i].size() < 3) continue;
    std::vector<double> v;
    for (const auto& [t, p] : p1_recent_[i]) v.push_back(p);
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    const double p1 = v[v.size() / 2],
                 p1_nom = meridian::config::plant_axis(station_, i).supply_pressure_pa();
    const bool ok = std::abs(p1 / p1_nom - 1.0) <= p_tol;
    tests.push_back({{"test", "hydraulic supply when the run stopped"},
                     {"section", "2.9"},
                     {"axis", i + 1},
                     {"quantities", {{"supply_pressure_pa", p1}}},
                     {"limits", {{"supply_pressure_pa", {(1 - p_tol) * p1_nom, (1 + p_tol) * p1_nom}}}},
                     {"verdict", ok ? "PASS" : "FAIL"},
                     {"data", say("P1, the median of the last %zu frames (%.1f s) before the run stopped",
                                  v.size(), kSupplyWindowS)}});
    if (ok) continue;
    const std::string evidence = pump_evidence(p1, p1_nom);
    // First: what the run stopped under.
    diagnosis.insert(diagnosis.begin(), json{{"component", "hydraulic_pump"},
                                             {"axis", i + 1},
                                             {"evidence", evidence},
                                             {"severity", "SERIOUS"}});
    message += "; axis " + std::to_string(i + 1) + ": " + kPumpRemedy + " (" + evidence + ")";
  }
  report_ = {{"verdict", "NOT_READY"}, {"tests", tests}, {"diagnosis", diagnosis}, {"message", message}};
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
  // A run stopped early: the tests whose phase it never finished are listed as not measured.
  auto unmeasured = [&](const char* test, const char* section, int axis, const char* phase) {
    tests.push_back({{"test", test},
                     {"section", section},
                     {"axis", axis},
                     {"quantities", json::object()},
                     {"limits", json::object()},
                     {"verdict", "NOT_MEASURED"},
                     {"why", std::string("the run stopped before ") + phase + ": " + aborted_}});
  };
  const double dt_fast = interval(fast_.t);
  const auto& mo = station_.monitor();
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
    if (!measured(Phase::kFast)) unmeasured("tachometer gain and ripple", "2.3", axis, "the fast run ended");
    if (measured(Phase::kFast)) {
      tests.push_back(
          {{"test", "tachometer gain and ripple"},
           {"section", "2.3"},
           {"axis", axis},
           {"quantities",
            {{"tach_gain_v_per_rad_s", tf.gain_v_per_rad_s}, {"tach_ripple_rad_s", tf.ripple_rad_s}}},
           {"limits",
            {{"tach_gain_v_per_rad_s", {0.9 * g_nom, 1.1 * g_nom}},
             {"tach_ripple_rad_s", {0.0, ripple_max}}}},
           {"verdict", verdict_of(g_ok && r_ok)}});
      if (!g_ok)
        findings.push_back({"tachometer", axis,
                            "tach gain " + std::to_string(tf.gain_v_per_rad_s) +
                                " V/(rad/s) against nominal " + std::to_string(g_nom),
                            "tachometer gain off: recalibrate or replace the tachometer",
                            std::abs(std::log(tf.gain_v_per_rad_s / g_nom)), true});
      if (!r_ok)
        findings.push_back(
            {"tachometer", axis,
             "tach ripple " + std::to_string(tf.ripple_rad_s) + " rad/s above " + std::to_string(ripple_max),
             "tachometer ripple high: check its brushes and coupling", std::log(tf.ripple_rad_s / ripple_max),
             false});
    }
    // 2.4: the rate loop at the low rate, as the encoder sees it.
    if (!measured(Phase::kSlow))
      unmeasured("low rate performance (rate loop)", "2.4", axis, "the slow run ended");
    if (measured(Phase::kSlow)) {
      const double lr = meridian::diag::velocity_ripple(slow_.theta[i], slow_.t);
      const double lr_max = 0.2 * slow_rad_s_;
      tests.push_back({{"test", "low rate performance (rate loop)"},
                       {"section", "2.4"},
                       {"axis", axis},
                       {"quantities",
                        {{"low_rate_velocity_rad_s", meridian::diag::mean_velocity(slow_.theta[i], slow_.t)},
                         {"low_rate_ripple_rad_s", lr}}},
                       {"limits", {{"low_rate_ripple_rad_s", {0.0, lr_max}}}},
                       {"verdict", verdict_of(lr <= lr_max)}});
      if (lr > lr_max)
        findings.push_back(
            {"bearing_friction", axis,
             "low-rate ripple " + std::to_string(lr) + " rad/s above " + std::to_string(lr_max),
             "the axis does not run smoothly at low rate: check bearings and friction", std::log(lr / lr_max),
             false});
    }
    // 2.9: the hydraulic constants from the two runs (the motor rate is the axis rate: D_m is referred to
    // the axis).
    auto point = [&](const Window& w) {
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
      p.motor_rate_rad_s = meridian::diag::mean_velocity(w.theta[i], w.t);
      return p;
    };
    const double d_m = pa.motor_displacement_m3_rad();
    if (!measured(Phase::kSlow) || !measured(Phase::kFast))
      unmeasured("hydraulic drive system", "2.9", axis, "the slow and the fast runs ended");
    if (measured(Phase::kSlow) && measured(Phase::kFast)) {
      const auto hf = meridian::diag::hydraulic(point(fast_), point(slow_), d_m);
      // The leakages' scatter as the runs themselves show it: both runs cut alike into consecutive blocks,
      // each pair of blocks solved on its own; the standard error of L_m and L_d is the spread of the
      // blocks' solutions over the root of their count. A run shaken by a late drive (a loaded machine's
      // loop) shows it here, where the 1 % sensitivity cannot.
      std::vector<double> lm_blocks, ld_blocks;
      for (std::size_t k = 0; k < kLeakageBlocks; ++k) {
        const auto hb = meridian::diag::hydraulic(point(block(fast_, k, kLeakageBlocks)),
                                                  point(block(slow_, k, kLeakageBlocks)), d_m);
        if (!hb.valid) continue;
        lm_blocks.push_back(hb.lm);
        ld_blocks.push_back(hb.ld);
      }
      const double lm_se = standard_error(lm_blocks), ld_se = standard_error(ld_blocks);
      std::string h_note;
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
        // A negative leakage is no leakage: the readings have not separated them either.
        // Nor where the tach's ripple (2.3) shakes the rate loop: the runs are not the steady flows the
        // two leakages are told apart by.
        // And each is found out of its band only when its whole two-standard-error interval is (the
        // blocks' scatter): a noisy reading is not a fault.
        const bool blocks_ok = lm_blocks.size() >= 2;
        const bool lm_judged = hf.lm_sensitivity * 0.01 < 0.2 && hf.lm > 0 && r_ok && blocks_ok;
        const bool ld_judged = hf.ld_sensitivity * 0.01 < 0.2 && hf.ld > 0 && r_ok && blocks_ok;
        if (!r_ok)
          h_note =
              "L_m and L_d not judged: the tach's ripple (2.3) is above its limit, the runs are not steady";
        else if (!blocks_ok)
          h_note = "L_m and L_d not judged: the runs are too short to be cut into blocks";
        q["lm_sensitivity"] = hf.lm_sensitivity;
        q["ld_sensitivity"] = hf.ld_sensitivity;
        q["lm_standard_error"] = lm_se;
        q["ld_standard_error"] = ld_se;
        for (std::size_t k = 0; k < std::size(kHydraulic); ++k) {
          const auto& f = kHydraulic[k];
          q[f.name] = measured[k];
          if ((std::string(f.name) == "lm" && !lm_judged) || (std::string(f.name) == "ld" && !ld_judged))
            continue;
          lim[f.name] = {f.lo * nominal[k], f.hi * nominal[k]};
          const double ratio = measured[k] / nominal[k];
          const double se = std::string(f.name) == "lm" ? lm_se : std::string(f.name) == "ld" ? ld_se : 0.0;
          const double lo_ratio = (measured[k] - 2 * se) / nominal[k],
                       hi_ratio = (measured[k] + 2 * se) / nominal[k];
          if (!(ratio >= f.lo && ratio <= f.hi) && (lo_ratio > f.hi || hi_ratio < f.lo)) {
            h_ok = false;
            char ev[200];
            std::snprintf(ev, sizeof ev, "%s %.4g against nominal %.4g (x%.2f)", f.symbol, measured[k],
                          nominal[k], ratio);
            findings.push_back(
                {f.component, axis, ev, f.remedy, std::abs(std::log(std::max(ratio, 1e-12))), true});
          }
        }
        q["kh"] = hf.kh;
        // The pump's delivery: P1 over both runs against the nominal supply (not one of the report's
        // constants: what they are measured at).
        const double p1 = 0.5 * (point(fast_).p1 + point(slow_).p1), p1_nom = pa.supply_pressure_pa();
        const double p_tol = mo.supply_tolerance();
        q["supply_pressure_pa"] = p1;
        lim["supply_pressure_pa"] = {(1 - p_tol) * p1_nom, (1 + p_tol) * p1_nom};
        if (std::abs(p1 / p1_nom - 1.0) > p_tol) {
          h_ok = false;
          findings.push_back({"hydraulic_pump", axis, pump_evidence(p1, p1_nom), kPumpRemedy,
                              std::abs(std::log(std::max(p1 / p1_nom, 1e-6))), true});
        }
        // The running friction (not in the report): at constant speed the motors' torque D_m (P3 - P4)
        // is all friction, Coulomb plus viscous; the two speeds separate them.
        const auto f =
            meridian::diag::running_friction(point(fast_), point(slow_), pa.motor_displacement_m3_rad());
        if (f.valid) {
          q["coulomb_friction_nm"] = f.coulomb_nm;
          q["viscous_friction_nm_s"] = f.viscous_nm_s;
          const double tc_nom = pa.coulomb_friction_nm(), tol = mo.breakaway_tolerance();
          lim["coulomb_friction_nm"] = {(1 - tol) * tc_nom, (1 + tol) * tc_nom};
          const double ratio = f.coulomb_nm / tc_nom;
          if (std::abs(ratio - 1.0) > tol) {
            h_ok = false;
            findings.push_back(
                {"bearing_friction", axis,
                 say("running friction %.4g N m against nominal %.4g (x%.2f)", f.coulomb_nm, tc_nom, ratio),
                 "friction off nominal: inspect the bearings and gears, and lubricate",
                 std::abs(std::log(std::max(ratio, 1e-6))), true});
          }
        }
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
      if (!h_note.empty()) tests.back()["note"] = h_note;
    }
    const double gain = measured(Phase::kFast) && tf.gain_v_per_rad_s != 0.0 ? tf.gain_v_per_rad_s : g_nom;
    // 2.7: error sensitivity and noise on the boresight tower.
    if (has_tower_ && !measured(Phase::kTowerOffsetCollect)) {
      unmeasured("error sensitivity and noise", "2.7", axis, "the boresight tower's two pointings ended");
    } else if (has_tower_) {
      const auto sf = meridian::diag::error_sensitivity(tower_null_.error[i], tower_null_.theta[i],
                                                        tower_offset_.error[i], tower_offset_.theta[i]);
      // The error is the source's offset from the RF axis: moving the axis by +d moves it by -d, on the
      // sky by d cos(axis 2) for axis 1 (both mounts).
      const double sky = i == 0 ? std::cos(mean(tower_null_.theta[1])) : 1.0;
      const double s_axis = -sf.sensitivity_v_per_rad;  // volts per radian of this axis
      const double s_mrad = s_axis / sky * 1e-3;
      const double nominal = station_.receiver().error_sensitivity_v_per_mrad(),
                   tol = mo.sensitivity_tolerance();
      const bool ok = sf.valid && std::abs(s_mrad / nominal - 1.0) <= tol;
      // Where the error nulls (the report's 2.8 equation): the RF axis on the tower, against the tower's
      // nominal axis angle (the mount's errors and the feed's misalignment).
      const double null =
          sf.valid ? meridian::diag::synchro_alignment(tower_null_.theta[i], tower_null_.error[i], s_axis)
                   : NAN;
      tests.push_back(
          {{"test", "error sensitivity and noise"},
           {"section", "2.7"},
           {"axis", axis},
           {"quantities",
            {{"error_sensitivity_v_per_mrad", s_mrad},
             {"error_noise_v", sf.noise_v},
             {"boresight_null_offset_deg", (null - tower_rad_[i]) * meridian::config::kRadToDeg},
             {"offset_deg", offset_rad_ * meridian::config::kRadToDeg}}},
           {"limits", {{"error_sensitivity_v_per_mrad", {(1 - tol) * nominal, (1 + tol) * nominal}}}},
           {"verdict", verdict_of(ok)}});
      if (!ok)
        findings.push_back(
            {"receiver", axis,
             sf.valid ? say("error sensitivity %.4g V/mrad against nominal %.4g (x%.2f)", s_mrad, nominal,
                            s_mrad / nominal)
                      : std::string("no error volts from the boresight tower"),
             "receiver error sensitivity off: recalibrate the tracking receiver (the autotrack "
             "assumes the nominal)",
             sf.valid ? std::abs(std::log(std::max(std::abs(s_mrad / nominal), 1e-6))) : 5.0, true});
    } else {
      tests.push_back({{"test", "error sensitivity and noise"},
                       {"section", "2.7"},
                       {"axis", axis},
                       {"quantities", json::object()},
                       {"limits", json::object()},
                       {"verdict", "NOT_JUDGED"},
                       {"why", "no boresight source: the station file has no receiver.boresight"}});
    }
    // 2.5: the brakes stop the fast run.
    if (!measured(Phase::kBrake)) {
      unmeasured("deceleration and stopping time", "2.5", axis, "the antenna stopped on its brakes");
    } else {
      const double v0 = tf.velocity_rad_s;
      const double tach0 = fast_.tach[i].empty() ? 0.0 : mean(fast_.tach[i]);
      // The brakes are set from the first frame the servo reports STANDBY; the stop time counts from it.
      const double set_at =
          brake_at_ >= 0 && !brake_.t.empty() ? brake_.t[static_cast<std::size_t>(brake_at_)] : NAN;
      meridian::diag::DecelerationFigures d;
      std::string data;
      const std::string key = "brake/tach" + n;
      if (const Recorded* r = recording(key); r && std::isfinite(set_at)) {
        const double dt = 1.0 / r->rate_hz, first = static_cast<double>(r->first) * 1e-9;
        const std::size_t ks =
            std::min(r->samples.size(),
                     static_cast<std::size_t>(std::max(0.0, std::ceil((set_at - first) / dt - 1e-6))));
        d = meridian::diag::deceleration(
            v0, tach0, std::vector<double>(r->samples.begin() + static_cast<long>(ks), r->samples.end()), dt);
        d.stop_time_s = std::max(0.0, d.stop_time_s + first + static_cast<double>(ks) * dt - set_at);
        data =
            say("tach recorded at %.0f Hz, %zu samples from the brakes", r->rate_hz, r->samples.size() - ks);
      } else {
        d = meridian::diag::deceleration(v0, tach0, brake_.tach[i], interval(brake_.t));
        const double set_s = std::isfinite(set_at) ? set_at - brake_.t.front() : 0.0;
        d.stop_time_s = std::max(0.0, d.stop_time_s - set_s);
        data = "tach from the frames (" + recording_why(key) + ")";
      }
      const double st_max = mo.stop_time_max_s(), dec_min = std::abs(v0) / st_max;
      const bool ok = d.valid && d.stop_time_s <= st_max && d.deceleration_rad_s2 >= dec_min;
      const json dq = {{"deceleration_rad_s2", d.deceleration_rad_s2},
                       {"stop_time_s", d.stop_time_s},
                       {"deceleration_resolved", d.resolved}};
      tests.push_back(
          {{"test", "deceleration and stopping time"},
           {"section", "2.5"},
           {"axis", axis},
           {"quantities", dq},
           {"limits", {{"deceleration_rad_s2", {dec_min, nullptr}}, {"stop_time_s", {0.0, st_max}}}},
           {"data", data},
           {"verdict", verdict_of(ok)}});
      if (!ok)
        findings.push_back(
            {"brake", axis,
             d.valid ? say("stop time %.3f s above %.3f s (deceleration %.4g rad/s^2)", d.stop_time_s, st_max,
                           d.deceleration_rad_s2)
                     : "the antenna did not stop: " + d.why,
             "the brakes do not stop the antenna in time: inspect the brake linings and actuators",
             d.valid ? std::log(d.stop_time_s / st_max) + 0.5 : 5.0, true});
    }
    // 2.6: breakaway torque from the creep off rest (the motors' differential pressure at the break).
    double static_nm = pa.static_friction_nm();  // this run's figure once judged, for the brakes' share
    if (!measured(Phase::kCreep)) {
      unmeasured("breakaway torque", "2.6", axis, "the creep off rest ended");
    } else {
      meridian::diag::BreakawayFigures b;
      std::string data;
      const Recorded* rp = recording("creep/dp_motor" + n);
      const Recorded* re = recording("creep/encoder" + n);
      if (rp && re && rp->first == re->first && rp->rate_hz == re->rate_hz) {
        // Rest until the creep was asked; the build-up from the last sample at rest (the report's k = 0).
        const double dt = 1.0 / rp->rate_hz;
        const std::size_t m = std::min(rp->samples.size(), re->samples.size());
        const auto rest = static_cast<std::size_t>(
            std::clamp(seconds(ask_creep_at_ - rp->first) / dt, 0.0, static_cast<double>(m)));
        const double lsb = 2.0 * M_PI / std::ldexp(1.0, static_cast<int>(pa.encoder_bits()));
        // The tach of the same recording places the break (the motor turns before the load's encoder
        // shows it); without it, the encoder does.
        const Recorded* rt = recording("creep/tach" + n);
        const bool with_tach = rt && rt->first == rp->first && rt->rate_hz == rp->rate_hz;
        b = meridian::diag::breakaway_held(rp->samples, re->samples,
                                           with_tach ? rt->samples : std::vector<double>(),
                                           pa.motor_displacement_m3_rad(), rest, lsb, rp->rate_hz);
        data = b.valid
                   ? say("encoder, motor pressure%s recorded at %.0f Hz: the build-up from sample %zu, the "
                         "break %zu samples on",
                         with_tach ? " and tach" : "", rp->rate_hz, b.k_onset, b.k_b)
                   : "recorded at " + say("%.0f Hz", rp->rate_hz) + ": " + b.why;
      } else {
        std::vector<double> dp =
            creep_.ch.count("dp_motor_" + n) ? creep_.ch.at("dp_motor_" + n) : std::vector<double>();
        if (dp.empty() && creep_.ch.count("p3_" + n) && creep_.ch.count("p4_" + n))
          for (std::size_t k = 0; k < creep_.ch.at("p3_" + n).size(); ++k)
            dp.push_back(creep_.ch.at("p3_" + n)[k] - creep_.ch.at("p4_" + n)[k]);
        b = meridian::diag::breakaway(dp, creep_.theta[i], pa.motor_displacement_m3_rad());
        data = "from the frames (" + recording_why(rp ? "creep/encoder" + n : "creep/dp_motor" + n) + ")";
      }
      const double nominal = pa.static_friction_nm(), tol = mo.breakaway_tolerance();
      const double ratio = b.valid ? b.torque_at_break_nm / nominal : 0.0;
      // The build-up must span frames for the break to be located: a break within the first few frames
      // (a stiff drive, a fast loop at this frame rate) is reported, not judged.
      const bool judged = b.valid && b.k_b >= kBreakawayMinSamples;
      const bool ok = !judged || std::abs(ratio - 1.0) <= tol;
      if (judged) static_nm = b.torque_at_break_nm;
      tests.push_back(
          {{"test", "breakaway torque"},
           {"section", "2.6"},
           {"axis", axis},
           {"quantities",
            {{"breakaway_torque_nm", b.torque_at_break_nm},
             {"breakaway_torque_report_nm", b.torque_nm},
             {"breakaway_sample", b.k_b}}},
           {"limits", judged ? json{{"breakaway_torque_nm", {(1 - tol) * nominal, (1 + tol) * nominal}}}
                             : json::object()},
           {"data", data},
           {"verdict", judged ? verdict_of(ok) : "NOT_JUDGED"}});
      if (!ok) {
        const std::string ev = b.valid ? say("breakaway torque %.4g N m against nominal %.4g (x%.2f)",
                                             b.torque_at_break_nm, nominal, ratio)
                                       : std::string("the axis did not break away within the creep");
        const double score = b.valid ? std::abs(std::log(std::max(ratio, 1e-6))) : 5.0;
        findings.push_back({"bearing_friction", axis, ev,
                            "friction off nominal: inspect the bearings and gears, and lubricate", score,
                            true});
        if (!b.valid || ratio > 1.0)
          findings.push_back(
              {"brake", axis, ev, "a brake may be dragging: check that it releases", 0.5 * score, true});
      }
    }
    // The brake hold test (beyond the report): the drive rose against the set brakes to the test torque.
    if (hold_ma_[i] != 0 && !measured(Phase::kBrakeHold)) {
      unmeasured("brake hold", "brake hold", axis, "the servo ended the brake hold test");
    } else if (hold_ma_[i] != 0) {
      meridian::diag::BrakeHoldFigures h;
      std::string data;
      const Recorded* rp = recording("hold/dp_motor" + n);
      const Recorded* re = recording("hold/encoder" + n);
      if (rp && re && rp->first == re->first && rp->rate_hz == re->rate_hz) {
        const double dt = 1.0 / rp->rate_hz;
        const std::size_t m = std::min(rp->samples.size(), re->samples.size());
        const auto at = [&](TaiNs t) {
          return static_cast<std::size_t>(
              std::clamp(seconds(t - rp->first) / dt, 0.0, static_cast<double>(m)));
        };
        // From rest until half a second after the servo ended the test (the load swings on after a slip
        // the servo saw); nothing drives after it.
        const std::size_t rest = at(ask_hold_at_), end = at(hold_end_at_ + meridian::time::nanoseconds(0.5));
        const double lsb = 2.0 * M_PI / std::ldexp(1.0, static_cast<int>(pa.encoder_bits()));
        const std::vector<double> dp(rp->samples.begin(), rp->samples.begin() + static_cast<long>(end)),
            enc(re->samples.begin(), re->samples.begin() + static_cast<long>(end));
        // The tach, where it was recorded alike, places the break (else the pressure's peak does).
        const Recorded* rt = recording("hold/tach" + n);
        std::vector<double> tach_v;
        if (rt && rt->first == rp->first && rt->rate_hz == rp->rate_hz)
          tach_v.assign(rt->samples.begin(),
                        rt->samples.begin() + static_cast<long>(std::min(end, rt->samples.size())));
        h = meridian::diag::brake_hold(dp, enc, tach_v, pa.motor_displacement_m3_rad(), rest, lsb,
                                       servo_slipped_axis_ == axis);
        data = say("encoder and motor pressure recorded at %.0f Hz, %.3g mA asked against the brakes: ",
                   rp->rate_hz, hold_ma_[i]) +
               (!h.judged   ? h.why
                : h.slipped ? say("slipped at sample %zu", h.k_slip)
                            : std::string("held"));
      } else {
        data = "not judged: " + recording_why(rp ? "hold/encoder" + n : "hold/dp_motor" + n);
      }
      const double test = hold_torque_nm_[i], nominal = pa.brake_torque_nm();
      // What the brakes held beyond the bearings' own static friction (a slip only says it).
      const double brake_nm = h.slipped ? h.torque_nm - static_nm : NAN;
      const bool reached = h.judged && (h.slipped || h.torque_nm >= 0.9 * test);
      json hq = {{"brake_hold_torque_nm", h.torque_nm},
                 {"brake_test_torque_nm", test},
                 {"brake_slipped", h.slipped},
                 {"brake_test_drive_ma", hold_ma_[i]}};
      if (h.slipped) hq["brake_torque_nm"] = brake_nm;
      if (h.judged && !reached)
        data += say(": the drive reached %.4g N m of the %.4g asked", h.torque_nm, test);
      tests.push_back({{"test", "brake hold"},
                       {"section", "brake hold"},
                       {"axis", axis},
                       {"quantities", hq},
                       {"limits", {{"brake_hold_torque_nm", {0.9 * test, nullptr}}}},
                       {"data", data},
                       {"verdict", !reached ? "NOT_JUDGED" : verdict_of(!h.slipped)}});
      if (reached && h.slipped)
        findings.push_back(
            {"brake", axis,
             say("slipped at %.4g N m against the %.4g N m test: the brakes hold about %.4g N m against "
                 "nominal %.4g (x%.2f)",
                 h.torque_nm, test, brake_nm, nominal, brake_nm / nominal),
             "the brakes do not hold: adjust or reline them before the antenna is left braked",
             1.0 + std::abs(std::log(std::max(std::abs(brake_nm), 1.0) / nominal)), true});
    }
    // 2.8: the synchro against the encoder over the constant-rate runs.
    if (!measured(Phase::kSlow) || !measured(Phase::kFast)) {
      unmeasured("synchro alignment and encoder bits", "2.8", axis, "the slow and the fast runs ended");
    } else {
      std::vector<double> d;
      for (const Window* w : {&slow_, &fast_}) {
        const auto it = w->ch.find("synchro_" + n);
        if (it == w->ch.end()) continue;
        for (std::size_t k = 0; k < std::min(it->second.size(), w->theta[i].size()); ++k)
          d.push_back(std::remainder(it->second[k] - w->theta[i][k], 2 * M_PI));
      }
      const double align = mean(d) * meridian::config::kRadToDeg, nominal = pa.synchro_offset_deg();
      const double tol = mo.synchro_tolerance_deg();
      const bool ok = !d.empty() && std::abs(align - nominal) <= tol;
      // The encoder's own bits over the same runs (a stuck bit reads the same on every frame).
      const double lsb = 2.0 * M_PI / std::ldexp(1.0, static_cast<int>(pa.encoder_bits()));
      std::vector<double> swept = slow_.theta[i];
      swept.insert(swept.end(), fast_.theta[i].begin(), fast_.theta[i].end());
      const auto stuck = meridian::diag::stuck_encoder_bits(swept, lsb, static_cast<int>(pa.encoder_bits()));
      json bits = json::array();
      for (const auto& b : stuck) bits.push_back(b.bit);
      tests.push_back({{"test", "synchro alignment and encoder bits"},
                       {"section", "2.8"},
                       {"axis", axis},
                       {"quantities",
                        {{"synchro_alignment_deg", align},
                         {"encoder_stuck_bit", stuck.empty() ? -1 : stuck.front().bit},
                         {"encoder_stuck_bits", bits}}},
                       {"limits", {{"synchro_alignment_deg", {nominal - tol, nominal + tol}}}},
                       {"verdict", verdict_of(ok && stuck.empty())}});
      for (const auto& b : stuck)
        findings.push_back(
            {"encoder", axis,
             say("encoder bit %d reads %d on every one of %zu frames of the constant-rate runs", b.bit,
                 b.value ? 1 : 0, swept.size()),
             "encoder bit stuck: check the encoder's output line and its receiver, or replace "
             "the encoder",
             4.0, true});
      if (!ok)
        findings.push_back(
            {"synchro", axis,
             d.empty() ? std::string("no synchro readings")
                       : say("synchro reads %.3f deg from the encoder, nominal %.3f", align, nominal),
             "synchro out of alignment: realign it to the encoder", std::abs(align - nominal) / tol, true});
    }
    // 2.10: the rate loop's step response (creep to the slow rate), velocity from the tach.
    if (!measured(Phase::kRateStep)) {
      unmeasured("rate loop performance index", "2.10", axis, "the rate step ended");
    } else {
      std::vector<double> v;
      for (double t : rate_step_.tach[i]) v.push_back(t / gain - creep_rad_s_);
      const auto r = meridian::diag::rate_loop_index(v, slow_rad_s_ - creep_rad_s_, interval(rate_step_.t));
      // Judged by the whole index where its ratio means something, else by its rise-time term (diag).
      const double judged = r.ratio_meaningful ? r.rpi : r.rise_term;
      const bool ok = r.valid && judged <= mo.rpi_max();
      tests.push_back({{"test", "rate loop performance index"},
                       {"section", "2.10"},
                       {"axis", axis},
                       {"quantities",
                        {{"rpi", r.rpi},
                         {"rpi_rise_term", r.rise_term},
                         {"rpi_ratio_meaningful", r.ratio_meaningful},
                         {"rate_rise_time_s", r.rise_time_s},
                         {"velocity_error_ave_rad_s", r.error_ave},
                         {"velocity_error_rms_rad_s", r.error_rms},
                         {"rpi_in_range", r.in_range}}},
                       {"limits", {{r.ratio_meaningful ? "rpi" : "rpi_rise_term", {0.0, mo.rpi_max()}}}},
                       {"verdict", verdict_of(ok)}});
      if (!ok)
        findings.push_back(
            {"servo_valve", axis,
             r.valid ? say("RPI %.3f above %.3f (rise time %.3f s)", judged, mo.rpi_max(), r.rise_time_s)
                     : "no rate step response: " + r.why,
             "the rate loop responds slowly or unevenly: check the servo valve and the rate loop",
             r.valid ? std::log(judged / mo.rpi_max()) : 1.0, false});
    }
    // 2.11: the position loop's response to the TEST step (the station's loop is type II: C(s) integrates).
    if (!measured(Phase::kPositionStep)) {
      unmeasured("position loop performance index", "2.11", axis, "the position step ended");
    } else {
      std::vector<double> x;
      for (double a : position_step_.theta[i]) x.push_back(a - hold_angle_[i]);
      const double dt = interval(position_step_.t);
      const auto p1 = meridian::diag::position_loop_index_type1(x, dt);
      const auto p2 = meridian::diag::position_loop_index_type2(x, dt);
      const bool ok = p2.valid && p2.ppi <= mo.ppi_max();
      tests.push_back({{"test", "position loop performance index"},
                       {"section", "2.11"},
                       {"axis", axis},
                       {"quantities",
                        {{"ppi1", p1.ppi},
                         {"ppi2", p2.ppi},
                         {"overshoot_pct", p2.step.overshoot_pct},
                         {"settling_time_s", p2.step.settling_time_s},
                         {"position_rise_time_s", p2.step.rise_time_s},
                         {"step_rad", step_rad_}}},
                       {"limits", {{"ppi2", {0.0, mo.ppi_max()}}}},
                       {"verdict", verdict_of(ok)}});
      if (!ok)
        findings.push_back(
            {"servo_valve", axis,
             p2.valid ? say("PPI2 %.3f above %.3f (overshoot %.1f %%, settling %.2f s)", p2.ppi, mo.ppi_max(),
                            p2.step.overshoot_pct, p2.step.settling_time_s)
                      : std::string("no position step response"),
             "the position loop overshoots or settles slowly: check the drive and the compensation",
             p2.valid ? std::log(p2.ppi / mo.ppi_max()) : 1.0, false});
    }
  }
  // 2.1 / 2.2: the station's power, from the bursts the hardware recorded during the slow run (the
  // report's procedure); without them, from the channels' means and ripples over every run.
  auto all = [&](const std::string& k, bool rip) {
    std::vector<double> v;
    for (const Window* w :
         {&tower_null_, &tower_offset_, &slow_, &fast_, &brake_, &creep_, &rate_step_, &position_step_}) {
      const auto& src = rip ? w->rip : w->ch;
      if (src.count(k)) v.insert(v.end(), src.at(k).begin(), src.at(k).end());
    }
    return mean(v);
  };
  if (!measured(Phase::kSlow)) {
    unmeasured("AC and DC power", "2.1, 2.2", 0, "the slow run ended");
  } else {
    std::string power_data;
    double v = all("ac_mains", false), hz = all("ac_mains_freq", false);
    if (const Recorded* r = recording("power/ac_mains")) {
      const auto ac = meridian::diag::ac_figures(r->samples, r->rate_hz);
      if (ac.valid) {
        v = ac.v_rms;
        hz = ac.frequency_hz;
        power_data = say("mains from a burst of %zu samples at %.0f Hz (2.1, the window from sample %zu)",
                         r->samples.size(), r->rate_hz, ac.first);
      } else {
        power_data = "mains from the frames (the burst: " + ac.why + ")";
      }
    } else {
      power_data = "mains from the frames (" + recording_why("power/ac_mains") + ")";
    }
    const double v_nom = station_.plant().mains_v_rms(), hz_nom = station_.plant().mains_hz();
    json pq = {{"ac_v_rms", v}, {"ac_frequency_hz", hz}};
    json pl = {{"ac_v_rms", {v_nom * (1 - mo.ac_tolerance()), v_nom * (1 + mo.ac_tolerance())}},
               {"ac_frequency_hz",
                {hz_nom - mo.ac_frequency_tolerance_hz(), hz_nom + mo.ac_frequency_tolerance_hz()}}};
    bool p_ok = std::abs(v / v_nom - 1) <= mo.ac_tolerance() &&
                std::abs(hz - hz_nom) <= mo.ac_frequency_tolerance_hz();
    if (!p_ok)
      findings.push_back({"ac_power", 0, "mains " + std::to_string(v) + " V " + std::to_string(hz) + " Hz",
                          "mains out of tolerance: check the supply",
                          std::abs(std::log(v / v_nom)) + std::abs(hz / hz_nom - 1), true});
    for (const auto& [name, nominal] :
         {std::pair{"dc_28v", 28.0}, std::pair{"dc_p15v", 15.0}, std::pair{"dc_n15v", -15.0}}) {
      double m = all(name, false), r = all(name, true);
      const std::string key = std::string("power/") + name;
      if (const Recorded* b = recording(key)) {
        const auto dc = meridian::diag::dc_figures(b->samples);
        m = dc.mean;
        r = dc.ripple_rms;
        power_data += std::string("; ") + name + " from a burst (2.2)";
      } else {
        power_data += std::string("; ") + name + " from the frames (" + recording_why(key) + ")";
      }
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
                     {"data", power_data},
                     {"verdict", verdict_of(p_ok)}});
  }
  // The oil cooler (beyond the report, which has no cooler): its thermal effectiveness, the share of the
  // oil's excess over ambient it takes off the oil flowing through it, from the means of the three
  // temperatures over every run. The nominal oil cools over some 30 min, so the figure comes from the
  // cooler's outlet, not from the oil's slow fall during a verification of a minute.
  if (!measured(Phase::kSlow)) {
    unmeasured("oil cooler", "oil cooler", 0, "the slow run ended");
  } else {
    const double oil = all("oil_temp", false), out = all("oil_cooler_out", false),
                 air = all("ambient_temp", false);
    const double nominal = station_.plant().oil_cooler_effectiveness();
    const double floor = mo.cooler_min_fraction() * nominal;
    const bool have = std::isfinite(oil) && std::isfinite(out) && std::isfinite(air);
    const auto measured = meridian::diag::cooler_effectiveness(oil, out, air, mo.cooler_min_excess_c());
    const bool judged = measured.has_value();
    const double eff = measured.value_or(NAN);
    std::string data;
    if (!have)
      data = "the hardware reports no oil_temp, oil_cooler_out or ambient_temp channel";
    else if (!judged)
      data =
          say("the oil (%.2f degC) is less than %.3g degC above ambient (%.2f degC): the cooler has "
              "nothing to take off",
              oil, mo.cooler_min_excess_c(), air);
    else
      data = say("means over every run: oil %.3f degC, cooler outlet %.3f degC, ambient %.3f degC", oil, out,
                 air);
    const bool ok = !judged || eff >= floor;
    tests.push_back({{"test", "oil cooler"},
                     {"section", "oil cooler"},
                     {"axis", 0},
                     {"quantities",
                      {{"oil_temp_c", oil},
                       {"oil_cooler_out_c", out},
                       {"ambient_temp_c", air},
                       {"cooler_effectiveness", eff}}},
                     {"limits", {{"cooler_effectiveness", {floor, nullptr}}}},
                     {"data", data},
                     {"verdict", judged ? verdict_of(ok) : "NOT_JUDGED"}});
    if (!ok)
      findings.push_back({"hydraulic_cooling", 0,
                          say("cooler effectiveness %.3f against nominal %.3f (x%.2f): the outlet %.2f degC "
                              "with the oil at %.2f degC and the air at %.2f degC",
                              eff, nominal, eff / nominal, out, oil, air),
                          "the oil cooler removes too little heat (fan, fins or coolant flow): the oil will "
                          "overheat on a long pass",
                          std::abs(std::log(eff > 0 ? eff / nominal : 1e-3)), false});
  }
  // The diagnosis: the serious findings first, each kind the most deviant first.
  std::stable_sort(findings.begin(), findings.end(), [](const Finding& a, const Finding& b) {
    return a.serious != b.serious ? a.serious : a.score > b.score;
  });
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
