#include "ctl_alarms.hpp"

#include <cstdio>
#include <iostream>
#include <map>

#include "alarm_store.hpp"
#include "ctl_command.hpp"
#include "time/clock.hpp"
#include "time/tai.hpp"
#include "tool_json.hpp"

namespace meridian::tools {

namespace msg = meridian::msg;
namespace topic = meridian::dds::topic;

namespace {

std::string when(std::int64_t tai_ns) { return tai_ns == 0 ? "-" : meridian::time::iso_utc(tai_ns); }

}  // namespace

int alarms(meridian::dds::Participant& p, const std::string& antenna, bool as_json, bool all, double wait_s) {
  auto reader = p.reader<topic::AlarmState>();
  std::map<std::string, msg::AlarmState> seen;
  // The records are kept for late joiners (transient local) and come just after discovery.
  ListenWindow window(wait_s);
  while (window.open(reader)) {
    msg::AlarmState a;
    while (reader.take(a)) {
      if (antenna.empty() || a.antenna() == antenna) seen[a.antenna() + "/" + a.code()] = a;
    }
    reader.wait(50ms);
  }
  if (reader.matched() == 0) {
    std::cerr << "meridianctl alarms: no monitor on meridian/monitor/alarm (domain " << p.domain() << ")\n";
    return 3;
  }
  bool any_active = false;
  json out = json::array();
  for (const auto& [k, a] : seen) {
    if (!all && a.phase() == msg::ALARM_NORMAL) continue;
    any_active = any_active || a.active();
    if (as_json) {
      json j;
      msg::to_json(j, a);
      out.push_back(j);
    }
  }
  if (as_json) {
    std::cout << out.dump() << "\n";
    return any_active ? 1 : 0;
  }
  std::size_t shown = 0;
  for (const auto& [k, a] : seen) shown += all || a.phase() != msg::ALARM_NORMAL;
  if (shown == 0) {
    std::cout << "no alarm" << (all ? " on record" : " raised or latched") << "\n";
    return 0;
  }
  std::printf("%-26s %-8s %-8s %-9s %-20s %-18s %s\n", "code", "phase", "severity", "component", "raised",
              "ack", "text");
  for (const auto& [k, a] : seen) {
    if (!all && a.phase() == msg::ALARM_NORMAL) continue;
    std::string ack = a.acknowledged_by().empty() ? "-" : a.acknowledged_by();
    std::string text = a.text();
    if (a.muted_until_tai_ns() != 0)
      text = "[muted by " + a.muted_by() + " until " + when(a.muted_until_tai_ns()) + ": " + a.mute_why() +
             "] " + text;
    if (!a.action_result().empty()) text += " [action: " + a.action_result() + "]";
    std::printf("%-26s %-8s %-8s %-9s %-20s %-18s %s\n", a.code().c_str(),
                short_name(msg::to_string(a.phase())).c_str(),
                short_name(msg::to_string(a.severity())).c_str(), a.component().c_str(),
                when(a.raised_tai_ns()).substr(0, 19).c_str(), ack.c_str(), text.c_str());
  }
  return any_active ? 1 : 0;
}

int alarm_history(const std::string& database, const std::string& antenna, bool as_json, std::size_t limit) {
  try {
    const meridian::monitor::AlarmStore store(database, true);
    const auto rows = store.history(antenna, limit);
    if (as_json) {
      json out = json::array();
      for (const auto& r : rows) {
        out.push_back({{"antenna", r.antenna},
                       {"code", r.event.code},
                       {"tai_ns", r.event.t},
                       {"utc", when(r.event.t)},
                       {"kind", r.event.kind},
                       {"severity", meridian::monitor::severity_name(r.event.severity)},
                       {"user", r.event.user},
                       {"text", r.event.text}});
      }
      std::cout << out.dump() << "\n";
      return 0;
    }
    if (rows.empty()) std::cout << "no history in " << database << "\n";
    for (const auto& r : rows) {
      std::printf("%s %-8s %-26s %-13s %-8s %s%s\n", when(r.event.t).c_str(), r.antenna.c_str(),
                  r.event.code.c_str(), r.event.kind.c_str(),
                  meridian::monitor::severity_name(r.event.severity),
                  r.event.user.empty() ? "" : ("by " + r.event.user + ": ").c_str(), r.event.text.c_str());
    }
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "meridianctl alarms --history: " << e.what() << "\n";
    return 1;
  }
}

int monitor_request(meridian::dds::Participant& p, const std::string& antenna, const MonitorAsk& ask) {
  msg::MonitorRequest r;
  r.antenna(antenna);
  r.tai_ns(meridian::time::RealClock().now());
  r.seq(command_seq());
  r.code(ask.code);
  r.user(ask.user);
  r.why(ask.why);
  r.duration_s(ask.duration_s);
  if (ask.kind == "ack") {
    r.kind(msg::MONITOR_ACK);
  } else if (ask.kind == "mute") {
    r.kind(msg::MONITOR_MUTE);
  } else if (ask.kind == "unmute") {
    r.kind(msg::MONITOR_UNMUTE);
  } else if (ask.kind == "initialize") {
    r.kind(msg::MONITOR_INITIALIZE);
  } else if (ask.kind == "readiness") {
    r.kind(msg::MONITOR_READINESS);
    r.force(ask.force);
    // The report comes with the readiness state (transient local: read it after the DONE).
    auto state = p.reader<topic::StationReadiness>();
    const int rc = send_and_wait<topic::MonitorRequest, topic::MonitorAck>(p, r, "readiness", ask.wait_s);
    if (rc != 0 || !ask.json) return rc;
    const auto end = std::chrono::steady_clock::now() + 3s;
    msg::StationReadiness s;
    std::string report;
    while (std::chrono::steady_clock::now() < end) {
      // The report that answers this request (an earlier one may come first: the state class replays it).
      while (state.take(s)) {
        if (s.antenna() != antenna || s.report().empty()) continue;
        const auto j = json::parse(s.report(), nullptr, false);
        if (!j.is_discarded() && j.value("request_seq", std::uint64_t{0}) == r.seq()) report = s.report();
      }
      if (!report.empty()) break;
      state.wait(100ms);
    }
    if (report.empty()) {
      std::cerr << "meridianctl readiness: the report did not arrive\n";
      return 3;
    }
    std::cout << report << "\n";
    return 0;
  } else {
    std::cerr << "meridianctl: unknown monitor request '" << ask.kind << "'\n";
    return 2;
  }
  return send_and_wait<topic::MonitorRequest, topic::MonitorAck>(p, r, ask.kind);
}

}  // namespace meridian::tools
