// meridian-sim's node: the hardware side of the TCP protocol, the lockstep clock on DDS, and the
// start/hold/resume/stop commands of scenarios.
#pragma once
#include <memory>
#include <string>

#include "hardware_sim.hpp"
#include "node/node.hpp"

namespace meridian::sim {

struct SimOptions {
  bool lockstep = true;     // the sim is the time master; else frames on the system clock
  bool wait_start = false;  // hold at tick 0 until a SIM_START command
  double duration_s = 0.0;  // 0 = until stopped
  double initial_deg[2] = {0.0, 0.0};
  std::string start_utc = "2026-01-01T00:00:00Z";  // lockstep epoch (real time uses the system clock)
  int port = -1;                                   // -1: the station file's
  std::string truth_path;  // TruthSpec text (scenario.proto): the true target, for tracking errors
};

class SimNode {
 public:
  SimNode(meridian::node::Node& node, const SimOptions& options);
  ~SimNode();
  /// Runs until stop is requested or the duration ends. Returns the process exit code.
  int run();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace meridian::sim
