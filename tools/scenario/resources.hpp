// A process's footprint as Linux reports it in /proc: resident memory, threads, open descriptors and CPU
// time. The scenario runner samples every process it started once a scenario minute (resources.csv and
// summary.json "resources"); the soak judges their growth.
#pragma once
#include <sys/types.h>

#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

namespace meridian::scenario {

struct ProcSample {
  double rss_kb = 0;  // VmRSS
  int threads = 0;
  int fds = 0;
  double cpu_s = 0;  // user + system since the process started
};

/// The footprint of `pid` now; nothing when it is gone (or /proc cannot be read).
std::optional<ProcSample> sample_process(pid_t pid);

/// The samples of each process instance (by name and pid) in scenario time.
class ResourceLog {
 public:
  explicit ResourceLog(std::ostream& csv);
  void add(double sim_s, const std::string& process, pid_t pid, const ProcSample& s);
  /// Per instance: process, pid, first_s, last_s, samples, and first/last/max of rss_kb, threads and fds,
  /// and cpu_s at the last sample.
  nlohmann::json summary() const;

 private:
  struct Instance {
    std::string process;
    pid_t pid = 0;
    double first_s = 0, last_s = 0;
    ProcSample first, last, max;
    std::size_t samples = 0;
  };
  std::ostream& csv_;
  std::vector<Instance> instances_;
  std::map<std::pair<std::string, pid_t>, std::size_t> index_;
};

}  // namespace meridian::scenario
