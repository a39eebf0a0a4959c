// meridian-predict: predict tables for the station's targets (1972 report, sections 3.2-3.3).
#include "node/node.hpp"
#include "predict_node.hpp"

int main(int argc, char** argv) {
  meridian::node::Main m("meridian-predict", "predict tables for the station's targets");
  return m.run(argc, argv, [](meridian::node::Node& node) {
    meridian::predict::PredictNode predict(node);
    return predict.run();
  });
}
