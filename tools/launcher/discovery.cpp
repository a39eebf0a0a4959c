// meridian-discovery: a Fast DDS discovery server of a deployed station (dds.discovery.server), started
// by the launcher of the host the station file names for it. Its participant is the server (SERVER role,
// the prefix and port the station file fixes, the other servers as its peers); it publishes its own
// ServiceState like every process, so the monitor sees a server that stops.
#include <chrono>
#include <string>

#include <spdlog/spdlog.h>

#include "config/deployment.hpp"
#include "node/main.hpp"
#include "node/stop.hpp"

int main(int argc, char** argv) {
  meridian::node::Features f;
  f.discovery_server = true;
  f.station_wide = true;
  meridian::node::Main m(meridian::node::per_host_name("meridian-discovery", argc, argv),
                         "the station's DDS discovery server on this host", f);
  return m.run(argc, argv, [&](meridian::node::Node& node) {
    const auto& st = node.station();
    const int index = *meridian::config::discovery_server_on(st, node.host());
    const auto& server = st.dds().discovery().server(index);
    const auto* h = meridian::config::find_host(st, node.host());
    const std::string what = std::string(index == 0 ? "primary" : "backup") + " discovery server " +
                             std::to_string(index) + " of " +
                             std::to_string(st.dds().discovery().server_size()) + " at " + h->address() +
                             ":" + std::to_string(server.port());
    spdlog::info("{} (prefix {})", what, meridian::config::discovery_server_prefix(node.domain(), index));
    node.state().set(meridian::msg::SERVICE_ENABLED, what);
    while (!meridian::node::stop_requested()) {
      node.between_waits();
      meridian::node::sleep_for(std::chrono::milliseconds(100));
    }
    return 0;
  });
}
