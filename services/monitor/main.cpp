// meridian-monitor: the station's alarms, health limits, liveness and initialization (1972 report,
// section 2 and figure 1.1: the Monitor and Initialization programs).
#include <cstring>
#include <iostream>

#include "alarm_catalogue.hpp"
#include "monitor_node.hpp"
#include "node/main.hpp"

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--catalogue") == 0) {
      std::cout << meridian::monitor::catalogue_markdown();
      return 0;
    }
  }
  meridian::node::Main m("meridian-monitor", "alarms, health limits, liveness and initialization",
                         {.clock = true});
  meridian::monitor::MonitorOptions opt;
  m.cli().add_option("--database", opt.database, "alarm database (SQLite): overrides the station file's");
  bool catalogue = false;
  m.cli().add_flag("--catalogue", catalogue, "print the alarm catalogue (docs/alarms.md) and exit");
  return m.run(argc, argv, [&](meridian::node::Node& node) {
    meridian::monitor::MonitorNode monitor(node, opt);
    return monitor.run();
  });
}
