// meridianctl: the operator's command line, and the first external subscriber. It uses only the IDL
// types and the QoS profiles, as a user's own tool would.
#include <CLI/CLI.hpp>

#include <chrono>
#include <cmath>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <sstream>
#include <thread>

#include "astro/sky.hpp"
#include "astro/star_trajectory.hpp"
#include "astro/topocentric.hpp"
#include "config/station.hpp"
#include "dds/service.hpp"
#include "diag/burst_analysis.hpp"
#include "servo_core.hpp"
#include "topic_json.hpp"

namespace {

using namespace std::chrono_literals;
namespace msg = meridian::msg;
namespace topic = meridian::dds::topic;
using meridian::dds::QosClass;
using meridian::tools::json;
using meridian::tools::to_json;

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

template <class PubSub>
int echo_topic(meridian::dds::Participant& p, const std::string& name, QosClass qos, int count, bool as_json,
               double timeout_s) {
  auto reader = p.reader<PubSub>(name, qos);
  typename PubSub::type sample;
  int seen = 0;
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (!meridian::dds::stop_requested() && (count <= 0 || seen < count)) {
    if (timeout_s > 0 && std::chrono::steady_clock::now() > end) break;
    if (!reader.wait(100ms)) continue;
    while (reader.take(sample) && (count <= 0 || seen < count)) {
      const json j = to_json(sample);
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

using EchoFn = std::function<int(meridian::dds::Participant&, int, bool, double)>;
std::map<std::string, EchoFn> catalogue() {
  std::map<std::string, EchoFn> m;
  auto add = [&m]<class T>(const char* name, QosClass q, T*) {
    m[name] = [name, q](meridian::dds::Participant& p, int n, bool j, double t) {
      return echo_topic<T>(p, name, q, n, j, t);
    };
  };
  add(topic::kClock, QosClass::kControl, static_cast<msg::ClockTickPubSubType*>(nullptr));
  add(topic::kEncoder, QosClass::kControl, static_cast<msg::EncoderPubSubType*>(nullptr));
  add(topic::kReceiver, QosClass::kControl, static_cast<msg::ReceiverPubSubType*>(nullptr));
  add(topic::kHealth, QosClass::kTelemetry, static_cast<msg::HealthPubSubType*>(nullptr));
  add(topic::kDrive, QosClass::kControl, static_cast<msg::DriveCommandPubSubType*>(nullptr));
  add(topic::kServoStatus, QosClass::kTelemetry, static_cast<msg::ServoStatusPubSubType*>(nullptr));
  add(topic::kServoMode, QosClass::kCommand, static_cast<msg::ModeCommandPubSubType*>(nullptr));
  add(topic::kServoAck, QosClass::kCommand, static_cast<msg::CommandAckPubSubType*>(nullptr));
  add(topic::kServiceState, QosClass::kState, static_cast<msg::ServiceStatePubSubType*>(nullptr));
  add(topic::kSimCommand, QosClass::kCommand, static_cast<msg::SimCommandPubSubType*>(nullptr));
  add(topic::kSimAck, QosClass::kCommand, static_cast<msg::CommandAckPubSubType*>(nullptr));
  add(topic::kSimTruth, QosClass::kControl, static_cast<msg::SimTruthPubSubType*>(nullptr));
  add(topic::kBurstRequest, QosClass::kCommand, static_cast<msg::BurstRequestPubSubType*>(nullptr));
  add(topic::kBurst, QosClass::kCommand, static_cast<msg::RawBurstPubSubType*>(nullptr));
  add(topic::kPredictRequest, QosClass::kCommand, static_cast<msg::TargetRequestPubSubType*>(nullptr));
  add(topic::kPredictAck, QosClass::kCommand, static_cast<msg::CommandAckPubSubType*>(nullptr));
  add(topic::kPredictTable, QosClass::kState, static_cast<msg::PredictTablePubSubType*>(nullptr));
  add(topic::kPointingCommand, QosClass::kControl, static_cast<msg::AxisCommandPubSubType*>(nullptr));
  add(topic::kPointingRequest, QosClass::kCommand, static_cast<msg::PointingRequestPubSubType*>(nullptr));
  add(topic::kPointingAck, QosClass::kCommand, static_cast<msg::CommandAckPubSubType*>(nullptr));
  add(topic::kPointingState, QosClass::kState, static_cast<msg::PointingStatePubSubType*>(nullptr));
  add(topic::kAlarm, QosClass::kState, static_cast<msg::AlarmPubSubType*>(nullptr));
  add(topic::kTrackError, QosClass::kControl, static_cast<msg::TrackErrorPubSubType*>(nullptr));
  add(topic::kCorrection, QosClass::kControl, static_cast<msg::CorrectionPubSubType*>(nullptr));
  add(topic::kAutotrackRequest, QosClass::kCommand, static_cast<msg::AcquireRequestPubSubType*>(nullptr));
  add(topic::kAutotrackAck, QosClass::kCommand, static_cast<msg::CommandAckPubSubType*>(nullptr));
  add(topic::kAutotrackState, QosClass::kState, static_cast<msg::AutotrackStatePubSubType*>(nullptr));
  return m;
}

int status(meridian::dds::Participant& p, const std::string& antenna, double wait_s, bool as_json) {
  auto states = p.reader<msg::ServiceStatePubSubType>(topic::kServiceState, QosClass::kState);
  auto servo = p.reader<msg::ServoStatusPubSubType>(topic::kServoStatus, QosClass::kTelemetry);
  std::map<std::string, msg::ServiceState> seen;
  msg::ServoStatus st;
  bool have_servo = false;
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(wait_s);
  while (std::chrono::steady_clock::now() < end && !meridian::dds::stop_requested()) {
    msg::ServiceState s;
    while (states.take(s)) {
      if (antenna.empty() || s.antenna() == antenna) seen[s.antenna() + "/" + s.service()] = s;
    }
    msg::ServoStatus x;
    while (servo.take(x)) {
      if (antenna.empty() || x.antenna() == antenna) {
        st = x;
        have_servo = true;
      }
    }
    std::this_thread::sleep_for(50ms);
  }
  if (as_json) {
    json out = {{"services", json::array()}};
    for (const auto& [k, s] : seen) out["services"].push_back(to_json(s));
    if (have_servo) out["servo"] = to_json(st);
    std::cout << out.dump() << "\n";
  } else {
    std::printf("%-10s %-20s %-9s %-8s %s\n", "antenna", "service", "state", "pid", "reason");
    for (const auto& [k, s] : seen) {
      std::printf("%-10s %-20s %-9s %-8d %s\n", s.antenna().c_str(), s.service().c_str(),
                  meridian::tools::state_text(s.state()), s.pid(), s.reason().c_str());
    }
    if (have_servo) {
      std::printf(
          "servo mode %s (%s); axis1 %.4f deg err %.4f mrad; axis2 %.4f deg err %.4f mrad; overruns %llu\n",
          meridian::tools::mode_text(st.mode()), st.reason().c_str(),
          st.axis()[0].angle_rad() * 57.29577951308232, st.axis()[0].error_rad() * 1e3,
          st.axis()[1].angle_rad() * 57.29577951308232, st.axis()[1].error_rad() * 1e3,
          static_cast<unsigned long long>(st.overruns()));
    } else {
      std::printf("servo: no status seen in %.1f s\n", wait_s);
    }
  }
  return seen.empty() ? 3 : 0;
}

int mode(meridian::dds::Participant& p, const std::string& antenna, const std::string& mode_text,
         std::vector<double> values, double wait_s) {
  meridian::servo::ServoMode m;
  if (!meridian::servo::parse_mode(mode_text.c_str(), m)) {
    std::cerr << "meridianctl: unknown mode '" << mode_text << "'\n";
    return 2;
  }
  auto writer = p.writer<msg::ModeCommandPubSubType>(topic::kServoMode, QosClass::kCommand);
  auto acks = p.reader<msg::CommandAckPubSubType>(topic::kServoAck, QosClass::kCommand);
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(wait_s);
  while (writer.matched() == 0 && std::chrono::steady_clock::now() < end) std::this_thread::sleep_for(20ms);
  if (writer.matched() == 0) {
    std::cerr << "meridianctl: no servo is listening on " << topic::kServoMode << " (domain " << p.domain()
              << ")\n";
    return 3;
  }
  std::this_thread::sleep_for(100ms);  // let the ack reader match too
  msg::ModeCommand c;
  c.antenna(antenna);
  c.tai_ns(meridian::time::RealClock().now());
  c.seq(static_cast<std::uint64_t>(std::chrono::system_clock::now().time_since_epoch().count()));
  c.mode(static_cast<msg::ServoMode>(static_cast<int>(m)));
  values.resize(2, 0.0);
  c.value()[0] = values[0] * meridian::config::kDegToRad;
  c.value()[1] = values[1] * meridian::config::kDegToRad;
  c.source("meridianctl");
  writer.write(c);
  while (std::chrono::steady_clock::now() < end) {
    msg::CommandAck a;
    if (!acks.wait(100ms)) continue;
    while (acks.take(a)) {
      if (a.command_seq() != c.seq() || a.antenna() != antenna) continue;
      std::cout << meridian::tools::ack_text(a.status()) << ": " << a.reason() << "\n";
      if (a.status() == msg::ACK_REJECTED) return 4;
      if (a.status() == msg::ACK_DONE) return 0;
    }
  }
  std::cerr << "meridianctl: no ack within " << wait_s << " s\n";
  return 3;
}

int burst(meridian::dds::Participant& p, const std::string& antenna, const std::string& channel,
          double rate_hz, unsigned count, bool as_json, double wait_s) {
  auto writer = p.writer<msg::BurstRequestPubSubType>(topic::kBurstRequest, QosClass::kCommand);
  auto answers = p.reader<msg::RawBurstPubSubType>(topic::kBurst, QosClass::kCommand);
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(wait_s);
  while (writer.matched() == 0 && std::chrono::steady_clock::now() < end) std::this_thread::sleep_for(20ms);
  if (writer.matched() == 0) {
    std::cerr << "meridianctl: no gateway is listening on " << topic::kBurstRequest << " (domain "
              << p.domain() << ")\n";
    return 3;
  }
  std::this_thread::sleep_for(100ms);
  msg::BurstRequest r;
  r.antenna(antenna);
  r.tai_ns(meridian::time::RealClock().now());
  r.seq(static_cast<std::uint64_t>(std::chrono::system_clock::now().time_since_epoch().count()));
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
      json out = to_json(b);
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
  if (!(std::abs(lat_deg) <= 90) || !(std::abs(dec_deg) <= 90) || !(error_deg > 0)) {
    std::cerr << "meridianctl design: needs |lat| <= 90, |dec| <= 90 and error > 0 degrees\n";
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
  std::string site, tle, omm, env, star, from, to, fixed_azel, fixed_xy;
  long norad = 0;
  double step = 1.0;
  double mask_deg = NAN;  // elevation mask for --passes (default: the station's, or 0 with --site)
  bool passes = false, sun = false, moon = false;
};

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

void print_passes(const std::vector<meridian::astro::Pass>& passes) {
  std::printf("aos_utc,tca_utc,los_utc,max_el_deg\n");
  for (const auto& p : passes) {
    std::printf("%s,%s,%s,%.6f\n", meridian::time::iso_utc(p.aos).c_str(),
                meridian::time::iso_utc(p.tca).c_str(), meridian::time::iso_utc(p.los).c_str(),
                p.max_el_rad * meridian::config::kRadToDeg);
  }
}

int predict(const PredictArgs& a, const std::string& station_path) {
  namespace ma = meridian::astro;
  ma::GeodeticSite site;
  ma::Weather weather;  // with --site: no refraction
  double mask_deg = std::isfinite(a.mask_deg) ? a.mask_deg : 0.0;
  if (!a.site.empty()) {
    double lat = 0, lon = 0, h = 0;
    char extra = 0;
    if (std::sscanf(a.site.c_str(), "%lf,%lf,%lf%c", &lat, &lon, &h, &extra) != 3 || std::abs(lat) > 90 ||
        std::abs(lon) > 360 || !std::isfinite(h)) {
      std::cerr << "meridianctl predict: --site wants LAT_DEG,LON_DEG,HEIGHT_M, got '" << a.site << "'\n";
      return 2;
    }
    site = {lat * meridian::config::kDegToRad, lon * meridian::config::kDegToRad, h};
  } else {
    const auto st = meridian::config::load_station(station_path);
    if (!std::isfinite(a.mask_deg)) mask_deg = st.station.site().elevation_mask_deg();
    const auto& w = st.station.weather();
    weather = {w.pressure_hpa(), w.temperature_c(), w.relative_humidity(), w.wavelength_um()};
    site = {st.station.site().latitude_deg() * meridian::config::kDegToRad,
            st.station.site().longitude_deg() * meridian::config::kDegToRad, st.station.site().height_m()};
  }
  const auto from = meridian::time::parse_iso_utc(a.from), to = meridian::time::parse_iso_utc(a.to);
  if (to < from) throw std::invalid_argument("--to must not be before --from");
  if (!(a.step > 0) || a.step > 86400)
    throw std::invalid_argument("--step must be within (0, 86400] seconds");
  const auto step = meridian::time::nanoseconds(a.step);
  if ((to - from) / step > 10'000'000) throw std::invalid_argument("more than 10 million rows: widen --step");
  if (!a.tle.empty() || !a.omm.empty()) {
    const auto sets = !a.tle.empty() ? ma::load_tle(a.tle) : ma::load_omm(a.omm);
    const ma::ElementSet* e = nullptr;
    for (const auto& s : sets) {
      if (a.norad == 0 || s.norad == a.norad) {
        e = &s;
        break;
      }
    }
    if (!e)
      throw std::invalid_argument("no element set for NORAD " + std::to_string(a.norad) + " in " +
                                  (a.tle.empty() ? a.omm : a.tle));
    const ma::Sgp4 sat(*e);
    if (sat.init_error() != ma::Sgp4Error::kNone && sat.init_error() != ma::Sgp4Error::kSubOrbital) {
      throw std::runtime_error("SGP4 refuses NORAD " + std::to_string(e->norad) + ": " +
                               ma::sgp4_error_text(sat.init_error()));
    }
    if (a.passes) {
      print_passes(ma::satellite_passes(sat, site, from, to, mask_deg * meridian::config::kDegToRad));
      return 0;
    }
    std::printf("utc,az_deg,el_deg,x_deg,y_deg,range_km,range_rate_km_s\n");
    for (auto t = from; t <= to; t += step) {
      ma::PredictPoint p;
      const auto err = ma::satellite_look(sat, site, t, p);
      if (err != ma::Sgp4Error::kNone && err != ma::Sgp4Error::kDecayed) {
        std::cerr << "meridianctl predict: SGP4 stopped at " << meridian::time::iso_utc(t) << ": "
                  << ma::sgp4_error_text(err) << "\n";
        return 5;
      }
      print_row(p, true);
    }
    return 0;
  }
  if (!a.env.empty()) {
    const auto env = ma::load_env(a.env);
    const auto table = ma::predict_table_from_env(env);
    if (a.passes) {
      std::printf("aos_utc,tca_utc,los_utc,max_el_deg\n");
      // The ENV message is one pass: AOS and LOS where it crosses the horizon inside the table.
      const ma::PredictPoint* best = nullptr;
      meridian::time::TaiNs aos = 0, los = 0;
      for (const auto& p : table) {
        if (p.tai < from || p.tai > to || p.el_rad < mask_deg * meridian::config::kDegToRad) continue;
        if (!aos) aos = p.tai;
        los = p.tai;
        if (!best || p.el_rad > best->el_rad) best = &p;
      }
      if (best) {
        std::printf("%s,%s,%s,%.6f\n", meridian::time::iso_utc(aos).c_str(),
                    meridian::time::iso_utc(best->tai).c_str(), meridian::time::iso_utc(los).c_str(),
                    best->el_rad * meridian::config::kRadToDeg);
      }
      return 0;
    }
    std::printf("utc,az_deg,el_deg,x_deg,y_deg,range_km,range_rate_km_s\n");
    for (const auto& p : table) {
      if (p.tai < from || p.tai > to) continue;
      if ((p.tai - from) % step != 0) continue;
      print_row(p, true);
    }
    return 0;
  }
  // Stars and radio sources, the Sun, the Moon: observed places through ERFA.
  std::function<ma::PredictPoint(meridian::time::TaiNs)> look;
  bool has_range = false;
  if (!a.star.empty()) {
    double ra = 0, dec = 0, pmra = 0, pmdec = 0;
    const int n = std::sscanf(a.star.c_str(), "%lf,%lf,%lf,%lf", &ra, &dec, &pmra, &pmdec);
    if ((n != 2 && n != 4) || !(ra >= 0 && ra < 360) || !(std::abs(dec) <= 90)) {
      std::cerr << "meridianctl predict: --star wants RA_DEG,DEC_DEG[,PMRA_MAS_YR,PMDEC_MAS_YR] (ICRS, RA in "
                   "[0, 360)), got '"
                << a.star << "'\n";
      return 2;
    }
    const double mas = meridian::config::kDegToRad / 3.6e6;
    const double cd = std::cos(dec * meridian::config::kDegToRad);
    // Catalogues give pmRA as mu_alpha cos(delta); ERFA wants dRA/dt.
    const double pmra_rad = std::abs(cd) > 1e-9 ? pmra * mas / cd : 0.0;
    look = [=](meridian::time::TaiNs t) {
      return ma::star_look(ra * meridian::config::kDegToRad, dec * meridian::config::kDegToRad, pmra_rad,
                           pmdec * mas, site, t, weather);
    };
  } else if (a.sun) {
    look = [=](meridian::time::TaiNs t) { return ma::sun_look(site, t, weather); };
    has_range = true;
  } else if (a.moon) {
    look = [=](meridian::time::TaiNs t) { return ma::moon_look(site, t, weather); };
    has_range = true;
  } else {
    std::cerr << "meridianctl predict: name a target: --tle, --omm, --env, --star, --sun or --moon\n";
    return 2;
  }
  if (a.passes) {
    // For stars, the Sun and the Moon: rise, transit and set.
    const auto el = [&](meridian::time::TaiNs t) { return look(t).el_rad; };
    print_passes(ma::passes_of(el, from, to, mask_deg * meridian::config::kDegToRad,
                               120 * meridian::time::kNsPerSecond));
    return 0;
  }
  std::printf("utc,az_deg,el_deg,x_deg,y_deg,range_km,range_rate_km_s\n");
  for (auto t = from; t <= to; t += step) {
    auto p = look(t);
    if (has_range) {
      // Range rate from the neighbouring half-seconds (the Sun and the Moon move slowly enough for this).
      p.range_rate_km_s = look(t + meridian::time::kNsPerSecond / 2).range_km -
                          look(t - meridian::time::kNsPerSecond / 2).range_km;
    }
    print_row(p, has_range);
  }
  return 0;
}

/// Writes a command once the service matches, then waits for its ack: 0 done, 4 rejected, 3 no service
/// or no ack within 10 s.
template <class PubSub, class Sample>
int send_and_wait(meridian::dds::Participant& p, const char* command_topic, const char* ack_topic, Sample& r,
                  const std::string& what) {
  auto writer = p.writer<PubSub>(command_topic, QosClass::kCommand);
  auto acks = p.reader<msg::CommandAckPubSubType>(ack_topic, QosClass::kCommand);
  const auto end = std::chrono::steady_clock::now() + 10s;
  while ((writer.matched() == 0 || acks.matched() == 0) && std::chrono::steady_clock::now() < end)
    std::this_thread::sleep_for(20ms);
  if (writer.matched() == 0) {
    std::cerr << "meridianctl " << what << ": no " << what << " service on domain " << p.domain() << "\n";
    return 3;
  }
  std::this_thread::sleep_for(100ms);
  writer.write(r);
  while (std::chrono::steady_clock::now() < end) {
    msg::CommandAck ack;
    if (!acks.wait(100ms)) continue;
    while (acks.take(ack)) {
      if (ack.command_seq() != r.seq()) continue;
      std::cout << meridian::tools::ack_text(ack.status()) << ": " << ack.reason() << "\n";
      if (ack.status() == msg::ACK_REJECTED) return 4;
      if (ack.status() == msg::ACK_DONE) return 0;
    }
  }
  std::cerr << "meridianctl " << what << ": no ack within 10 s\n";
  return 3;
}

int target(meridian::dds::Participant& p, const std::string& antenna, const PredictArgs& a) {
  msg::TargetRequest r;
  r.antenna(antenna);
  r.tai_ns(meridian::time::RealClock().now());
  r.seq(static_cast<std::uint64_t>(std::chrono::system_clock::now().time_since_epoch().count()));
  r.norad(static_cast<std::int32_t>(a.norad));
  r.from_tai_ns(meridian::time::parse_iso_utc(a.from));
  r.to_tai_ns(a.to.empty() ? 0 : meridian::time::parse_iso_utc(a.to));
  auto slurp = [](const std::string& path) {
    std::ifstream in(path);
    if (!in) throw std::runtime_error("cannot open " + path);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  if (!a.tle.empty()) {
    r.kind(msg::TARGET_TLE);
    r.text(slurp(a.tle));
  } else if (!a.omm.empty()) {
    r.kind(msg::TARGET_OMM);
    r.text(slurp(a.omm));
  } else if (!a.env.empty()) {
    r.kind(msg::TARGET_ENV);
    r.text(slurp(a.env));
  } else if (!a.star.empty()) {
    double ra = 0, dec = 0;
    if (std::sscanf(a.star.c_str(), "%lf,%lf", &ra, &dec) != 2)
      throw std::invalid_argument("--star wants RA_DEG,DEC_DEG");
    r.kind(msg::TARGET_STAR);
    r.ra_rad(ra * meridian::config::kDegToRad);
    r.dec_rad(dec * meridian::config::kDegToRad);
  } else if (!a.fixed_azel.empty() || !a.fixed_xy.empty()) {
    double f1 = 0, f2 = 0;
    const std::string& txt = a.fixed_azel.empty() ? a.fixed_xy : a.fixed_azel;
    if (std::sscanf(txt.c_str(), "%lf,%lf", &f1, &f2) != 2)
      throw std::invalid_argument("--fixed-azel/--fixed-xy want A_DEG,B_DEG");
    r.kind(a.fixed_azel.empty() ? msg::TARGET_FIXED_XY : msg::TARGET_FIXED_AZEL);
    r.fixed1_rad(f1 * meridian::config::kDegToRad);
    r.fixed2_rad(f2 * meridian::config::kDegToRad);
  } else if (a.sun) {
    r.kind(msg::TARGET_SUN);
  } else if (a.moon) {
    r.kind(msg::TARGET_MOON);
  } else {
    std::cerr << "meridianctl target: name a target: --tle, --omm, --env, --star, --sun or --moon\n";
    return 2;
  }
  return send_and_wait<msg::TargetRequestPubSubType>(p, topic::kPredictRequest, topic::kPredictAck, r,
                                                     "predict");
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
  msg::PointingRequest r;
  r.antenna(antenna);
  r.tai_ns(meridian::time::RealClock().now());
  r.seq(static_cast<std::uint64_t>(std::chrono::system_clock::now().time_since_epoch().count()));
  r.action(it->second);
  r.target(target_name);
  for (std::size_t i = 0; i < 2 && i < values.size(); ++i)
    r.value()[i] = action == "time-bias" ? values[i] : values[i] * meridian::config::kDegToRad;
  if ((action == "time-bias" && values.size() != 1) || (action == "position-bias" && values.size() != 2)) {
    std::cerr << "meridianctl pointing: time-bias takes seconds, position-bias two angles in degrees\n";
    return 2;
  }
  return send_and_wait<msg::PointingRequestPubSubType>(p, topic::kPointingRequest, topic::kPointingAck, r,
                                                       "pointing");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"meridianctl: Meridian station command line"};
  app.require_subcommand(1);
  std::string station_path = "deploy/stations/sim40.pbtxt";
  int domain = -1;
  std::string antenna;
  app.add_option("--station", station_path, "station file (antenna name, domain and profiles)");
  app.add_option("--domain", domain, "DDS domain (default: the station file's)");
  app.add_option("--antenna", antenna, "antenna key (default: the station's name)");

  auto* st = app.add_subcommand("status", "every process's ServiceState and the servo mode");
  double status_wait = 1.5;
  bool status_json = false;
  st->add_option("--wait", status_wait, "seconds to listen");
  st->add_flag("--json", status_json, "one JSON object");

  auto* echo = app.add_subcommand("echo", "print samples of a topic, one line each");
  std::string echo_topic_name;
  int count = 0;
  bool as_json = false;
  double echo_timeout = 0.0;
  echo->add_option("topic", echo_topic_name, "topic, e.g. meridian/servo/status")->required();
  echo->add_option("--count", count, "stop after N samples (exit 3 if fewer arrive before --timeout)");
  echo->add_option("--timeout", echo_timeout, "give up after this many seconds (0: never)");
  echo->add_flag("--json", as_json, "JSON lines");

  auto* md = app.add_subcommand("mode", "command a servo mode and wait for its ack");
  std::string mode_name;
  std::vector<double> values;
  double mode_wait = 5.0;
  md->add_option("mode", mode_name, "STANDBY, MANUAL_RATE, MANUAL_POSITION, STOW, TEST")->required();
  md->add_option("values", values, "per axis: degrees (MANUAL_POSITION, TEST step) or deg/s (MANUAL_RATE)");
  md->add_option("--wait", mode_wait, "seconds to wait for the ack");

  auto* bu = app.add_subcommand("burst",
                                "raw samples of one hardware channel, with the 1972 section 2.1/2.2 figures");
  std::string burst_channel;
  double burst_rate = 12000;
  unsigned burst_count = 300;
  bool burst_json = false;
  bu->add_option("channel", burst_channel, "ac_mains, dc_28v, dc_p15v, dc_n15v, tach1, tach2")->required();
  bu->add_option("--rate", burst_rate, "samples per second (<= 12000)");
  bu->add_option("--count", burst_count, "samples (<= 4096)");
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
                 "apparent rate of the stars (default sidereal; the report uses 7.272e-5)");
  de->add_option("--motor-max-rate-deg-s", motor,
                 "motor top speed for the near-zero-rate regions (default: this star's max)");
  de->add_flag("--json", design_json, "one JSON object");

  auto* pr = app.add_subcommand("predict", "a target's look angles from a site: CSV, or its passes");
  PredictArgs pa;
  pr->add_option("--site", pa.site, "LAT_DEG,LON_DEG,HEIGHT_M (default: the station file's site)");
  auto* tle_opt = pr->add_option("--tle", pa.tle, "TLE file (two- or three-line)");
  auto* omm_opt = pr->add_option("--omm", pa.omm, "OMM file (CSV or XML)");
  auto* env_opt = pr->add_option("--env", pa.env, "ENV predict vectors (1972 report section 3.3)");
  pr->add_option("--star", pa.star, "RA_DEG,DEC_DEG (ICRS)");
  pr->add_flag("--sun", pa.sun);
  pr->add_flag("--moon", pa.moon);
  pr->add_option("--norad", pa.norad, "catalogue number to pick from the file (default: the first)");
  pr->add_option("--from", pa.from, "start, ISO 8601 UTC")->required();
  pr->add_option("--to", pa.to, "end, ISO 8601 UTC")->required();
  pr->add_option("--step", pa.step, "seconds between rows");
  pr->add_flag("--passes", pa.passes,
               "aos_utc,tca_utc,los_utc,max_el_deg instead of rows (for stars: rise, transit, set)");
  pr->add_option("--mask-deg", pa.mask_deg,
                 "elevation mask for --passes (default: the station's, 0 with --site)");
  tle_opt->excludes(omm_opt)->excludes(env_opt);
  omm_opt->excludes(env_opt);

  auto* tg = app.add_subcommand("target", "ask the predict service for a target's table (waits for the ack)");
  PredictArgs ta;
  tg->add_option("--tle", ta.tle, "TLE file");
  tg->add_option("--omm", ta.omm, "OMM file");
  tg->add_option("--env", ta.env, "ENV predict vectors");
  tg->add_option("--star", ta.star, "RA_DEG,DEC_DEG (ICRS)");
  tg->add_flag("--sun", ta.sun);
  tg->add_flag("--moon", ta.moon);
  tg->add_option("--fixed-azel", ta.fixed_azel, "AZ_DEG,EL_DEG: a fixed position");
  tg->add_option("--fixed-xy", ta.fixed_xy, "X_DEG,Y_DEG: a fixed position");
  tg->add_option("--norad", ta.norad, "element set to pick");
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

  CLI11_PARSE(app, argc, argv);
  meridian::dds::install_stop_handlers();
  if (*de) return design(lat, dec, error, omega, motor, design_json);
  if (*pr) {
    try {
      return predict(pa, station_path);
    } catch (const std::exception& e) {
      std::cerr << "meridianctl predict: " << e.what() << "\n";
      return 1;
    }
  }
  try {
    const auto station = meridian::config::load_station(station_path);
    if (antenna.empty()) antenna = station.station.name();
    const auto d = domain >= 0 ? static_cast<std::uint32_t>(domain) : station.station.dds().domain();
    meridian::dds::Participant participant(station.profiles_path, d, "meridianctl");
    if (*st) return status(participant, antenna, status_wait, status_json);
    if (*echo) {
      const auto cat = catalogue();
      const auto it = cat.find(echo_topic_name);
      if (it == cat.end()) {
        std::cerr << "meridianctl: unknown topic '" << echo_topic_name << "'; known:";
        for (const auto& [k, v] : cat) std::cerr << " " << k;
        std::cerr << "\n";
        return 2;
      }
      return it->second(participant, count, as_json, echo_timeout);
    }
    if (*md) return mode(participant, antenna, mode_name, values, mode_wait);
    if (*bu) return burst(participant, antenna, burst_channel, burst_rate, burst_count, burst_json, 5.0);
    if (*tg) return target(participant, antenna, ta);
    if (*pt) return pointing(participant, antenna, pt_action, pt_values, pt_target);
    if (*aq) {
      msg::AcquireRequest r;
      r.antenna(antenna);
      r.tai_ns(meridian::time::RealClock().now());
      r.seq(static_cast<std::uint64_t>(std::chrono::system_clock::now().time_since_epoch().count()));
      r.action(msg::ACQUIRE_START);
      r.then_mode(aq_mode == "augment" ? 5 : 4);
      if (aq_values.size() == 2) {
        r.scan_velocity_rad_s(aq_values[0] * meridian::config::kDegToRad);
        r.scan_radius_rad(aq_values[1] * meridian::config::kDegToRad);
      }
      // Accepted at once; DONE when acquired (the scan may take a minute).
      return send_and_wait<msg::AcquireRequestPubSubType>(participant, topic::kAutotrackRequest,
                                                          topic::kAutotrackAck, r, "autotrack");
    }
  } catch (const std::exception& e) {
    std::cerr << "meridianctl: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
