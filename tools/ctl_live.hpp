// meridianctl's live view of the DDS graph: topics (every endpoint discovery reports, by process and host,
// with QoS mismatches flagged), hz (rate, interval jitter and sequence gaps of a topic) and info (a
// topic's type with its fields' units, and the QoS of each live endpoint).
#pragma once
#include <string>

#include "config/station.hpp"

namespace meridian::tools {

struct LiveArgs {
  std::string host;      // --host
  std::string identity;  // --identity (DDS Security)
  double wait_s = 3.0;   // how long discovery is listened to
  bool json = false;
};

int live_topics(const meridian::config::StationFile& station, std::uint32_t domain, const LiveArgs& a);
int live_info(const meridian::config::StationFile& station, std::uint32_t domain, const std::string& topic,
              const LiveArgs& a);
/// Prints a line per `window_s` until `count` windows (0: until Ctrl-C).
int live_hz(const meridian::config::StationFile& station, std::uint32_t domain, const std::string& topic,
            double window_s, int count, const LiveArgs& a);

}  // namespace meridian::tools
