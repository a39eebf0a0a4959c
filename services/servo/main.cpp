// meridian-servo: the 20 Hz servo with the 1972 digital compensation (report section 3.1).
#include "node/main.hpp"
#include "servo_node.hpp"

int main(int argc, char** argv) {
  meridian::node::Main m("meridian-servo", "position loop, modes and safety",
                         {.clock = true, .rate = true, .realtime = true});
  meridian::servo::ServoNodeOptions opt;
  std::string ff;
  m.cli()
      .add_option("--feed-forward", ff, "on or off: overrides the station's rate/acceleration feed-forward")
      ->check(CLI::IsMember({"on", "off"}));
  return m.run(argc, argv, [&](meridian::node::Node& node) {
    if (!ff.empty()) opt.feed_forward = ff == "on" ? 1 : 0;
    meridian::servo::ServoNode servo(node, opt);
    return servo.run();
  });
}
