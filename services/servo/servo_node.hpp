// meridian-servo's node: DDS in and out around ServoCore, one loop on the injected clock.
#pragma once
#include <memory>

#include "node/node.hpp"

namespace meridian::servo {

struct ServoNodeOptions {
  int feed_forward = -1;  // -1: the station's; 0 off; 1 on (rate and acceleration)
};

class ServoNode {
 public:
  ServoNode(meridian::node::Node& node, const ServoNodeOptions& options);
  ~ServoNode();
  /// Runs the loop until stop is requested; returns the exit code.
  int run();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace meridian::servo
