// meridian-sim: the simulated antenna and receiver behind the hardware protocol.
#include <stdexcept>
#include <string>

#include "node/main.hpp"
#include "sim_node.hpp"

int main(int argc, char** argv) {
  // The sim's --clock is its own: in lockstep it is the time master, so its node runs no clock reader.
  meridian::node::Main m("meridian-sim", "simulated antenna behind the hardware protocol",
                         {.rate = true, .realtime = true, .restart_after_freeze = false});
  meridian::sim::SimOptions opt;
  std::string clock = "sim";
  std::vector<double> initial;
  auto& app = m.cli();
  app.add_option("--clock", clock, "sim (lockstep, the sim is the time master) or real")
      ->check(CLI::IsMember({"sim", "real"}));
  app.add_option("--port", opt.port, "TCP port (default: the station file's)")->check(CLI::Range(1, 65535));
  app.add_option("--initial-deg", initial, "initial axis angles, degrees")->expected(2);
  app.add_option("--duration", opt.duration_s, "sim seconds to run (0: until stopped)")
      ->check(CLI::Range(0.0, 7 * 86400.0));
  app.add_option("--start-utc", opt.start_utc, "lockstep epoch, ISO 8601 UTC");
  app.add_flag("--wait-start", opt.wait_start, "hold at tick 0 until meridian/sim/command START");
  app.add_option("--truth", opt.truth_path,
                 "true target (meridian.scenario.TruthSpec text) for tracking errors");
  m.set_time_master([&] { return clock == "sim"; });
  return m.run(argc, argv, [&](meridian::node::Node& node) {
    opt.lockstep = clock == "sim";
    if (initial.size() == 2) {
      for (int i = 0; i < 2; ++i) {
        const auto& ax = node.station().mount().axis(i);
        if (!(initial[static_cast<std::size_t>(i)] >= ax.min_deg() &&
              initial[static_cast<std::size_t>(i)] <= ax.max_deg()))
          throw std::runtime_error("--initial-deg: axis " + std::to_string(i + 1) + " at " +
                                   std::to_string(initial[static_cast<std::size_t>(i)]) +
                                   " deg lies outside its software limits [" + std::to_string(ax.min_deg()) +
                                   ", " + std::to_string(ax.max_deg()) + "]");
      }
      opt.initial_deg[0] = initial[0];
      opt.initial_deg[1] = initial[1];
    }
    meridian::sim::SimNode sim(node, opt);
    return sim.run();
  });
}
