// meridian-pointing's node: predict tables, operator requests and the clock in; one axis command per
// servo tick, the pointing state and the plan's alarms out.
#pragma once
#include <memory>

#include "node/node.hpp"

namespace meridian::pointing {

class PointingNode {
 public:
  explicit PointingNode(meridian::node::Node& node);
  ~PointingNode();
  int run();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace meridian::pointing
