// systemd units for a deployed station (`meridianctl deploy systemd`): one service per process placed on
// a host and a target per host that wants them. systemd supervises then, as the launcher does under
// `./meridian up`: Restart=on-failure after supervision.restart_min_s, and its start limit is the crash
// loop (crash_loop_exits within crash_loop_window_s).
#pragma once
#include <map>
#include <string>

#include "config.pb.h"

namespace meridian::launcher {

struct UnitPaths {
  std::string bin_dir;      // the station's binaries
  std::string station;      // the station file, absolute
  std::string working_dir;  // where relative paths of the processes resolve (the monitor's database)
  std::string user;         // User= of the services ("" : root)
  unsigned domain = 0;
};

/// File name -> contents: meridian-STATION-HOST.target and meridian-STATION-PROCESS.service per process
/// placed on `host`. Throws std::runtime_error when the host is not in the station file.
std::map<std::string, std::string> systemd_units(const meridian::config::Station& station,
                                                 const std::string& host, const UnitPaths& paths);

}  // namespace meridian::launcher
