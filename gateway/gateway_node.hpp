// meridian-gateway's node: the hardware protocol client on one thread, drives and burst requests from
// DDS to the hardware on another.
#pragma once
#include <memory>

#include "node/node.hpp"

namespace meridian::gateway {

class GatewayNode {
 public:
  /// Which clock the hardware's frames may declare: kAny believes each frame's `lockstep` flag (a test
  /// bench, where the sim may run either way); kReal refuses a frame that claims lockstep, and kLockstep
  /// one that claims real time. A frame that claims lockstep is not judged for a flood (the sim paces it),
  /// so a deployed gateway runs kReal: a hostile peer cannot opt out of the check.
  enum class HardwareClock { kAny, kReal, kLockstep };
  /// port: the hardware's TCP port, -1 for the station file's.
  GatewayNode(meridian::node::Node& node, int port, HardwareClock clock = HardwareClock::kAny);
  ~GatewayNode();
  int run();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace meridian::gateway
