// meridian-pointing: the antenna position program (1972 report, section 3.2) between the predict service
// and the servo.
#include "node/main.hpp"
#include "pointing_node.hpp"

int main(int argc, char** argv) {
  meridian::node::Main m("meridian-pointing", "pass plans and axis commands from predict tables",
                         {.clock = true, .rate = true});
  return m.run(argc, argv, [](meridian::node::Node& node) {
    meridian::pointing::PointingNode pointing(node);
    return pointing.run();
  });
}
