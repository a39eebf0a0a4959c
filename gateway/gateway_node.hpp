// meridian-gateway's node: the hardware protocol client on one thread, drives and burst requests from
// DDS to the hardware on another.
#pragma once
#include <memory>

#include "node/node.hpp"

namespace meridian::gateway {

class GatewayNode {
 public:
  /// port: the hardware's TCP port, -1 for the station file's.
  GatewayNode(meridian::node::Node& node, int port);
  ~GatewayNode();
  int run();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace meridian::gateway
