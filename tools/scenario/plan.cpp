// Scenario validation.
#include "plan.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "config/text_proto.hpp"
#include "idl_json.hpp"
#include "servo_core.hpp"

namespace meridian::scenario {

namespace fs = std::filesystem;
using meridian::config::kDegToRad;

namespace {
constexpr const char* kDefaultEpoch = "2026-01-01T00:00:00Z";

std::string read_file(const fs::path& p) {
  std::ifstream in(p);
  if (!in) throw std::runtime_error("cannot read " + p.string());
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}
}  // namespace

const std::vector<std::string>& station_processes() {
  static const std::vector<std::string> k = {"meridian-sim",     "meridian-gateway",  "meridian-servo",
                                             "meridian-predict", "meridian-pointing", "meridian-autotrack",
                                             "meridian-augment", "meridian-monitor",  "meridian-recorder"};
  return k;
}

std::string resolve_path(const std::string& p, const std::string& base) {
  if (fs::path(p).is_absolute()) return p;
  for (fs::path dir = base; !dir.empty(); dir = dir.parent_path()) {
    // Not the throwing form: a name the system refuses (a component too long) is not there, and the
    // file's reader then names the scenario's field (scenario_fuzz found the throw).
    std::error_code ec;
    if (fs::exists(dir / p, ec)) return (dir / p).string();
    if (dir == dir.parent_path()) break;
  }
  return fs::absolute(p).string();
}

Plan load_plan(const std::string& path, const std::string& track_mode) {
  Plan plan;
  plan.path = path;
  plan.track_mode = track_mode;
  auto& sc = plan.scenario;
  meridian::config::TextProtoFile file(path, sc);
  if (!(sc.duration_s() > 0)) throw file.error("duration_s", "must be > 0");
  if (sc.duration_s() > 7 * 86400.0) throw file.error("duration_s", "at most a week");
  if (sc.station().empty()) throw file.error("station", "missing");
  if (sc.clock() == CLOCK_UNSET) throw file.error("clock", "LOCKSTEP or REALTIME");
  if (sc.has_servo_rate_hz() && !(sc.servo_rate_hz() >= 1 && sc.servo_rate_hz() <= 2000))
    throw file.error("servo_rate_hz", "must be within [1, 2000] Hz");
  if (sc.initial().axis_deg_size() != 0 && sc.initial().axis_deg_size() != 2)
    throw file.error("initial.axis_deg", "none or one angle per axis (two)");
  for (double a : sc.initial().axis_deg())
    if (!std::isfinite(a)) throw file.error("initial.axis_deg", "must be finite");
  const std::string dir = fs::absolute(path).parent_path().string();
  const std::string station_path = resolve_path(sc.station(), dir);
  try {
    plan.station = meridian::config::load_station(station_path);
  } catch (const meridian::config::ConfigError& e) {
    throw file.error("station", e.what());
  }
  if (plan.station.station.antenna_size() > 0 || sc.has_antenna()) {
    const std::string list = meridian::config::quoted_antenna_names(plan.station.station);
    if (sc.antenna().empty())
      throw file.error("antenna", "missing: the station has the antennas " + list + "; name the one to run");
    try {
      plan.station = meridian::config::load_station(station_path, sc.antenna());
    } catch (const meridian::config::ConfigError&) {
      throw file.error("antenna",
                       "'" + sc.antenna() + "' is not an antenna of " + station_path + " (" + list + ")");
    }
  }
  // The true starting angles must lie within the software limits (the sim starts the axes there).
  for (int i = 0; i < sc.initial().axis_deg_size(); ++i) {
    const auto& ax = plan.station.station.mount().axis(i);
    if (sc.initial().axis_deg(i) < ax.min_deg() || sc.initial().axis_deg(i) > ax.max_deg())
      throw file.error("initial.axis_deg[" + std::to_string(i) + "]",
                       "must lie within the software limits of axis " + std::to_string(i + 1) + " [" +
                           std::to_string(ax.min_deg()) + ", " + std::to_string(ax.max_deg()) + "] deg");
  }
  const auto& tr = sc.truth();
  if (!std::isfinite(tr.time_error_s()) || std::abs(tr.time_error_s()) > 3600.0)
    throw file.error("truth.time_error_s", "must be finite and within +-3600 s");
  if (!std::isfinite(tr.time_error_rate()) || std::abs(tr.time_error_rate()) > 0.01)
    throw file.error("truth.time_error_rate", "must be finite and within +-0.01 s per s");
  if (tr.rf_misalignment_deg_size() != 0 && tr.rf_misalignment_deg_size() != 2)
    throw file.error("truth.rf_misalignment_deg", "none or two values (across, along axis 2)");
  for (double v : tr.rf_misalignment_deg())
    if (!std::isfinite(v) || std::abs(v) > 5.0)
      throw file.error("truth.rf_misalignment_deg", "must be finite and within +-5 degrees");
  if (tr.has_receiver_noise_mrad() && !(std::isfinite(tr.receiver_noise_mrad()) &&
                                        tr.receiver_noise_mrad() >= 0 && tr.receiver_noise_mrad() <= 1000))
    throw file.error("truth.receiver_noise_mrad", "must be within [0, 1000] mrad");
  for (int i = 0; i < tr.signal_loss_size(); ++i) {
    const auto& iv = tr.signal_loss(i);
    const std::string where = "truth.signal_loss[" + std::to_string(i) + "]";
    if (!(std::isfinite(iv.from_s()) && std::isfinite(iv.to_s()) && iv.from_s() >= 0 &&
          iv.from_s() < iv.to_s()))
      throw file.error(where, "needs 0 <= from_s < to_s (finite)");
    if (iv.from_s() > sc.duration_s()) throw file.error(where + ".from_s", "lies beyond duration_s");
  }
  if (!std::isfinite(sc.predict_from_s()) || !std::isfinite(sc.predict_to_s()) ||
      sc.predict_from_s() < -86400 || (sc.predict_to_s() != 0 && sc.predict_to_s() <= sc.predict_from_s()))
    throw file.error("predict_to_s", "needs predict_from_s < predict_to_s (or 0: the next pass), finite");
  plan.name = sc.name().empty() ? fs::path(path).stem().string() : sc.name();
  plan.lockstep = sc.clock() == LOCKSTEP;
  plan.rate_hz = sc.servo_rate_hz() > 0 ? sc.servo_rate_hz() : plan.station.station.servo().rate_hz();
  plan.epoch_utc = sc.has_start_utc() ? sc.start_utc() : kDefaultEpoch;
  try {
    plan.epoch_tai = meridian::time::parse_iso_utc(plan.epoch_utc);
  } catch (const std::exception& e) {
    throw file.error("start_utc", e.what());
  }
  // A target with its files read in, checked to name exactly one kind.
  auto inline_target = [&](Target t, const std::string& where) {
    try {
      if (t.has_tle_file()) t.set_tle(read_file(resolve_path(t.tle_file(), dir)));
      if (t.has_env_file()) t.set_env(read_file(resolve_path(t.env_file(), dir)));
      if (t.has_xy_file()) t.set_xy(read_file(resolve_path(t.xy_file(), dir)));
    } catch (const std::exception& e) {
      throw file.error(where, e.what());
    }
    t.clear_tle_file();
    t.clear_env_file();
    t.clear_xy_file();
    const int kinds = (t.has_tle() ? 1 : 0) + (t.has_ra_deg() || t.has_dec_deg() ? 1 : 0) +
                      (t.has_circular() ? 1 : 0) + (t.has_env() ? 1 : 0) + (t.has_xy() ? 1 : 0);
    if (kinds != 1)
      throw file.error(where, "exactly one of tle(_file), ra_deg/dec_deg, circular, env(_file), xy(_file)");
    if ((t.has_ra_deg() && !(t.ra_deg() >= 0 && t.ra_deg() < 360)) ||
        (t.has_dec_deg() && !(std::abs(t.dec_deg()) <= 90)))
      throw file.error(where, "ra_deg within [0, 360), dec_deg within [-90, 90]");
    if (t.has_circular()) {
      const auto& c = t.circular();
      if (!(std::isfinite(c.height_km()) && c.height_km() >= 100 && c.height_km() <= 50000))
        throw file.error(where + ".circular.height_km", "must be within [100, 50000] km");
      if (!(std::isfinite(c.cross_track_km()) && std::abs(c.cross_track_km()) <= 5000))
        throw file.error(where + ".circular.cross_track_km", "must be within +-5000 km");
      if (!(std::isfinite(c.track_az_deg()) && std::abs(c.track_az_deg()) <= 360))
        throw file.error(where + ".circular.track_az_deg", "must be within +-360 degrees");
      if (!(std::isfinite(c.tca_s()) && std::abs(c.tca_s()) <= 7 * 86400.0))
        throw file.error(where + ".circular.tca_s", "must be finite and within a week");
    }
    return t;
  };
  if (sc.has_target()) plan.target = inline_target(sc.target(), "target");
  for (const auto& m : sc.compare_modes()) {
    if (m != "AUTOTRACK" && m != "PROGRAM" && m != "AUGMENT" && m != "AUGMENT_ESTIMATOR")
      throw file.error("compare_modes",
                       "each one of AUTOTRACK, PROGRAM, AUGMENT, AUGMENT_ESTIMATOR; got '" + m + "'");
    plan.compare_modes.push_back(m);
  }
  // One meridian-augment per run: its correction is the filter's or the estimator's, not both.
  std::string method_at;
  auto use_method = [&](const std::string& where, const std::string& method) {
    if (!plan.augment_method.empty() && plan.augment_method != method)
      throw file.error(
          where, "AUGMENT (the report's filter) and AUGMENT_ESTIMATOR in one run (the other at " + method_at +
                     "): one meridian-augment sends one kind of correction");
    plan.augment_method = method;
    method_at = where;
  };
  for (int i = 0; i < sc.timeline_size(); ++i) {
    const auto& c = sc.timeline(i);
    const std::string where = "timeline[" + std::to_string(i) + "]";
    if (!(c.at_s() >= 0 && c.at_s() <= sc.duration_s()))
      throw file.error(where + ".at_s", "must be within [0, duration_s]");
    Event ev;
    ev.at_s = c.at_s();
    ev.label = c.label();
    const int actions = (c.has_mode() ? 1 : 0) + (c.has_kill() ? 1 : 0) + (c.has_restart() ? 1 : 0) +
                        (c.has_retarget() ? 1 : 0) + (c.has_pointing() ? 1 : 0) + (c.has_acquire() ? 1 : 0) +
                        (c.readiness() ? 1 : 0);
    if (actions == 0 && !c.has_label())
      throw file.error(where, "needs mode, kill, restart, retarget, pointing, acquire, readiness or a label");
    if (actions > 1)
      throw file.error(where, "one of mode, kill, restart, retarget, pointing, acquire, readiness per entry");
    ev.readiness = c.readiness();
    if (c.has_mode()) {
      std::string m = c.mode();
      if (m == "TRACK") {
        if (track_mode.empty() && plan.compare_modes.empty())
          throw file.error(where + ".mode", "TRACK stands for each of compare_modes; none given");
        m = track_mode;
      }
      // AUGMENT_ESTIMATOR: the servo in AUGMENT on the predict-error estimator's correction.
      if (m == "AUGMENT_ESTIMATOR") {
        use_method(where + ".mode", "estimator");
        m = "AUGMENT";
      } else if (m == "AUGMENT") {
        use_method(where + ".mode", "filter");
      }
      if (!m.empty()) {
        meridian::servo::ServoMode sm;
        if (!meridian::servo::parse_mode(m.c_str(), sm) || sm == meridian::servo::ServoMode::kFault)
          throw file.error(where + ".mode", "unknown mode '" + c.mode() + "'");
        ev.mode = static_cast<meridian::msg::ServoMode>(static_cast<int>(sm));
      }
      // Exactly the values the mode takes: one per axis for the manual modes and TEST, none otherwise.
      const bool takes_values =
          ev.mode && (*ev.mode == meridian::msg::MODE_MANUAL_POSITION ||
                      *ev.mode == meridian::msg::MODE_MANUAL_RATE || *ev.mode == meridian::msg::MODE_TEST);
      if (c.value_deg_size() != (takes_values ? 2 : 0))
        throw file.error(where + ".value_deg", std::string("mode ") + c.mode() + " takes " +
                                                   (takes_values ? "one value per axis (two)" : "no values") +
                                                   ", got " + std::to_string(c.value_deg_size()));
      for (int k = 0; k < c.value_deg_size(); ++k) {
        if (!std::isfinite(c.value_deg(k))) throw file.error(where + ".value_deg", "must be finite");
        ev.mode_value_rad[static_cast<std::size_t>(k)] = c.value_deg(k) * kDegToRad;
      }
    }
    auto known_process = [&](const std::string& n, const std::string& field) {
      const auto& all = station_processes();
      if (std::find(all.begin(), all.end(), n) == all.end())
        throw file.error(where + "." + field, "unknown process '" + n + "'");
    };
    if (c.has_kill()) {
      known_process(c.kill(), "kill");
      ev.kill = c.kill();
    }
    if (c.has_restart()) {
      known_process(c.restart(), "restart");
      ev.restart = c.restart();
    }
    if ((c.has_retarget() || c.has_pointing()) && !plan.target)
      throw file.error(where, "retarget and pointing commands need a scenario target");
    if (c.has_retarget()) ev.retarget = inline_target(c.retarget(), where + ".retarget");
    if ((c.has_retarget_from_s() || c.has_retarget_to_s()) && !c.has_retarget())
      throw file.error(where, "retarget_from_s and retarget_to_s go with a retarget");
    if (c.has_retarget_from_s() || c.has_retarget_to_s()) {
      const double from = c.retarget_from_s(), to = c.retarget_to_s();
      if (!std::isfinite(from) || from < -86400 || from > sc.duration_s())
        throw file.error(where + ".retarget_from_s", "within -86400 .. duration_s, finite");
      if (!std::isfinite(to) || (to != 0 && (to <= from || to > sc.duration_s() + 86400)))
        throw file.error(where + ".retarget_to_s",
                         "after retarget_from_s and at most a day beyond duration_s (or 0: the next pass)");
      ev.retarget_from_s = from;
      ev.retarget_to_s = to;
    }
    if (c.has_pointing()) {
      meridian::msg::PointingAction a;
      if (!meridian::msg::from_string("POINTING_" + c.pointing(), a))
        throw file.error(where + ".pointing",
                         "one of FOLLOW, RELEASE, TIME_BIAS, POSITION_BIAS, SCAN_START, SCAN_STOP");
      ev.pointing = a;
      if (c.pointing_value_size() > 2) throw file.error(where + ".pointing_value", "at most two values");
      for (int k = 0; k < c.pointing_value_size(); ++k) {
        const double v = c.pointing_value(k);
        if (!std::isfinite(v)) throw file.error(where + ".pointing_value", "must be finite");
        // A time bias is in seconds; angles and the scan's deg/s become radians.
        ev.pointing_value[static_cast<std::size_t>(k)] =
            a == meridian::msg::POINTING_TIME_BIAS ? v : v * kDegToRad;
      }
    }
    if (c.has_acquire()) {
      if (c.acquire() != "AUTOTRACK" && c.acquire() != "AUGMENT" && c.acquire() != "AUGMENT_ESTIMATOR")
        throw file.error(where + ".acquire", "AUTOTRACK, AUGMENT or AUGMENT_ESTIMATOR");
      if (c.acquire() != "AUTOTRACK")
        use_method(where + ".acquire", c.acquire() == "AUGMENT" ? "filter" : "estimator");
      if (!plan.target) throw file.error(where + ".acquire", "an acquisition needs a scenario target");
      ev.acquire = c.acquire() == "AUTOTRACK" ? meridian::msg::MODE_AUTOTRACK : meridian::msg::MODE_AUGMENT;
      if (c.pointing_value_size() == 2) {
        if (!(c.pointing_value(0) > 0 && c.pointing_value(1) > 0))
          throw file.error(where + ".pointing_value", "scan velocity (deg/s) and radius (deg) must be > 0");
        ev.scan = {c.pointing_value(0) * kDegToRad, c.pointing_value(1) * kDegToRad};
      }
    }
    plan.receiver =
        plan.receiver || ev.acquire.has_value() ||
        (ev.mode && (*ev.mode == meridian::msg::MODE_AUTOTRACK || *ev.mode == meridian::msg::MODE_AUGMENT));
    plan.timeline.push_back(ev);
  }
  if (!track_mode.empty()) plan.receiver = true;
  std::stable_sort(plan.timeline.begin(), plan.timeline.end(),
                   [](const Event& a, const Event& b) { return a.at_s < b.at_s; });
  for (int i = 0; i < sc.faults_size(); ++i) {
    const auto& f = sc.faults(i);
    const std::string where = "faults[" + std::to_string(i) + "]";
    if (!(f.at_s() >= 0 && f.at_s() <= sc.duration_s()))
      throw file.error(where + ".at_s", "must be within [0, duration_s]");
    if (f.axis() < 0 || f.axis() > 2) throw file.error(where + ".axis", "1 or 2, or 0 for the plant");
    if (f.has_factor() == f.has_value())
      throw file.error(where + ".factor", "give factor or value, not both or neither");
    if (f.has_factor() && !(std::isfinite(f.factor()) && f.factor() >= 0))
      throw file.error(where + ".factor", "must be a finite number >= 0");
    if (f.has_value() && !std::isfinite(f.value())) throw file.error(where + ".value", "must be finite");
    bool known = false;
    if (f.axis() == 0) {
      for (const char* k : {"mains_v_rms", "mains_hz", "dc_ripple", "oil_cooling", "true_sensitivity_factor"})
        known = known || f.parameter() == k;
    } else {
      const auto* fd = meridian::config::PlantAxis::descriptor()->FindFieldByName(f.parameter());
      known =
          f.parameter() == "encoder_stuck_bit" ||
          (fd && fd->cpp_type() == google::protobuf::FieldDescriptor::CPPTYPE_DOUBLE && !fd->is_repeated());
    }
    if (!known)
      throw file.error(
          where + ".parameter",
          "'" + f.parameter() + "' is not a fault " +
              (f.axis() == 0
                   ? "of the plant: mains_v_rms, mains_hz, dc_ripple, oil_cooling, true_sensitivity_factor"
                   : "of an axis: a plant.axis number of the station file, or encoder_stuck_bit"));
    FaultEvent ev;
    ev.at_s = f.at_s();
    ev.axis = f.axis();
    ev.parameter = f.parameter();
    if (f.has_factor()) ev.factor = f.factor();
    if (f.has_value()) ev.value = f.value();
    plan.faults.push_back(ev);
  }
  std::stable_sort(plan.faults.begin(), plan.faults.end(),
                   [](const FaultEvent& a, const FaultEvent& b) { return a.at_s < b.at_s; });
  return plan;
}

}  // namespace meridian::scenario
