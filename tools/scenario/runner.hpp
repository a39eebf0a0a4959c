// Running one scenario: every process it needs as a real process (launcher), on a DDS domain of its own
// (allocator), commands scheduled in station time, station events (kill, restart, retarget) at exact ticks
// in lockstep by holding the sim, a recording, and a summary that says whether the run was exact.
#pragma once
#include <string>

#include <nlohmann/json.hpp>

#include "plan.hpp"

namespace meridian::scenario {

struct RunOptions {
  std::string out_dir;
  int domain = -1;                    // -1: a domain from the allocator
  double noise_override_mrad = -1.0;  // >= 0 replaces the receiver noise (compare runs)
  bool record = true;                 // a meridian-recorder records every topic into DIR/recording/*.mcap
  int console_port = -1;  // >= 0: meridian-web, the operator console, on 127.0.0.1 at this port (0: any)
};

/// Exit codes of a run.
enum class RunResult : int {
  kOk = 0,
  kFailed = 1,    // a process could not start, a command was refused, a process died unexpectedly
  kNotExact = 3,  // lockstep: a wait hit its guard (or a peer vanished unexplained): results unreliable
};

/// Runs the scenario, writes DIR/summary.json, the CSV files and each process's log and stats, prints the
/// tables. Throws std::runtime_error with the reason on failure.
RunResult run(const Plan& plan, const RunOptions& options, nlohmann::json& summary);

}  // namespace meridian::scenario
