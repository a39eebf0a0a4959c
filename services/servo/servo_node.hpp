// meridian-servo's node: DDS in and out, the loop on its own thread, lockstep or real time.
#pragma once
#include <memory>
#include <string>

#include "config/station.hpp"

namespace meridian::servo {

struct ServoNodeOptions {
  bool lockstep = true;
  std::uint32_t domain = 0;
  double rate_hz = 0.0;    // 0: the station's
  int feed_forward = -1;   // -1: the station's; 0 off; 1 on (rate and acceleration)
  std::string stats_path;  // write loop statistics (JSON) here at exit
};

class ServoNode {
 public:
  ServoNode(const meridian::config::StationFile& station, const ServoNodeOptions& options);
  ~ServoNode();
  /// Runs the loop until stop_requested(); returns the exit code.
  int run();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace meridian::servo
