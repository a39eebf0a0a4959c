// meridian-augment's node: track errors in, one program-track correction per track error out (the report's
// filter or the predict-error estimator), and the estimator's model of the predict error.
#pragma once
#include <memory>
#include <string>

#include "node/node.hpp"

namespace meridian::augment {

class AugmentNode {
 public:
  /// `method`: "filter" or "estimator" to override the station file's augment.method; "" to take it.
  AugmentNode(meridian::node::Node& node, const std::string& method);
  ~AugmentNode();
  int run();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace meridian::augment
