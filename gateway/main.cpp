// meridian-gateway: the only process that talks to hardware. Hardware protocol client <-> DDS.
#include "gateway_node.hpp"
#include "node/node.hpp"

int main(int argc, char** argv) {
  meridian::node::Main m("meridian-gateway", "hardware protocol <-> DDS", {.realtime = true});
  int port = -1;
  m.cli()
      .add_option("--port", port, "hardware TCP port (default: the station file's)")
      ->check(CLI::Range(1, 65535));
  return m.run(argc, argv, [&](meridian::node::Node& node) {
    meridian::gateway::GatewayNode gw(node, port);
    return gw.run();
  });
}
