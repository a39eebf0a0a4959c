// meridian-gateway: the only process that talks to hardware. Hardware protocol client <-> DDS.
#include "node/main.hpp"
#include "gateway_node.hpp"

int main(int argc, char** argv) {
  meridian::node::Main m("meridian-gateway", "hardware protocol <-> DDS", {.realtime = true});
  int port = -1;
  std::string clock = "any";
  m.cli()
      .add_option("--port", port, "hardware TCP port (default: the station file's)")
      ->check(CLI::Range(1, 65535));
  m.cli()
      .add_option("--hardware-clock", clock,
                  "the clock the hardware's frames may declare: real (a deployed station: a frame that "
                  "claims lockstep is refused), lockstep (the sim as time master), any (default: each "
                  "frame's own flag)")
      ->check(CLI::IsMember({"any", "real", "lockstep"}));
  return m.run(argc, argv, [&](meridian::node::Node& node) {
    using HardwareClock = meridian::gateway::GatewayNode::HardwareClock;
    const auto hc = clock == "real"       ? HardwareClock::kReal
                    : clock == "lockstep" ? HardwareClock::kLockstep
                                          : HardwareClock::kAny;
    meridian::gateway::GatewayNode gw(node, port, hc);
    return gw.run();
  });
}
