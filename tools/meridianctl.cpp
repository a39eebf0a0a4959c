// meridianctl: the operator's command line, and the first external subscriber. It uses only the IDL
// types and the QoS profiles, as a user's own tool would.
#include <CLI/CLI.hpp>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <sstream>
#include <thread>

#include "astro/star_trajectory.hpp"
#include "config/deployment.hpp"
#include "config/station.hpp"
#include "ctl_alarms.hpp"
#include "ctl_command.hpp"
#include "ctl_live.hpp"
#include "ctl_security.hpp"
#include "dds/catalogue.hpp"
#include "dds/participant.hpp"
#include "diag/burst_analysis.hpp"
#include "idl_json.hpp"
#include "node/cli.hpp"
#include "node/node.hpp"
#include "node/stop.hpp"
#include "pass_report.hpp"
#include "predict_core.hpp"
#include "predict_wire.hpp"
#include "recording.hpp"
#include "security/security.hpp"
#include "servo_core.hpp"
#include "systemd.hpp"
#include "time/clock.hpp"
#include "tool_json.hpp"

namespace {

using namespace std::chrono_literals;
namespace msg = meridian::msg;
namespace topic = meridian::dds::topic;
using meridian::tools::command_seq;
using meridian::tools::json;
using meridian::tools::send_and_wait;
using meridian::tools::short_name;

void flatten(const json& j, const std::string& prefix, std::string& out) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it)
      flatten(it.value(), prefix.empty() ? it.key() : prefix + "." + it.key(), out);
  } else if (j.is_array()) {
    for (std::size_t i = 0; i < j.size(); ++i) flatten(j[i], prefix + "[" + std::to_string(i) + "]", out);
  } else {
    if (!out.empty()) out += ' ';
    out += prefix + "=" + (j.is_string() ? j.get<std::string>() : j.dump());
  }
}

/// Prints samples of one catalogue topic; every field through the JSON generated from the IDL.
template <class Tag>
int echo_topic(meridian::dds::Participant& p, int count, bool as_json, double timeout_s) {
  auto reader = p.reader<Tag>();
  typename Tag::Type sample;
  int seen = 0;
  meridian::tools::ListenWindow window(timeout_s);
  while (window.open(reader) && (count <= 0 || seen < count)) {
    if (!reader.wait(100ms)) continue;
    while ((count <= 0 || seen < count) && reader.take(sample)) {
      const json j = sample;
      if (as_json) {
        std::cout << j.dump() << "\n";
      } else {
        std::string line;
        flatten(j, "", line);
        std::cout << line << "\n";
      }
      std::cout.flush();
      ++seen;
    }
  }
  return (count > 0 && seen < count) ? 3 : 0;
}

int status(meridian::dds::Participant& p, const std::string& antenna, double wait_s, bool as_json) {
  auto states = p.reader<topic::ServiceState>();
  auto servo = p.reader<topic::ServoStatus>();
  std::map<std::string, msg::ServiceState> seen;
  std::map<std::string, msg::ServoStatus> servos;  // the last of each antenna's servo
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(wait_s);
  while (std::chrono::steady_clock::now() < end && !meridian::node::stop_requested()) {
    msg::ServiceState s;
    while (states.take(s)) {
      if (antenna.empty() || s.antenna() == antenna) seen[s.antenna() + "/" + s.service()] = s;
    }
    msg::ServoStatus x;
    while (servo.take(x))
      if (antenna.empty() || x.antenna() == antenna) servos[x.antenna()] = x;
    std::this_thread::sleep_for(50ms);
  }
  if (as_json) {
    // "servo": the named antenna's (with none named, the last by name); "servos": each antenna's.
    json out = {{"services", json::array()}, {"servos", json::object()}};
    for (const auto& [k, s] : seen) out["services"].push_back(s);
    for (const auto& [a, x] : servos) out["servos"][a] = x;
    if (!servos.empty()) out["servo"] = servos.rbegin()->second;
    std::cout << out.dump() << "\n";
  } else {
    std::printf("%-10s %-20s %-9s %-8s %s\n", "antenna", "service", "state", "pid", "reason");
    for (const auto& [k, s] : seen) {
      std::printf("%-10s %-20s %-9s %-8d %s\n", s.antenna().c_str(), s.service().c_str(),
                  short_name(msg::to_string(s.state())).c_str(), s.pid(), s.reason().c_str());
    }
    for (const auto& [a, st] : servos) {
      const std::string who = servos.size() > 1 ? "servo of " + a : "servo";
      std::printf(
          "%s mode %s (%s); axis1 %.4f deg err %.4f mrad; axis2 %.4f deg err %.4f mrad; overruns %llu\n",
          who.c_str(), short_name(msg::to_string(st.mode())).c_str(), st.reason().c_str(),
          st.axis()[0].angle_rad() * meridian::config::kRadToDeg, st.axis()[0].error_rad() * 1e3,
          st.axis()[1].angle_rad() * meridian::config::kRadToDeg, st.axis()[1].error_rad() * 1e3,
          static_cast<unsigned long long>(st.overruns()));
    }
    if (servos.empty()) std::printf("servo: no status seen in %.1f s\n", wait_s);
  }
  return seen.empty() ? 3 : 0;
}

int mode(meridian::dds::Participant& p, const std::string& antenna, const std::string& mode_text,
         std::vector<double> values, bool brake_test, double wait_s) {
  meridian::servo::ServoMode m;
  if (!meridian::servo::parse_mode(mode_text.c_str(), m)) {
    std::cerr << "meridianctl: unknown mode '" << mode_text << "'\n";
    return 2;
  }
  if (brake_test && m != meridian::servo::ServoMode::kTest) {
    std::cerr << "meridianctl mode " << mode_text << ": --brake-test goes with TEST\n";
    return 2;
  }
  // Exactly the values the mode takes: one per axis for the manual modes and TEST, none otherwise.
  using meridian::servo::ServoMode;
  const std::size_t needed =
      m == ServoMode::kManualPosition || m == ServoMode::kManualRate || m == ServoMode::kTest ? 2 : 0;
  if (values.size() != needed) {
    std::cerr << "meridianctl mode " << mode_text << ": needs " << needed << " value"
              << (needed == 1 ? "" : "s") << (needed ? " (one per axis)" : "") << ", got " << values.size()
              << "\n";
    return 2;
  }
  for (double v : values) {
    if (!std::isfinite(v)) {
      std::cerr << "meridianctl mode " << mode_text << ": values must be finite numbers\n";
      return 2;
    }
  }
  msg::ModeCommand c;
  c.antenna(antenna);
  c.tai_ns(meridian::time::RealClock().now());
  c.seq(command_seq());
  c.mode(static_cast<msg::ServoMode>(static_cast<int>(m)));
  values.resize(2, 0.0);
  const double unit = brake_test ? 1.0 : meridian::config::kDegToRad;  // the brake test's values are mA
  c.value()[0] = values[0] * unit;
  c.value()[1] = values[1] * unit;
  c.brake_test(brake_test);
  c.source("meridianctl");
  return send_and_wait<topic::ServoMode, topic::ServoAck>(p, c, "mode", wait_s);
}

/// meridianctl reset: leave FAULT for STANDBY once its cause is gone.
int reset(meridian::dds::Participant& p, const std::string& antenna, double wait_s) {
  msg::ModeCommand c;
  c.antenna(antenna);
  c.tai_ns(meridian::time::RealClock().now());
  c.seq(command_seq());
  c.mode(msg::MODE_STANDBY);
  c.fault_reset(true);
  c.source("meridianctl");
  return send_and_wait<topic::ServoMode, topic::ServoAck>(p, c, "reset", wait_s);
}

int burst(meridian::dds::Participant& p, const std::string& antenna, const std::string& channel,
          double rate_hz, unsigned count, bool as_json, double wait_s) {
  auto writer = p.writer<topic::BurstRequest>();
  auto answers = p.reader<topic::Burst>();
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(wait_s);
  while (writer.matched() == 0 && std::chrono::steady_clock::now() < end) std::this_thread::sleep_for(20ms);
  if (writer.matched() == 0) {
    std::cerr << "meridianctl: no gateway is listening on " << topic::BurstRequest::name << " (domain "
              << p.domain() << ")\n";
    return 3;
  }
  std::this_thread::sleep_for(100ms);
  msg::BurstRequest r;
  r.antenna(antenna);
  r.tai_ns(meridian::time::RealClock().now());
  r.seq(command_seq());
  r.channel(channel);
  r.rate_hz(rate_hz);
  r.count(count);
  writer.write(r);
  while (std::chrono::steady_clock::now() < end) {
    if (!answers.wait(100ms)) continue;
    msg::RawBurst b;
    while (answers.take(b)) {
      if (b.request_seq() != r.seq()) continue;
      if (!b.error().empty()) {
        std::cerr << "meridianctl: burst refused: " << b.error() << "\n";
        return 4;
      }
      const auto dc = meridian::diag::dc_figures(b.samples());
      json out = b;
      out["mean"] = dc.mean;
      out["ripple_rms"] = dc.ripple_rms;
      if (channel == "ac_mains") {
        const auto ac = meridian::diag::ac_figures(b.samples(), b.rate_hz());
        out["v_rms"] = ac.valid ? json(ac.v_rms) : json(nullptr);
        out["frequency_hz"] = ac.valid ? json(ac.frequency_hz) : json(nullptr);
        if (!ac.valid) out["ac_note"] = ac.why;
      }
      if (as_json) {
        std::cout << out.dump() << "\n";
      } else {
        std::printf("%s: %zu samples at %.0f Hz; mean %.6g, ripple rms %.6g", channel.c_str(),
                    b.samples().size(), b.rate_hz(), dc.mean, dc.ripple_rms);
        if (out.contains("v_rms") && !out["v_rms"].is_null())
          std::printf("; V_rms %.4g, frequency %.4g Hz (1972 section 2.1)", out["v_rms"].get<double>(),
                      out["frequency_hz"].get<double>());
        std::printf("\n");
      }
      return 0;
    }
  }
  std::cerr << "meridianctl: no burst within " << wait_s << " s\n";
  return 3;
}

int design(double lat_deg, double dec_deg, double error_deg, double omega, double motor_deg_s, bool as_json) {
  // The model's azimuth rates grow without bound toward the poles (a star at the pole does not move).
  const char* why = nullptr;
  if (!(std::abs(lat_deg) <= 89.9))
    why = "--lat must be within +-89.9 degrees";
  else if (!(std::abs(dec_deg) <= 89.9))
    why = "--dec must be within +-89.9 degrees (a star at the pole does not move)";
  else if (!(error_deg > 0 && error_deg <= 10))
    why = "--error-deg must be within (0, 10] degrees";
  else if (!(omega > 0 && omega <= 1e-2))
    why = "--omega-rad-s must be within (0, 0.01] rad/s (sidereal: 7.29e-5)";
  else if (!(motor_deg_s >= 0 && motor_deg_s <= 360))
    why = "--motor-max-rate-deg-s must be within [0, 360] deg/s";
  if (why) {
    std::cerr << "meridianctl design: " << why << "\n";
    return 2;
  }
  const auto d = meridian::astro::star_design(lat_deg, dec_deg, error_deg, omega,
                                              motor_deg_s * meridian::config::kDegToRad);
  json regions = json::array();
  for (const auto& r : d.near_zero_rate)
    regions.push_back({{"from_hour_angle_deg", r.from_deg}, {"to_hour_angle_deg", r.to_deg}});
  const json j = {{"latitude_deg", lat_deg},
                  {"declination_deg", dec_deg},
                  {"error_deg", error_deg},
                  {"omega_rad_s", omega},
                  {"A", d.geometry.a},
                  {"B", d.geometry.b},
                  {"C", d.geometry.c},
                  {"D", d.geometry.d},
                  {"rises", d.rises},
                  {"circumpolar", d.circumpolar},
                  {"rise_hour_angle_deg", d.rise_hour_angle_deg},
                  {"az_rate_at_transit_rad_s", d.az_rate_at_transit_rad_s},
                  {"max_az_rate_rad_s", d.max_az_rate_rad_s},
                  {"max_az_rate_deg_min", d.max_az_rate_deg_min},
                  {"max_az_accel_deg_s2", d.max_az_accel_deg_s2},
                  {"max_az_accel_hour_angle_deg", d.max_az_accel_hour_angle_deg},
                  {"max_el_deg", d.max_el_deg},
                  {"max_el_rate_deg_min", d.max_el_rate_deg_min},
                  {"max_el_rate_hour_angle_deg", d.max_el_rate_hour_angle_deg},
                  {"max_el_rate_elevation_deg", d.max_el_rate_elevation_deg},
                  {"max_el_accel_deg_min2", d.max_el_accel_deg_min2},
                  {"max_el_accel_hour_angle_deg", d.max_el_accel_hour_angle_deg},
                  {"max_abs_el_accel_deg_min2", d.max_abs_el_accel_deg_min2},
                  {"motor_max_rate_rad_s", d.motor_max_rate_rad_s},
                  {"near_zero_rate_regions", regions},
                  {"near_zero_fraction", d.near_zero_fraction},
                  {"bandwidth_rad_s", d.bandwidth_rad_s}};
  if (as_json) {
    std::cout << j.dump() << "\n";
    return 0;
  }
  std::printf("Star of declination %.4f deg seen from latitude %.4f deg (1956 NRL model, omega %.6e rad/s)\n",
              dec_deg, lat_deg, omega);
  std::printf("  A = cos(phi) tan(delta)         %10.5f\n  B = sin(phi)                    %10.5f\n",
              d.geometry.a, d.geometry.b);
  std::printf("  C = cos(phi - delta)            %10.5f\n  D = 2 cos(phi) cos(delta)       %10.5f\n",
              d.geometry.c, d.geometry.d);
  if (!d.rises) {
    std::printf("  never rises above the horizon\n");
    return 0;
  }
  std::printf("  rise/set hour angle (eq. 15)    %s%9.3f deg\n", d.circumpolar ? "circumpolar " : "+-",
              d.rise_hour_angle_deg);
  std::printf("  max elevation (transit)         %10.3f deg\n", d.max_el_deg);
  std::printf("  azimuth rate at transit (eq. 9) %10.4e rad/s = %.4f deg/min (the largest of the pass)\n",
              d.az_rate_at_transit_rad_s, d.az_rate_at_transit_rad_s / meridian::config::kDegToRad * 60.0);
  std::printf("  max azimuth acceleration        %10.4e deg/s^2 at hour angle %.2f deg\n",
              d.max_az_accel_deg_s2, d.max_az_accel_hour_angle_deg);
  std::printf("  max elevation rate (eq. 24)     %10.4f deg/min at hour angle +-%.2f deg, h = %.2f deg\n",
              d.max_el_rate_deg_min, d.max_el_rate_hour_angle_deg, d.max_el_rate_elevation_deg);
  std::printf(
      "  max elevation accel (eq. 28)    %10.4e deg/min^2 at hour angle +-%.2f deg (largest magnitude %.4e "
      "at transit)\n",
      d.max_el_accel_deg_min2, d.max_el_accel_hour_angle_deg, d.max_abs_el_accel_deg_min2);
  std::printf(
      "  near-zero azimuth rate (< 1 %% of %.4e rad/s, a 100:1 motor): %zu region(s), %.1f %% of the pass\n",
      d.motor_max_rate_rad_s, d.near_zero_rate.size(), 100 * d.near_zero_fraction);
  for (const auto& r : d.near_zero_rate)
    std::printf("      hour angle %8.2f to %8.2f deg\n", r.from_deg, r.to_deg);
  std::printf("  azimuth bandwidth omega_1 (eq. 30) for %.4f deg error: %.4f rad/s\n", error_deg,
              d.bandwidth_rad_s);
  return 0;
}

struct PredictArgs {
  std::string site, tle, omm, env, xy, star, from, to, fixed_azel, fixed_xy;
  long norad = 0;
  double step = 1.0;
  double mask_deg = NAN;  // elevation mask for --passes (default: the station's, or 0 with --site)
  bool passes = false, sun = false, moon = false;
};

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// The target of predict/target options as a predict-core request (files read in, degrees to radians).
/// Returns "" or why the options do not name one target.
std::string target_request(const PredictArgs& a, meridian::predict::Request& r) {
  using meridian::config::kDegToRad;
  using meridian::predict::TargetKind;
  r.norad = a.norad;
  if (!a.tle.empty()) {
    r.kind = TargetKind::kTle;
    r.source = a.tle;
    r.text = slurp(a.tle);
  } else if (!a.omm.empty()) {
    r.kind = TargetKind::kOmm;
    r.source = a.omm;
    r.text = slurp(a.omm);
  } else if (!a.env.empty()) {
    r.kind = TargetKind::kEnv;
    r.source = a.env;
    r.text = slurp(a.env);
  } else if (!a.xy.empty()) {
    r.kind = TargetKind::kXy;
    r.source = a.xy;
    r.text = slurp(a.xy);
  } else if (!a.star.empty()) {
    double ra = 0, dec = 0, pmra = 0, pmdec = 0;
    char extra = 0;
    const int n = std::sscanf(a.star.c_str(), "%lf,%lf,%lf,%lf%c", &ra, &dec, &pmra, &pmdec, &extra);
    if ((n != 2 && n != 4) || !(ra >= 0 && ra < 360) || !(std::abs(dec) <= 90))
      return "--star wants RA_DEG,DEC_DEG[,PMRA_MAS_YR,PMDEC_MAS_YR] (ICRS, RA in [0, 360)), got '" + a.star +
             "'";
    const double mas = kDegToRad / 3.6e6;
    const double cd = std::cos(dec * kDegToRad);
    r.kind = TargetKind::kStar;
    r.ra_rad = ra * kDegToRad;
    r.dec_rad = dec * kDegToRad;
    // Catalogues give pmRA as mu_alpha cos(delta); ERFA wants dRA/dt.
    r.pm_ra_rad_yr = std::abs(cd) > 1e-9 ? pmra * mas / cd : 0.0;
    r.pm_dec_rad_yr = pmdec * mas;
  } else if (a.sun) {
    r.kind = TargetKind::kSun;
  } else if (a.moon) {
    r.kind = TargetKind::kMoon;
  } else if (!a.fixed_azel.empty() || !a.fixed_xy.empty()) {
    double f1 = 0, f2 = 0;
    const std::string& txt = a.fixed_azel.empty() ? a.fixed_xy : a.fixed_azel;
    if (std::sscanf(txt.c_str(), "%lf,%lf", &f1, &f2) != 2) return "--fixed-azel/--fixed-xy want A_DEG,B_DEG";
    r.kind = a.fixed_azel.empty() ? TargetKind::kFixedXy : TargetKind::kFixedAzEl;
    r.fixed1_rad = f1 * kDegToRad;
    r.fixed2_rad = f2 * kDegToRad;
  } else {
    return "name a target: --tle, --omm, --env, --xy, --star, --sun, --moon, --fixed-azel or --fixed-xy";
  }
  return "";
}

// One CSV row: utc,az_deg,el_deg,x_deg,y_deg,range_km,range_rate_km_s (range columns empty when unknown).
void print_row(const meridian::astro::PredictPoint& p, bool has_range) {
  const double d = meridian::config::kRadToDeg;
  if (has_range) {
    std::printf("%s,%.6f,%.6f,%.6f,%.6f,%.6f,%.9f\n", meridian::time::iso_utc(p.tai).c_str(), p.az_rad * d,
                p.el_rad * d, p.x_rad * d, p.y_rad * d, p.range_km, p.range_rate_km_s);
  } else {
    std::printf("%s,%.6f,%.6f,%.6f,%.6f,,\n", meridian::time::iso_utc(p.tai).c_str(), p.az_rad * d,
                p.el_rad * d, p.x_rad * d, p.y_rad * d);
  }
}

/// meridianctl predict: the predict service's own core (the same Target), printed as CSV.
int predict(const PredictArgs& a, const std::string& station_path) {
  namespace ma = meridian::astro;
  using meridian::config::kDegToRad;
  ma::GeodeticSite site;
  ma::Weather weather;  // with --site: no refraction
  double mask_deg = std::isfinite(a.mask_deg) ? a.mask_deg : 0.0;
  double beam_rad = 0;  // the station receiver's beam, that an ENV or X/Y spacing is judged against
  if (!a.site.empty()) {
    double lat = 0, lon = 0, h = 0;
    char extra = 0;
    if (std::sscanf(a.site.c_str(), "%lf,%lf,%lf%c", &lat, &lon, &h, &extra) != 3 || !(std::abs(lat) <= 90) ||
        !(lon >= -180 && lon <= 360) || !(h >= -500 && h <= 9000)) {
      std::cerr << "meridianctl predict: --site wants LAT_DEG,LON_DEG,HEIGHT_M (|lat| <= 90, lon -180..360, "
                   "height -500..9000 m), got '"
                << a.site << "'\n";
      return 2;
    }
    site = {lat * kDegToRad, lon * kDegToRad, h};
  } else {
    const auto st = meridian::config::load_station(station_path);
    if (!std::isfinite(a.mask_deg)) mask_deg = st.station.site().elevation_mask_deg();
    const auto& w = st.station.weather();
    weather = {w.pressure_hpa(), w.temperature_c(), w.relative_humidity(), w.wavelength_um()};
    site = {st.station.site().latitude_deg() * kDegToRad, st.station.site().longitude_deg() * kDegToRad,
            st.station.site().height_m()};
    beam_rad = meridian::config::beamwidth_rad(st.station.receiver());
  }
  const auto from = meridian::time::parse_iso_utc(a.from), to = meridian::time::parse_iso_utc(a.to);
  if (to < from) throw std::invalid_argument("--to must not be before --from");
  if (!(a.step > 0) || a.step > 86400)
    throw std::invalid_argument("--step must be within (0, 86400] seconds");
  if (!std::isfinite(mask_deg) || std::abs(mask_deg) > 90)
    throw std::invalid_argument("--mask-deg within [-90, 90]");
  const auto step = meridian::time::nanoseconds(a.step);
  // Rows are bounded by the step; a pass search chooses its own step, so only its span is bounded.
  if (!a.passes && (to - from) / step > 10'000'000)
    throw std::invalid_argument("more than 10 million rows: widen --step");
  if (a.passes && to - from > meridian::time::nanoseconds(400 * 86400.0))
    throw std::invalid_argument("--passes searches at most 400 days");
  meridian::predict::Request req;
  if (const std::string why = target_request(a, req); !why.empty()) {
    std::cerr << "meridianctl predict: " << why << "\n";
    return 2;
  }
  req.beamwidth_rad = beam_rad;
  meridian::predict::Target target;
  if (const std::string why = meridian::predict::Target::resolve(req, site, weather, target); !why.empty())
    throw std::runtime_error(why);
  if (!target.warning().empty()) std::cerr << "meridianctl predict: warning: " << target.warning() << "\n";
  if (a.passes) {
    std::printf("aos_utc,tca_utc,los_utc,max_el_deg\n");
    for (const auto& p : target.passes(from, to, mask_deg * kDegToRad)) {
      std::printf("%s,%s,%s,%.6f\n", meridian::time::iso_utc(p.aos).c_str(),
                  meridian::time::iso_utc(p.tca).c_str(), meridian::time::iso_utc(p.los).c_str(),
                  p.max_el_rad * meridian::config::kRadToDeg);
    }
    return 0;
  }
  std::printf("utc,az_deg,el_deg,x_deg,y_deg,range_km,range_rate_km_s\n");
  if (req.kind == meridian::predict::TargetKind::kEnv || req.kind == meridian::predict::TargetKind::kXy) {
    // An ENV or X/Y message is its own table: its rows inside the window, on the step.
    for (const auto& p : target.env_rows()) {
      if (p.tai < from || p.tai > to || (p.tai - from) % step != 0) continue;
      print_row(p, target.has_range());
    }
    return 0;
  }
  for (auto t = from; t <= to; t += step) {
    ma::PredictPoint p;
    std::string why;
    if (target.look(t, p, why) == meridian::predict::LookStatus::kFailed) {
      std::cerr << "meridianctl predict: stopped: " << why << "\n";
      return 5;
    }
    print_row(p, target.has_range());
  }
  return 0;
}

int target(meridian::dds::Participant& p, const std::string& antenna, const PredictArgs& a) {
  meridian::predict::Request req;
  if (const std::string why = target_request(a, req); !why.empty()) {
    std::cerr << "meridianctl target: " << why << "\n";
    return 2;
  }
  req.from = meridian::time::parse_iso_utc(a.from);
  req.to = a.to.empty() ? 0 : meridian::time::parse_iso_utc(a.to);
  msg::TargetRequest r = meridian::predict::to_wire(req);
  r.antenna(antenna);
  r.tai_ns(meridian::time::RealClock().now());
  r.seq(command_seq());
  return send_and_wait<topic::PredictRequest, topic::PredictAck>(p, r, "target");
}

/// meridianctl pointing ACTION [values]: one request to the pointing service, waiting for its ack.
int pointing(meridian::dds::Participant& p, const std::string& antenna, const std::string& action,
             const std::vector<double>& values, const std::string& target_name) {
  static const std::map<std::string, msg::PointingAction> kActions = {
      {"follow", msg::POINTING_FOLLOW},         {"release", msg::POINTING_RELEASE},
      {"time-bias", msg::POINTING_TIME_BIAS},   {"position-bias", msg::POINTING_POSITION_BIAS},
      {"scan-start", msg::POINTING_SCAN_START}, {"scan-stop", msg::POINTING_SCAN_STOP}};
  const auto it = kActions.find(action);
  if (it == kActions.end()) {
    std::cerr << "meridianctl pointing: action is one of follow, release, time-bias S, position-bias D1 D2, "
                 "scan-start [V_DEG_S R_DEG], scan-stop\n";
    return 2;
  }
  if ((action == "time-bias" && values.size() != 1) || (action == "position-bias" && values.size() != 2) ||
      (action == "scan-start" && values.size() != 0 && values.size() != 2)) {
    std::cerr << "meridianctl pointing: time-bias takes seconds, position-bias two angles in degrees, "
                 "scan-start none or deg/s and deg\n";
    return 2;
  }
  msg::PointingRequest r;
  r.antenna(antenna);
  r.tai_ns(meridian::time::RealClock().now());
  r.seq(command_seq());
  r.action(it->second);
  r.target(target_name);
  for (std::size_t i = 0; i < 2 && i < values.size(); ++i)
    r.value()[i] = action == "time-bias" ? values[i] : values[i] * meridian::config::kDegToRad;
  return send_and_wait<topic::PointingRequest, topic::PointingAck>(p, r, "pointing");
}

/// meridianctl estimate: the augment service's predict-error estimate; with --apply-time-bias its time bias
/// goes to the pointing service. The estimate is of the error of the demand, which already runs ahead by the
/// pointing service's time bias (the estimator moves with every change of it): what is sent is the bias in
/// use (the pointing state) plus the estimate, so that applying twice does not undo the first.
/// The newest sample of a state-class topic for `antenna` ("": any) within `wait_s`; false if none came.
template <class Tag>
bool newest_state(meridian::dds::Participant& p, const std::string& antenna, double wait_s,
                  typename Tag::Type& out) {
  auto reader = p.reader<Tag>();
  bool have = false;
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(wait_s);
  while (std::chrono::steady_clock::now() < end && !meridian::node::stop_requested() && !have) {
    typename Tag::Type x;
    while (reader.take(x))
      if (antenna.empty() || x.antenna() == antenna) {
        out = x;
        have = true;
      }
    if (!have) std::this_thread::sleep_for(50ms);
  }
  return have;
}

int estimate(meridian::dds::Participant& p, const std::string& antenna, double wait_s, bool as_json,
             bool apply) {
  msg::PredictErrorEstimate e;
  if (!newest_state<topic::AugmentEstimate>(p, antenna, wait_s, e)) {
    std::cerr << "meridianctl estimate: no estimate from meridian-augment in " << wait_s << " s\n";
    return 3;
  }
  constexpr double kArcsec = meridian::config::kRadToDeg * 3600.0;
  const auto& m = e.misalignment_rad();
  const auto& ms = e.misalignment_sigma_rad();
  if (as_json) {
    json out = e;
    out["pointing_model_terms"] = {{"ca_arcsec", m[0] * kArcsec}, {"ie_arcsec", -m[1] * kArcsec}};
    std::cout << out.dump() << "\n";
  } else {
    std::printf("target %s: %s, %s; %llu samples, %llu refused, %llu restarts\n",
                e.target().empty() ? "(none)" : e.target().c_str(),
                e.in_use() ? "its correction in use in AUGMENT" : "observing (augment.method FILTER)",
                e.updating() ? "estimating" : "held (no valid track error)",
                static_cast<unsigned long long>(e.samples()), static_cast<unsigned long long>(e.refused()),
                static_cast<unsigned long long>(e.refits()));
    std::printf("time bias      %+9.3f ms  +- %.3f ms\n", e.time_bias_s() * 1e3, e.time_bias_sigma_s() * 1e3);
    std::printf("misalignment   %+9.4f mrad +- %.4f across axis 2, %+9.4f mrad +- %.4f along it\n",
                m[0] * 1e3, ms[0] * 1e3, m[1] * 1e3, ms[1] * 1e3);
    std::printf("residual       %+9.4f / %+9.4f mrad (axis frame); correction 1-sigma %.4f / %.4f mrad\n",
                e.residual_rad()[0] * 1e3, e.residual_rad()[1] * 1e3, e.correction_sigma_rad()[0] * 1e3,
                e.correction_sigma_rad()[1] * 1e3);
    std::printf("for the next pass, add to pointing.model: ca_arcsec %+.1f, ie_arcsec %+.1f\n",
                m[0] * kArcsec, -m[1] * kArcsec);
  }
  if (!apply) return 0;
  if (!std::isfinite(e.time_bias_s()) || e.samples() == 0) {
    std::cerr << "meridianctl estimate: no time bias estimated yet; nothing sent\n";
    return 1;
  }
  msg::PointingState ps;
  if (!newest_state<topic::PointingState>(p, e.antenna(), wait_s, ps)) {
    std::cerr << "meridianctl estimate: no state from meridian-pointing for " << e.antenna() << " in "
              << wait_s << " s: the time bias in use is unknown; nothing sent\n";
    return 3;
  }
  const double total = ps.time_bias_s() + e.time_bias_s();
  std::printf("time bias to the pointing service: %+.3f ms in use %+.3f ms estimated = %+.3f ms\n",
              ps.time_bias_s() * 1e3, e.time_bias_s() * 1e3, total * 1e3);
  msg::PointingRequest r;
  r.antenna(e.antenna());
  r.tai_ns(meridian::time::RealClock().now());
  r.seq(command_seq());
  r.action(msg::POINTING_TIME_BIAS);
  r.value()[0] = total;
  return send_and_wait<topic::PointingRequest, topic::PointingAck>(p, r, "pointing");
}

int catalogue(bool markdown, const std::string& profiles) {
  if (markdown) {
    std::cout << meridian::tools::topics_markdown(profiles);
  } else {
    std::cout << meridian::tools::catalogue_json().dump(1) << "\n";
  }
  return 0;
}

}  // namespace
int main(int argc, char** argv) {
  CLI::App app{"meridianctl: Meridian station command line"};
  app.require_subcommand(1);
  std::string station_path = "deploy/stations/sim40.pbtxt";
  int domain = -1;
  std::string antenna;
  app.add_option("--station", station_path, "station file (antenna name, domain and profiles)");
  app.add_option("--domain", domain, "DDS domain (default: the station file's)")
      ->check(CLI::Range(0, static_cast<int>(meridian::dds::kMaxDomain)));
  app.add_option("--antenna", antenna,
                 "antenna key (default: the station's name; a station of several antennas names one, but for "
                 "status, alarms and echo, which list them all)");
  std::string host;
  app.add_option("--host", host,
                 "this machine's host in the station file (default: by address or name, where it has hosts)");
  std::string identity = meridian::security::kOperator;
  app.add_option("--identity", identity,
                 "who this is where the station runs DDS Security: operator (commands, reads everything) or "
                 "observer (reads telemetry and state)")
      ->check(CLI::IsMember(
          {std::string(meridian::security::kOperator), std::string(meridian::security::kObserver)}));

  auto* st = app.add_subcommand("status", "every process's ServiceState and the servo mode");
  double status_wait = 1.5;
  bool status_json = false;
  st->add_option("--wait", status_wait, "seconds to listen")->check(CLI::Range(0.1, 3600.0));
  st->add_flag("--json", status_json, "one JSON object");

  auto* echo = app.add_subcommand("echo", "print samples of a topic, one line each");
  std::string echo_topic_name;
  int count = 0;
  bool as_json = false;
  double echo_timeout = 0.0;
  echo->add_option("topic", echo_topic_name, "topic, e.g. meridian/servo/status")->required();
  echo->add_option("--count", count, "stop after N samples (exit 3 if fewer arrive before --timeout)")
      ->check(CLI::Range(0, 100000000));
  echo->add_option("--timeout", echo_timeout,
                   "give up after this many seconds (0: never; at least 0.5 s after a writer matched)")
      ->check(CLI::Range(0.0, 7 * 86400.0));
  echo->add_flag("--json", as_json, "JSON lines");

  auto* md = app.add_subcommand("mode", "command a servo mode and wait for its ack");
  std::string mode_name;
  std::vector<double> values;
  double mode_wait = 5.0;
  md->add_option("mode", mode_name, "STANDBY, MANUAL_RATE, MANUAL_POSITION, STOW, TEST")->required();
  bool brake_test = false;
  md->add_option("values", values,
                 "per axis: degrees (MANUAL_POSITION, TEST step), deg/s (MANUAL_RATE) or mA (--brake-test)");
  md->add_flag("--brake-test", brake_test,
               "TEST from STANDBY: the brake hold test, the drive (mA per axis) against the set brakes");
  md->add_option("--wait", mode_wait, "seconds to wait for the ack")->check(CLI::Range(0.1, 3600.0));
  auto* rs = app.add_subcommand("reset", "leave FAULT for a braked STANDBY (refused while the cause lasts)");

  auto* bu = app.add_subcommand("burst",
                                "raw samples of one hardware channel, with the 1972 section 2.1/2.2 figures");
  std::string burst_channel;
  double burst_rate = 12000;
  unsigned burst_count = 300;
  bool burst_json = false;
  bu->add_option("channel", burst_channel, "ac_mains, dc_28v, dc_p15v, dc_n15v, tach1, tach2")->required();
  bu->add_option("--rate", burst_rate, "samples per second (<= 12000)")->check(CLI::Range(1.0, 12000.0));
  bu->add_option("--count", burst_count, "samples (<= 4096)")->check(CLI::Range(1u, 4096u));
  bu->add_flag("--json", burst_json, "one JSON object with the samples");

  auto* de = app.add_subcommand(
      "design",
      "the 1956 NRL report as a tool: a star's El-Az trajectory extremes and the azimuth bandwidth");
  double lat = 39, dec = 29, error = 0.25, omega = meridian::astro::kSiderealRateRadS, motor = 0;
  bool design_json = false;
  de->add_option("--lat", lat, "latitude, degrees")->required();
  de->add_option("--dec", dec, "declination, degrees")->required();
  de->add_option("--error-deg", error, "allowed tracking error, degrees")->required();
  de->add_option("--omega-rad-s", omega,
                 "apparent rate of the stars (default sidereal; the 1956 report uses 7.272e-5)");
  de->add_option("--motor-max-rate-deg-s", motor,
                 "motor top speed for the near-zero-rate regions (default: this star's max)");
  de->add_flag("--json", design_json, "one JSON object");

  auto* pr = app.add_subcommand("predict", "a target's look angles from a site: CSV, or its passes");
  PredictArgs pa;
  pr->add_option("--site", pa.site, "LAT_DEG,LON_DEG,HEIGHT_M (default: the station file's site)");
  auto* tle_opt = pr->add_option("--tle", pa.tle, "TLE file (two- or three-line)");
  auto* omm_opt = pr->add_option("--omm", pa.omm, "OMM file (CSV or XML)");
  auto* env_opt = pr->add_option("--env", pa.env, "ENV predict vectors (1972 report section 3.3)");
  auto* xy_opt = pr->add_option("--xy", pa.xy, "X/Y acquisition message (1972 report section 3.3)");
  pr->add_option("--star", pa.star, "RA_DEG,DEC_DEG (ICRS)");
  pr->add_flag("--sun", pa.sun);
  pr->add_flag("--moon", pa.moon);
  pr->add_option("--norad", pa.norad, "catalogue number to pick from the file (default: the first)")
      ->check(CLI::Range(0, 999999999));
  pr->add_option("--from", pa.from, "start, ISO 8601 UTC")->required();
  pr->add_option("--to", pa.to, "end, ISO 8601 UTC")->required();
  pr->add_option("--step", pa.step, "seconds between rows");
  pr->add_flag("--passes", pa.passes,
               "aos_utc,tca_utc,los_utc,max_el_deg instead of rows (for stars: rise, transit, set)");
  pr->add_option("--mask-deg", pa.mask_deg,
                 "elevation mask for --passes (default: the station's, 0 with --site)");
  tle_opt->excludes(omm_opt)->excludes(env_opt)->excludes(xy_opt);
  omm_opt->excludes(env_opt)->excludes(xy_opt);
  env_opt->excludes(xy_opt);

  auto* tg = app.add_subcommand("target", "ask the predict service for a target's table (waits for the ack)");
  PredictArgs ta;
  tg->add_option("--tle", ta.tle, "TLE file");
  tg->add_option("--omm", ta.omm, "OMM file");
  tg->add_option("--env", ta.env, "ENV predict vectors");
  tg->add_option("--xy", ta.xy, "X/Y acquisition message");
  tg->add_option("--star", ta.star, "RA_DEG,DEC_DEG (ICRS)");
  tg->add_flag("--sun", ta.sun);
  tg->add_flag("--moon", ta.moon);
  tg->add_option("--fixed-azel", ta.fixed_azel, "AZ_DEG,EL_DEG: a fixed position");
  tg->add_option("--fixed-xy", ta.fixed_xy, "X_DEG,Y_DEG: a fixed position");
  tg->add_option("--norad", ta.norad, "element set to pick")->check(CLI::Range(0, 999999999));
  tg->add_option("--from", ta.from, "start, ISO 8601 UTC")->required();
  tg->add_option("--to", ta.to, "end, ISO 8601 UTC (default: the next pass after --from, AOS to LOS)");

  auto* aq =
      app.add_subcommand("acquire", "spiral scan until the AGC crosses the threshold, then a tracking mode");
  std::string aq_mode = "autotrack";
  std::vector<double> aq_values;
  aq->add_option("then", aq_mode, "autotrack or augment")->check(CLI::IsMember({"autotrack", "augment"}));
  aq->add_option("scan", aq_values, "V_DEG_S R_DEG (default: the station's)")->expected(0, 2);

  auto* pt = app.add_subcommand("pointing", "a request to the pointing service (waits for the ack)");
  std::string pt_action, pt_target;
  std::vector<double> pt_values;
  pt->add_option("action", pt_action, "follow, release, time-bias, position-bias, scan-start, scan-stop")
      ->required();
  pt->add_option("values", pt_values,
                 "time-bias: s; position-bias: deg deg; scan-start: deg/s deg (optional)");
  pt->add_option("--target", pt_target, "follow: the predict table to follow (default: any)");

  auto* es = app.add_subcommand(
      "estimate",
      "the predict-error estimate (time bias, RF-axis misalignment); optionally apply its time bias");
  bool es_json = false, es_apply = false;
  double es_wait = 3.0;
  es->add_flag("--json", es_json, "one JSON object");
  es->add_option("--wait", es_wait, "seconds to wait for it")->check(CLI::Range(0.1, 3600.0));
  es->add_flag("--apply-time-bias", es_apply, "send the estimated time bias to the pointing service");

  auto* al =
      app.add_subcommand("alarms", "the monitor's alarms: raised or latched ones, all, or the history");
  bool al_json = false, al_all = false, al_history = false;
  std::string al_db;
  std::size_t al_limit = 200;
  double al_wait = 1.5;
  al->add_flag("--json", al_json, "one JSON array");
  al->add_flag("--all", al_all, "every record, also those back to NORMAL");
  al->add_flag("--history", al_history, "what happened to each alarm, from the monitor's database");
  al->add_option("--database", al_db, "the alarm database (default: the station file's monitor.database)");
  al->add_option("--limit", al_limit, "history rows, newest")->check(CLI::Range(1, 1000000));
  al->add_option("--wait", al_wait, "seconds to listen for records")->check(CLI::Range(0.1, 60.0));
  meridian::tools::MonitorAsk ask;
  auto* ak = app.add_subcommand("ack", "acknowledge an alarm (it leaves when acknowledged and clear)");
  ak->add_option("code", ask.code, "alarm code")->required();
  ak->add_option("--user", ask.user, "who acknowledges")->required();
  auto* mu = app.add_subcommand("mute", "mute (shelve) an alarm for a while: still evaluated and recorded");
  mu->add_option("code", ask.code, "alarm code")->required();
  mu->add_option("--for", ask.duration_s, "seconds")->required()->check(CLI::Range(1.0, 604800.0));
  mu->add_option("--user", ask.user, "who mutes")->required();
  mu->add_option("--why", ask.why, "why")->required();
  auto* um = app.add_subcommand("unmute", "end a mute before its time");
  um->add_option("code", ask.code, "alarm code")->required();
  um->add_option("--user", ask.user, "who unmutes")->required();
  auto* in = app.add_subcommand("initialize",
                                "run the monitor's initialization: READY or NOT_READY with the reason");
  in->add_option("--user", ask.user, "who asks");
  auto* rd = app.add_subcommand("readiness",
                                "the readiness verification: the monitor drives the antenna and reports");
  rd->add_option("--user", ask.user, "who asks");
  rd->add_flag("--force", ask.force, "take the antenna even while a pass is tracked");
  rd->add_flag("--json", ask.json, "the report as JSON");
  rd->add_option("--wait", ask.wait_s, "seconds to wait for the report")->check(CLI::Range(1.0, 3600.0));

  auto* fa = app.add_subcommand("fault", "inject a fault into the simulated plant (factor 1 undoes it)");
  int fault_axis = 0;
  std::string fault_parameter;
  double fault_factor = 1.0, fault_value = 0.0;
  fa->add_option("--axis", fault_axis,
                 "1 or 2; 0 for the plant (mains_v_rms, mains_hz, dc_ripple, oil_cooling)")
      ->required()
      ->check(CLI::Range(0, 2));
  fa->add_option("--parameter", fault_parameter,
                 "a plant.axis field of the station file, or encoder_stuck_bit")
      ->required();
  auto* ff = fa->add_option("--factor", fault_factor, "times the station file's nominal value");
  auto* fv = fa->add_option("--value", fault_value, "the value itself");
  ff->excludes(fv);

  auto* dp = app.add_subcommand("deploy", "files to deploy the station's processes with");
  auto* dps =
      dp->add_subcommand("systemd", "systemd units of one host: a service per placed process, a target");
  dp->require_subcommand(1);
  std::string dp_host, dp_out, dp_bin, dp_workdir = "/var/lib/meridian", dp_user;
  dps->add_option("--host", dp_host, "the station file's host")->required();
  dps->add_option("--out", dp_out, "folder to write the units into")->required();
  dps->add_option("--bin-dir", dp_bin, "where the binaries are installed (default: beside meridianctl)");
  dps->add_option("--workdir", dp_workdir,
                  "the services' working directory (relative paths: the monitor's database)");
  dps->add_option("--user", dp_user, "User= of the services (default: root)");

  auto* dpp = dp->add_subcommand(
      "profile", "the participant profile generated for one host (discovery role and servers, interfaces)");
  std::string dpp_host;
  bool dpp_server = false;
  dpp->add_option("--host", dpp_host, "the station file's host")->required();
  dpp->add_flag("--server", dpp_server, "the profile of that host's discovery server");

  auto* se = app.add_subcommand("security", "DDS Security: the station's CAs, identities and permissions");
  se->require_subcommand(1);
  meridian::tools::SecurityAsk sa;
  auto* sei = se->add_subcommand(
      "init",
      "make the CAs, an identity per process plus operator and observer, the governance and permissions");
  sei->add_option("--out", sa.out, "the directory (default: the station file's security.dir)");
  sei->add_option("--domains", sa.domains, "N, MIN-MAX or any (default: the station file's domain)");
  sei->add_option("--days", sa.days, "identities' validity in days")->check(CLI::Range(1, 3650));
  auto* ser = se->add_subcommand("rotate", "renew identities under the same CAs (no pass needs to stop)");
  ser->add_option("--dir", sa.out, "the directory (default: the station file's security.dir)");
  ser->add_option("--days", sa.days, "validity in days")->check(CLI::Range(1, 3650));
  ser->add_option("--only", sa.identities, "renew only these identities (repeatable)");
  auto* sev = se->add_subcommand(
      "revoke", "put identities' current certificates on the identity CA's revocation list (lost, leaked)");
  sev->add_option("--dir", sa.out, "the directory (default: the station file's security.dir)");
  sev->add_option("identity", sa.identities, "the identities to revoke")->required();
  auto* ses = se->add_subcommand("status", "each identity: checked as a process will, expiry, its grant");
  ses->add_option("--dir", sa.out, "the directory (default: the station file's security.dir)");
  ses->add_flag("--json", sa.json, "one JSON object");

  auto* tp = app.add_subcommand("topics",
                                "the live graph from DDS discovery: each topic's writers and readers, "
                                "by process and host, with QoS mismatches flagged");
  meridian::tools::LiveArgs live;
  tp->add_option("--wait", live.wait_s, "seconds to listen to discovery (default 3)")
      ->check(CLI::Range(0.1, 600.0));
  tp->add_flag("--json", live.json, "one JSON object");
  auto* hz =
      app.add_subcommand("hz", "a topic's rate, interval jitter and missed samples, a line per window");
  std::string hz_topic;
  double hz_window = 1.0;
  int hz_count = 0;
  hz->add_option("topic", hz_topic, "the topic")->required();
  hz->add_option("--window", hz_window, "seconds per line (default 1)")->check(CLI::Range(0.1, 3600.0));
  hz->add_option("--count", hz_count, "lines, then stop (default: until Ctrl-C)")
      ->check(CLI::NonNegativeNumber);
  hz->add_flag("--json", live.json, "a JSON object per line");
  auto* inf = app.add_subcommand(
      "info", "a topic: its type with the fields' units, and the QoS of each live endpoint");
  std::string inf_topic;
  inf->add_option("topic", inf_topic, "the topic")->required();
  inf->add_option("--wait", live.wait_s, "seconds to listen to discovery (default 3)")
      ->check(CLI::Range(0.1, 600.0));
  inf->add_flag("--json", live.json, "one JSON object");

  auto* ex = app.add_subcommand("export", "a recording (MCAP) as one CSV file per topic (RFC 4180)");
  std::string ex_file, ex_dir;
  std::vector<std::string> ex_topics;
  ex->add_option("file", ex_file, "the MCAP file")->required();
  ex->add_option("--csv", ex_dir, "the directory the CSV files go to")->required();
  ex->add_option("--topics", ex_topics, "only these topics (repeatable; default: all)")->delimiter(',');

  auto* rpc =
      app.add_subcommand("replay", "publish a recording again: on its recorded clock, or in real time");
  std::string rpl_file;
  meridian::tools::ReplayOptions rpl;
  rpc->add_option("file", rpl_file, "the MCAP file")->required();
  rpc->add_option("--topics", rpl.topics, "only these topics (repeatable or comma-separated; default: all)")
      ->delimiter(',');
  rpc->add_option("--rate", rpl.rate, "real time: speed factor (default 1; 0: as fast as possible)")
      ->check(CLI::Range(0.0, 1000.0));
  rpc->add_flag("--lockstep", rpl.lockstep,
                "on the recorded clock: each meridian/clock tick once the previous one is answered");
  rpc->add_option("--answer", rpl.answer_topic,
                  "lockstep: the topic that answers a tick (default meridian/hw/drive)");
  rpc->add_option("--match-wait", rpl.match_wait_s,
                  "seconds every writer waits for a reader first (default 10)")
      ->check(CLI::Range(0.0, 600.0));

  auto* rp = app.add_subcommand("report",
                                "the post-pass report (HTML with plots) of a recording or a scenario folder");
  std::string rp_in, rp_out;
  rp->add_option("input", rp_in, "an MCAP file, or a scenario's output folder")->required();
  rp->add_option("--out", rp_out, "the report's folder (index.html and its plots)")->required();

  auto* ca = app.add_subcommand("catalogue", "the topic catalogue: JSON, or docs/topics.md with --markdown");
  bool ca_md = false;
  ca->add_flag("--markdown", ca_md, "docs/topics.md");

  app.get_option("--domain")->check(CLI::Range(0, static_cast<int>(meridian::dds::kMaxDomain)));
  if (const int rc = meridian::node::parse_command_line(app, argc, argv); rc >= 0) return rc;
  meridian::node::install_stop();
  if (*de) return design(lat, dec, error, omega, motor, design_json);
  sa.station_path = station_path;
  if (*sei) return meridian::tools::security_init(sa);
  if (*ser) return meridian::tools::security_rotate(sa);
  if (*sev) return meridian::tools::security_revoke(sa);
  if (*ses) return meridian::tools::security_status(sa);
  if (*tp || *hz || *inf) {
    try {
      const auto station = meridian::config::load_station(station_path);
      const auto d = domain >= 0 ? static_cast<std::uint32_t>(domain) : station.station.dds().domain();
      live.host = host;
      live.identity = identity;
      if (*tp) return meridian::tools::live_topics(station, d, live);
      if (*inf) return meridian::tools::live_info(station, d, inf_topic, live);
      return meridian::tools::live_hz(station, d, hz_topic, hz_window, hz_count, live);
    } catch (const std::exception& e) {
      std::cerr << "meridianctl: " << e.what() << "\n";
      return 1;
    }
  }
  if (*rpc) {
    try {
      const auto station = meridian::config::load_station(station_path);
      const auto d = domain >= 0 ? static_cast<std::uint32_t>(domain) : station.station.dds().domain();
      const auto p =
          meridian::node::open_participant(station, d, "meridianctl", host, false, nullptr, identity);
      const auto r = meridian::tools::replay(*p, rpl_file, rpl);
      for (const auto& [t, n] : r.per_topic) std::cout << t << ": " << n << "\n";
      std::cout << r.messages << " messages replayed";
      if (rpl.lockstep)
        std::cout << ", " << r.ticks << " ticks, " << r.unanswered << " unanswered, " << r.unacked
                  << " commands unacknowledged";
      for (std::size_t i = 0; i < r.unanswered_ticks.size(); ++i)
        std::cout << (i ? " " : " (tick ") << r.unanswered_ticks[i]
                  << (i + 1 == r.unanswered_ticks.size() ? ")" : "");
      std::cout << "\n";
      for (const auto& t : r.unmatched) std::cout << "no reader took " << t << "\n";
      if (!r.stopped.empty()) std::cout << "the recording stops early: " << r.stopped << "\n";
      return r.unanswered > 0 ? 3 : 0;
    } catch (const std::exception& e) {
      std::cerr << "meridianctl replay: " << e.what() << "\n";
      return 1;
    }
  }
  if (*ex) {
    try {
      const auto r = meridian::tools::export_csv(ex_file, ex_dir, ex_topics);
      for (const auto& t : r.topics)
        std::cout << t.file.string() << ": " << t.rows << " rows (" << t.topic << ")\n";
      std::cout << r.messages << " messages exported";
      if (!r.stopped.empty()) std::cout << "; the recording stops early: " << r.stopped;
      std::cout << "\n";
      return 0;
    } catch (const std::exception& e) {
      std::cerr << "meridianctl export: " << e.what() << "\n";
      return 1;
    }
  }
  if (*rp) {
    try {
      const auto r = meridian::tools::write_pass_report(rp_in, rp_out);
      std::cout << r.html.string() << " (" << r.plots.size() << " plots, " << r.messages << " messages)\n";
      return 0;
    } catch (const std::exception& e) {
      std::cerr << "meridianctl report: " << e.what() << "\n";
      return 1;
    }
  }
  if (*ca) {
    try {
      const auto file = meridian::config::load_station(station_path);
      return catalogue(ca_md, file.profiles_path);
    } catch (const std::exception& e) {
      std::cerr << "meridianctl catalogue: " << e.what() << "\n";
      return 1;
    }
  }
  if (*dps) {
    try {
      const auto file = meridian::config::load_station(station_path);
      meridian::launcher::UnitPaths paths;
      std::error_code ec;
      const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
      paths.bin_dir = !dp_bin.empty() ? dp_bin : (ec ? std::string(".") : self.parent_path().string());
      paths.station = std::filesystem::absolute(station_path).string();
      paths.working_dir = dp_workdir;
      paths.user = dp_user;
      paths.domain = domain >= 0 ? static_cast<unsigned>(domain) : file.station.dds().domain();
      const auto units = meridian::launcher::systemd_units(file.station, dp_host, paths);
      std::filesystem::create_directories(dp_out);
      for (const auto& [name, text] : units) {
        std::ofstream(std::filesystem::path(dp_out) / name) << text;
        std::cout << (std::filesystem::path(dp_out) / name).string() << "\n";
      }
      return 0;
    } catch (const std::exception& e) {
      std::cerr << "meridianctl deploy systemd: " << e.what() << "\n";
      return 1;
    }
  }
  if (*dpp) {
    try {
      const auto file = meridian::config::load_station(station_path);
      const auto d = domain >= 0 ? static_cast<unsigned>(domain) : file.station.dds().domain();
      std::optional<int> index;
      if (dpp_server) {
        index = meridian::config::discovery_server_on(file.station, dpp_host);
        if (!index) throw std::runtime_error("host '" + dpp_host + "' runs no discovery server");
      }
      std::cout << meridian::config::host_participant_profile(file.station, dpp_host, d, index).xml;
      return 0;
    } catch (const std::exception& e) {
      std::cerr << "meridianctl deploy profile: " << e.what() << "\n";
      return 1;
    }
  }
  if (*pr) {
    try {
      return predict(pa, station_path);
    } catch (const std::exception& e) {
      std::cerr << "meridianctl predict: " << e.what() << "\n";
      return 1;
    }
  }
  try {
    // Named, the antenna's view of the station file (its limits, its monitor's database); a station of
    // several antennas names one for everything but what lists them all (status, the live alarms, echo),
    // and what it sends then stays in that antenna's partition: only its processes hear it.
    const auto station = meridian::config::load_station(station_path, antenna);
    if (antenna.empty() && station.station.antenna_size() > 0 && !(*st || *echo || (*al && !al_history)))
      throw std::runtime_error(station_path + ": this station has the antennas " +
                               meridian::config::quoted_antenna_names(station.station) +
                               ": --antenna NAME says which one this is for");
    const bool of_one = !antenna.empty() && !station.antenna.empty();  // named in a station of several
    if (antenna.empty() && station.station.antenna_size() == 0) antenna = station.station.name();
    const auto d = domain >= 0 ? static_cast<std::uint32_t>(domain) : station.station.dds().domain();
    const auto participant_ptr = meridian::node::open_participant(
        station, d, "meridianctl", host, false, nullptr, identity, nullptr, of_one ? antenna : "");
    auto& participant = *participant_ptr;
    if (*st) return status(participant, antenna, status_wait, status_json);
    if (*al) {
      if (al_history)
        return meridian::tools::alarm_history(al_db.empty() ? station.station.monitor().database() : al_db,
                                              antenna, al_json, al_limit);
      return meridian::tools::alarms(participant, antenna, al_json, al_all, al_wait);
    }
    if (*fa) {
      if (!*ff && !*fv) {
        std::cerr << "meridianctl fault: give --factor or --value\n";
        return 2;
      }
      msg::SimCommand c;
      c.antenna(antenna);
      c.tai_ns(meridian::time::RealClock().now());
      c.seq(command_seq());
      c.action(msg::SIM_FAULT);
      c.axis(fault_axis);
      c.parameter(fault_parameter);
      c.by_value(static_cast<bool>(*fv));
      c.factor(fault_factor);
      c.value(fault_value);
      return send_and_wait<topic::SimCommand, topic::SimAck>(participant, c, "fault");
    }
    if (*ak || *mu || *um || *in || *rd) {
      ask.kind = *ak ? "ack" : *mu ? "mute" : *um ? "unmute" : *rd ? "readiness" : "initialize";
      if (*rd && ask.wait_s == 10) ask.wait_s = 120;
      return meridian::tools::monitor_request(participant, antenna, ask);
    }
    if (*echo) {
      int rc = 2;
      const bool known = meridian::dds::visit_topic(echo_topic_name, [&](auto tag) {
        rc = echo_topic<decltype(tag)>(participant, count, as_json, echo_timeout);
      });
      if (!known) {
        std::cerr << "meridianctl: unknown topic '" << echo_topic_name << "'; known:";
        for (const auto& t : meridian::dds::topics()) std::cerr << " " << t.name;
        std::cerr << "\n";
      }
      return rc;
    }
    if (*md) return mode(participant, antenna, mode_name, values, brake_test, mode_wait);
    if (*rs) return reset(participant, antenna, mode_wait);
    if (*bu) return burst(participant, antenna, burst_channel, burst_rate, burst_count, burst_json, 5.0);
    if (*tg) return target(participant, antenna, ta);
    if (*pt) return pointing(participant, antenna, pt_action, pt_values, pt_target);
    if (*es) return estimate(participant, antenna, es_wait, es_json, es_apply);
    if (*aq) {
      msg::AcquireRequest r;
      r.antenna(antenna);
      r.tai_ns(meridian::time::RealClock().now());
      r.seq(command_seq());
      r.action(msg::ACQUIRE_START);
      r.then_mode(aq_mode == "augment" ? msg::MODE_AUGMENT : msg::MODE_AUTOTRACK);
      if (aq_values.size() == 2) {
        r.scan_velocity_rad_s(aq_values[0] * meridian::config::kDegToRad);
        r.scan_radius_rad(aq_values[1] * meridian::config::kDegToRad);
      }
      // Accepted at once; DONE when acquired (the scan may take a minute).
      return send_and_wait<topic::AutotrackRequest, topic::AutotrackAck>(participant, r, "acquire");
    }
  } catch (const std::exception& e) {
    std::cerr << "meridianctl: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
