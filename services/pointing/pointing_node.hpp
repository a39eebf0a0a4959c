// meridian-pointing's node: predict tables, operator requests and the clock in; one axis command per
// servo tick, the pointing state and the plan's alarms out.
#pragma once
#include <cstdint>
#include <memory>
#include <string>

#include "config/station.hpp"

namespace meridian::pointing {

struct PointingNodeOptions {
  bool lockstep = true;  // answer the sim's clock ticks; else run at the servo rate on the real clock
  std::uint32_t domain = 0;
  double rate_hz = 0.0;    // 0: the station's servo rate
  std::string stats_path;  // write loop statistics (JSON) here at exit
};

class PointingNode {
 public:
  PointingNode(const meridian::config::StationFile& station, const PointingNodeOptions& options);
  ~PointingNode();
  int run();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace meridian::pointing
