// meridian-predict's node: target requests in, the active target's 1 s predict table out (state class, so
// a late-joining pointing service gets it).
#pragma once
#include <memory>

#include "node/node.hpp"

namespace meridian::predict {

class PredictNode {
 public:
  explicit PredictNode(meridian::node::Node& node);
  ~PredictNode();
  int run();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace meridian::predict
