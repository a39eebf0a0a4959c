// meridian-predict's node: target requests in, the active target's 1 s predict table out (state class, so
// a late-joining pointing service gets it).
#pragma once
#include <memory>

#include "astro/env_predict.hpp"
#include "node/node.hpp"

namespace meridian::predict {

class PredictNode {
 public:
  PredictNode(meridian::node::Node& node, meridian::astro::EnvInterpolation env_interpolation);
  ~PredictNode();
  int run();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace meridian::predict
