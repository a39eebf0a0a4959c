// meridian-autotrack's node: receiver samples in, one track error per sample out; acquisition requests
// drive the servo and the pointing scan.
#pragma once
#include <memory>

#include "node/node.hpp"

namespace meridian::autotrack {

class AutotrackNode {
 public:
  explicit AutotrackNode(meridian::node::Node& node);
  ~AutotrackNode();
  int run();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace meridian::autotrack
