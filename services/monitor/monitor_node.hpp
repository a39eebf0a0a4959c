// meridian-monitor's node: conditions, health, encoder, service states and loop statistics in; alarm
// records, the station's readiness and safety actions (servo mode commands) out; every change stored in
// the alarm database before it is published.
#pragma once
#include <memory>
#include <string>

#include "node/node.hpp"

namespace meridian::monitor {

struct MonitorOptions {
  std::string database;  // overrides the station file's monitor.database
};

class MonitorNode {
 public:
  MonitorNode(meridian::node::Node& node, const MonitorOptions& options);
  ~MonitorNode();
  int run();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace meridian::monitor
