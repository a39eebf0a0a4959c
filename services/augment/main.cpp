// meridian-augment: the augmentation filter (1972 report, section 4.5) between the autotrack service's
// track error and the servo, which adds the correction to the pointing command in AUGMENT, or the
// predict-error estimator's correction (augment.method ESTIMATOR, or --method estimator).
#include "node/main.hpp"
#include "augment_node.hpp"

int main(int argc, char** argv) {
  meridian::node::Main m("meridian-augment", "program-track correction from the filtered track error",
                         {.clock = true, .rate = true});
  std::string method;
  m.cli()
      .add_option("--method", method,
                  "the correction sent in AUGMENT (default: the station file's augment.method)")
      ->check(CLI::IsMember({"filter", "estimator"}));
  return m.run(argc, argv, [&](meridian::node::Node& node) {
    meridian::augment::AugmentNode augment(node, method);
    return augment.run();
  });
}
