// JSON views of the catalogue's samples, for meridianctl and the scenario recorder.
#pragma once
#include <algorithm>

#include <nlohmann/json.hpp>

#include "clockPubSubTypes.h"
#include "commonPubSubTypes.h"
#include "hardwarePubSubTypes.h"
#include "pointingPubSubTypes.h"
#include "predictPubSubTypes.h"
#include "servoPubSubTypes.h"
#include "simPubSubTypes.h"
#include "systemPubSubTypes.h"
#include "trackPubSubTypes.h"

namespace meridian::tools {

using nlohmann::json;

inline const char* mode_text(meridian::msg::ServoMode m) {
  static const char* names[] = {"STANDBY", "MANUAL_RATE", "MANUAL_POSITION",
                                "PROGRAM", "AUTOTRACK",   "AUGMENT",
                                "STOW",    "TEST",        "FAULT"};
  const auto i = static_cast<unsigned>(m);
  return i < 9 ? names[i] : "UNKNOWN";
}
inline const char* state_text(meridian::msg::ServiceStateKind s) {
  static const char* names[] = {"STARTING", "STANDBY", "ENABLED", "FAULT", "STOPPED"};
  const auto i = static_cast<unsigned>(s);
  return i < 5 ? names[i] : "UNKNOWN";
}
inline const char* ack_text(meridian::msg::AckStatus s) {
  static const char* names[] = {"ACCEPTED", "REJECTED", "DONE"};
  const auto i = static_cast<unsigned>(s);
  return i < 3 ? names[i] : "UNKNOWN";
}

#define MERIDIAN_HEAD(x) \
  {"antenna", x.antenna()}, {"tai_ns", x.tai_ns()}, { "seq", x.seq() }

inline json to_json(const meridian::msg::ClockTick& x) {
  return {MERIDIAN_HEAD(x), {"tick", x.tick()}, {"period_s", x.period_s()}};
}
inline json to_json(const meridian::msg::Encoder& x) {
  json axes = json::array();
  for (const auto& a : x.axis())
    axes.push_back({{"angle_rad", a.angle_rad()},
                    {"tach_v", a.tach_v()},
                    {"rate_rad_s", a.rate_rad_s()},
                    {"limit_pos", a.limit_pos()},
                    {"limit_neg", a.limit_neg()},
                    {"brake_engaged", a.brake_engaged()},
                    {"valve_current_ma", a.valve_current_ma()},
                    {"available", a.available()}});
  return {MERIDIAN_HEAD(x), {"tick", x.tick()}, {"axis", axes}};
}
inline json to_json(const meridian::msg::Receiver& x) {
  return {
      MERIDIAN_HEAD(x),     {"tick", x.tick()}, {"error_x_v", x.error_x_v()}, {"error_y_v", x.error_y_v()},
      {"agc_v", x.agc_v()}, {"lock", x.lock()}};
}
inline json to_json(const meridian::msg::Health& x) {
  json ch = json::object();
  for (const auto& c : x.channels())
    ch[c.name()] = {{"value", c.value()}, {"ripple", c.ripple()}, {"unit", c.unit()}};
  return {MERIDIAN_HEAD(x),
          {"link_up", x.link_up()},
          {"interlocks_ok", x.interlocks_ok()},
          {"breakers_ok", x.breakers_ok()},
          {"channels", ch}};
}
inline json to_json(const meridian::msg::DriveCommand& x) {
  return {MERIDIAN_HEAD(x),
          {"tick", x.tick()},
          {"valve_ma", {x.valve_ma()[0], x.valve_ma()[1]}},
          {"brake_release", {x.brake_release()[0], x.brake_release()[1]}},
          {"enable", {x.enable()[0], x.enable()[1]}}};
}
inline json to_json(const meridian::msg::BurstRequest& x) {
  return {MERIDIAN_HEAD(x), {"channel", x.channel()}, {"rate_hz", x.rate_hz()}, {"count", x.count()}};
}
inline json to_json(const meridian::msg::RawBurst& x) {
  return {MERIDIAN_HEAD(x),         {"request_seq", x.request_seq()},   {"channel", x.channel()},
          {"rate_hz", x.rate_hz()}, {"first_tai_ns", x.first_tai_ns()}, {"samples", x.samples()},
          {"error", x.error()}};
}
inline json to_json(const meridian::msg::ServoStatus& x) {
  json axes = json::array();
  for (const auto& a : x.axis())
    axes.push_back({{"command_rad", a.command_rad()},
                    {"angle_rad", a.angle_rad()},
                    {"error_rad", a.error_rad()},
                    {"rate_command_rad_s", a.rate_command_rad_s()},
                    {"drive_ma", a.drive_ma()},
                    {"saturated", a.saturated()},
                    {"limited", a.limited()},
                    {"brake_engaged", a.brake_engaged()}});
  return {MERIDIAN_HEAD(x),
          {"tick", x.tick()},
          {"mode", mode_text(x.mode())},
          {"axis", axes},
          {"period_s", x.period_s()},
          {"jitter_s", x.jitter_s()},
          {"jitter_max_s", x.jitter_max_s()},
          {"overruns", x.overruns()},
          {"late_inputs", x.late_inputs()},
          {"reason", x.reason()}};
}
inline json to_json(const meridian::msg::ModeCommand& x) {
  return {MERIDIAN_HEAD(x),
          {"mode", mode_text(x.mode())},
          {"value", {x.value()[0], x.value()[1]}},
          {"at_tai_ns", x.at_tai_ns()},
          {"source", x.source()}};
}
inline json to_json(const meridian::msg::CommandAck& x) {
  return {MERIDIAN_HEAD(x),
          {"command_topic", x.command_topic()},
          {"command_seq", x.command_seq()},
          {"status", ack_text(x.status())},
          {"reason", x.reason()}};
}
inline json to_json(const meridian::msg::ServiceState& x) {
  return {MERIDIAN_HEAD(x),       {"service", x.service()}, {"state", state_text(x.state())},
          {"reason", x.reason()}, {"host", x.host()},       {"pid", x.pid()}};
}
inline json to_json(const meridian::msg::SimTruth& x) {
  json axes = json::array();
  for (const auto& a : x.axis())
    axes.push_back({{"angle_rad", a.angle_rad()},
                    {"rate_rad_s", a.rate_rad_s()},
                    {"motor_angle_rad", a.motor_angle_rad()},
                    {"brake_level", a.brake_level()},
                    {"valve_current_ma", a.valve_current_ma()},
                    {"load_pressure_pa", a.load_pressure_pa()}});
  return {MERIDIAN_HEAD(x),
          {"tick", x.tick()},
          {"axis", axes},
          {"watchdog_tripped", x.watchdog_tripped()},
          {"link_up", x.link_up()},
          {"target_valid", x.target_valid()},
          {"target_az_rad", x.target_az_rad()},
          {"target_el_rad", x.target_el_rad()},
          {"rf_az_rad", x.rf_az_rad()},
          {"rf_el_rad", x.rf_el_rad()},
          {"pointing_error_rad", x.pointing_error_rad()}};
}
inline json to_json(const meridian::msg::AxisCommand& x) {
  json axes = json::array();
  for (const auto& a : x.axis())
    axes.push_back({{"position_rad", a.position_rad()},
                    {"velocity_rad_s", a.velocity_rad_s()},
                    {"accel_rad_s2", a.accel_rad_s2()}});
  return {
      MERIDIAN_HEAD(x),           {"tick", x.tick()},       {"valid", x.valid()}, {"tracking", x.tracking()},
      {"scanning", x.scanning()}, {"limited", x.limited()}, {"axis", axes},       {"target", x.target()}};
}
inline json to_json(const meridian::msg::PointingEvent& e) {
  static const char* sev[] = {"info", "warning", "alarm"};
  return {{"severity", sev[std::min(2, std::max(0, static_cast<int>(e.severity())))]},
          {"code", e.code()},
          {"text", e.text()},
          {"from_tai_ns", e.from_tai_ns()},
          {"to_tai_ns", e.to_tai_ns()}};
}
inline json to_json(const meridian::msg::PointingState& x) {
  json events = json::array();
  for (const auto& e : x.events()) events.push_back(to_json(e));
  return {MERIDIAN_HEAD(x),
          {"target", x.target()},
          {"follow", x.follow()},
          {"table_request_seq", x.table_request_seq()},
          {"plan_from_tai_ns", x.plan_from_tai_ns()},
          {"plan_to_tai_ns", x.plan_to_tai_ns()},
          {"strategy", x.strategy()},
          {"wrap_turns", x.wrap_turns()},
          {"culmination_el_deg", x.culmination_el_rad() * 57.29577951308232},
          {"culmination_tai_ns", x.culmination_tai_ns()},
          {"planned_error_max_mrad", x.planned_error_max_rad() * 1e3},
          {"feasible", x.feasible()},
          {"time_bias_s", x.time_bias_s()},
          {"position_bias_rad", {x.position_bias_rad()[0], x.position_bias_rad()[1]}},
          {"scanning", x.scanning()},
          {"scan_velocity_rad_s", x.scan_velocity_rad_s()},
          {"scan_radius_rad", x.scan_radius_rad()},
          {"events", events}};
}
inline json to_json(const meridian::msg::PointingRequest& x) {
  return {MERIDIAN_HEAD(x),
          {"action", static_cast<int>(x.action())},
          {"target", x.target()},
          {"value", {x.value()[0], x.value()[1]}}};
}
inline json to_json(const meridian::msg::Alarm& x) {
  return {MERIDIAN_HEAD(x),
          {"code", x.code()},
          {"source", x.source()},
          {"severity", x.severity()},
          {"active", x.active()},
          {"text", x.text()},
          {"from_tai_ns", x.from_tai_ns()},
          {"to_tai_ns", x.to_tai_ns()}};
}
inline json to_json(const meridian::msg::TargetRequest& x) {
  return {MERIDIAN_HEAD(x),
          {"kind", static_cast<int>(x.kind())},
          {"name", x.name()},
          {"norad", x.norad()},
          {"from_tai_ns", x.from_tai_ns()},
          {"to_tai_ns", x.to_tai_ns()},
          {"text_bytes", x.text().size()}};
}
inline json to_json(const meridian::msg::PredictTable& x) {
  json rows = json::array();
  for (const auto& r : x.rows())
    rows.push_back(
        {r.tai_ns(), r.az_rad(), r.el_rad(), r.x_rad(), r.y_rad(), r.range_km(), r.range_rate_km_s()});
  return {MERIDIAN_HEAD(x),
          {"request_seq", x.request_seq()},
          {"target", x.target()},
          {"kind", static_cast<int>(x.kind())},
          {"columns", {"tai_ns", "az_rad", "el_rad", "x_rad", "y_rad", "range_km", "range_rate_km_s"}},
          {"rows", rows}};
}
inline json to_json(const meridian::msg::SimCommand& x) {
  return {MERIDIAN_HEAD(x), {"action", static_cast<int>(x.action())}};
}

inline json to_json(const meridian::msg::TrackError& x) {
  return {MERIDIAN_HEAD(x),
          {"tick", x.tick()},
          {"valid", x.valid()},
          {"error_rad", {x.error_rad()[0], x.error_rad()[1]}},
          {"sky_error_rad", {x.sky_error_rad()[0], x.sky_error_rad()[1]}},
          {"agc_v", x.agc_v()},
          {"lock", x.lock()},
          {"sensitivity_v_per_rad", x.sensitivity_v_per_rad()},
          {"reason", x.reason()}};
}
inline json to_json(const meridian::msg::Correction& x) {
  return {MERIDIAN_HEAD(x),
          {"tick", x.tick()},
          {"valid", x.valid()},
          {"frozen", x.frozen()},
          {"correction_rad", {x.correction_rad()[0], x.correction_rad()[1]}},
          {"rate_rad_s", {x.rate_rad_s()[0], x.rate_rad_s()[1]}}};
}
inline json to_json(const meridian::msg::AcquireRequest& x) {
  return {MERIDIAN_HEAD(x),
          {"action", static_cast<int>(x.action())},
          {"then_mode", x.then_mode()},
          {"scan_velocity_rad_s", x.scan_velocity_rad_s()},
          {"scan_radius_rad", x.scan_radius_rad()}};
}
inline json to_json(const meridian::msg::AutotrackState& x) {
  return {MERIDIAN_HEAD(x),
          {"phase", x.phase()},
          {"text", x.text()},
          {"signal", x.signal()},
          {"agc_v", x.agc_v()}};
}

#undef MERIDIAN_HEAD

}  // namespace meridian::tools
