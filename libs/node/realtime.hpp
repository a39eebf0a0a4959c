// Real-time levers of a process on the control path (servo, gateway, and the sim where it stands in for
// hardware): SCHED_FIFO at a priority, memory locked, the process pinned to CPUs. Applied once in main(),
// before the DDS participant exists, so that every thread Fast DDS creates afterwards inherits the policy,
// the priority and the CPU set. Where the machine does not permit a lever the process runs without it and
// says so (the log, the ServiceState detail and --stats name what was refused and why); it never refuses
// to start for it.
#pragma once
#include <string>
#include <vector>

namespace meridian::node {

struct RealtimeRequest {
  int priority = 0;          // --realtime: SCHED_FIFO priority 1..kMaxRealtimePriority; 0: normal scheduling
  bool lock_memory = false;  // --lock-memory: mlockall, pages locked as they are touched
  std::vector<int> cpus;     // --cpus: the CPUs the process may run on; none: every CPU
};

/// The highest priority a Meridian process asks for: the kernel's own threads (migration, watchdog) stay
/// above it.
inline constexpr int kMaxRealtimePriority = 98;

struct RealtimeOutcome {
  bool fifo = false;
  int priority = 0;
  bool memory_locked = false;
  std::vector<int> cpus;             // as granted; empty: not pinned
  std::vector<std::string> refused;  // one line per lever the machine refused, with the reason
  /// {"policy":"fifo","priority":50,"memory_locked":true,"cpus":[1],"refused":[]}
  std::string json() const;
  /// "SCHED_FIFO 50, memory locked, CPUs 1" or "normal scheduling".
  std::string summary() const;
};

/// Parses a CPU list as --cpus takes it: "1", "0,1", "0-3,6". Throws std::invalid_argument naming the
/// bad element (not a number, a reversed range, beyond 1023).
std::vector<int> parse_cpu_list(const std::string& text);

/// Applies `request` to the calling thread (and so to every thread it creates afterwards).
RealtimeOutcome apply_realtime(const RealtimeRequest& request);

}  // namespace meridian::node
