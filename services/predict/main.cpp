// meridian-predict: predict tables for the station's targets (1972 report, sections 3.2-3.3).
#include "node/main.hpp"
#include "predict_node.hpp"

int main(int argc, char** argv) {
  meridian::node::Main m("meridian-predict", "predict tables for the station's targets");
  std::string env = "vector";
  m.cli()
      .add_option("--env-interpolation", env,
                  "ENV vectors: interpolate the vector (default) or its angles (the 1972 report's method)")
      ->check(CLI::IsMember({"vector", "angles"}));
  return m.run(argc, argv, [&](meridian::node::Node& node) {
    meridian::predict::PredictNode predict(node, env == "angles"
                                                     ? meridian::astro::EnvInterpolation::kAngles
                                                     : meridian::astro::EnvInterpolation::kVector);
    return predict.run();
  });
}
