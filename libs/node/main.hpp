// main() of a Meridian process: its command line (CLI11), the Node it builds and the body it runs. Apart
// from node.hpp so that the code of a service, which gets its Node from here, does not compile CLI11.
#pragma once
#include <CLI/CLI.hpp>

#include <functional>
#include <string>

#include "node/node.hpp"
#include "node/realtime.hpp"

namespace meridian::node {

struct Features {
  bool clock = false;             // --clock sim|real (default sim: lockstep)
  bool rate = false;              // --rate-hz
  bool discovery_server = false;  // meridian-discovery
  bool realtime = false;          // --realtime, --lock-memory, --cpus (the control path: sim, gateway, servo)
  // One process for the whole station (launcher, discovery server, recorder): no --antenna; in a station
  // of several antennas its participant reads and writes every antenna's partition. Every other process
  // serves one antenna, and takes --antenna where the station has several.
  bool station_wide = false;
  // Stopped or starved whole beyond its DDS lease, the process stops to be started afresh when supervised
  // (node/freeze_watch.hpp). Not the sim (its restart is the antenna's) nor the launcher (its children's).
  bool restart_after_freeze = true;
};

/// The name in discovery and the ServiceState key of a process that runs once per host (the launcher,
/// a discovery server): "BASE@HOST", the host as --host names it or as this machine's address or name
/// finds it in the station file of --station; BASE alone when there is none (errors are left to main()).
std::string per_host_name(const std::string& base, int argc, char** argv);

/// main() of a Meridian process.
class Main {
 public:
  Main(std::string binary, std::string description, Features features = {});
  /// Add the process's own options here before run().
  CLI::App& cli() { return app_; }
  /// The sim: asked after parsing whether it runs as the lockstep time master.
  void set_time_master(std::function<bool()> f) { time_master_ = std::move(f); }
  /// Parses the command line (2 on bad options), builds the Node, runs body(node) and returns its exit
  /// code; a start-up error is one line "binary: what" and exit 1.
  int run(int argc, char** argv, const std::function<int(Node&)>& body);

 private:
  CLI::App app_;
  Options options_;
  Features features_;
  std::string clock_ = "sim";
  std::function<bool()> time_master_;
  RealtimeRequest realtime_;
  std::string cpus_;
};

}  // namespace meridian::node
