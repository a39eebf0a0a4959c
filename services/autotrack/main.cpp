// meridian-autotrack: receiver error voltages to angular track errors (1972 report, section 4.3), one
// per receiver sample, and acquisition by spiral scan (section 3.4).
#include "node/main.hpp"
#include "autotrack_node.hpp"

int main(int argc, char** argv) {
  meridian::node::Main m("meridian-autotrack", "receiver errors to track errors; acquisition by spiral scan",
                         {.clock = true});
  return m.run(argc, argv, [](meridian::node::Node& node) {
    meridian::autotrack::AutotrackNode autotrack(node);
    return autotrack.run();
  });
}
