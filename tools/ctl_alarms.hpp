// meridianctl's monitor commands: alarms, their history, acknowledge, mute, unmute, initialize.
#pragma once
#include <cstddef>
#include <string>

#include "dds/participant.hpp"

namespace meridian::tools {

/// The monitor's alarm records (meridian/monitor/alarm, read for `wait_s`): those not NORMAL, or all.
/// 0 when none is active, 1 when one is (for scripts), 3 when no monitor answered.
int alarms(meridian::dds::Participant& p, const std::string& antenna, bool json, bool all, double wait_s);
/// The history rows of the alarm database (read-only), the newest `limit`.
int alarm_history(const std::string& database, const std::string& antenna, bool json, std::size_t limit);

struct MonitorAsk {
  std::string kind;  // ack, mute, unmute, initialize, readiness
  std::string code, user, why;
  double duration_s = 0;
  bool force = false;  // readiness: even while a pass is tracked
  bool json = false;   // readiness: print the report as JSON
  double wait_s = 10;
};
/// Sends the request to the monitor and waits for its answer: 0 done, 4 refused, 3 nobody there, 2 bad use.
int monitor_request(meridian::dds::Participant& p, const std::string& antenna, const MonitorAsk& ask);

}  // namespace meridian::tools
