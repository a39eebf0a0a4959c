// meridian-augment's node: track errors in, one program-track correction per track error out, integrating
// only while the servo is in AUGMENT.
#pragma once
#include <memory>

#include "node/node.hpp"

namespace meridian::augment {

class AugmentNode {
 public:
  explicit AugmentNode(meridian::node::Node& node);
  ~AugmentNode();
  int run();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace meridian::augment
