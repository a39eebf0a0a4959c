// meridian-sim's node: the hardware side of the TCP protocol, the lockstep clock on DDS, and the
// start/stop command of scenarios.
#pragma once
#include <memory>
#include <string>

#include "config/station.hpp"
#include "dds/participant.hpp"
#include "hardware_sim.hpp"

namespace meridian::sim {

struct SimOptions {
  bool lockstep = true;
  bool wait_start = false;  // hold at tick 0 until a SIM_START command
  double duration_s = 0.0;  // 0 = until stopped
  double initial_deg[2] = {0.0, 0.0};
  double period_s = 0.05;
  std::string start_utc = "2026-01-01T00:00:00Z";  // lockstep epoch (real time uses the system clock)
  std::uint32_t domain = 0;
  std::uint16_t port = 0;
  std::string host = "127.0.0.1";
  std::string stats_path;  // write loop statistics (JSON) here at exit
  std::string truth_path;  // TruthSpec text (scenario.proto): the true target, for tracking errors
};

class SimNode {
 public:
  SimNode(const meridian::config::StationFile& station, const SimOptions& options);
  ~SimNode();
  /// Runs until stop_requested() or the duration ends. Returns the process exit code.
  int run();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace meridian::sim
