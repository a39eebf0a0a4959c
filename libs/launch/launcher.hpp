// Starting and stopping a set of station processes: each in a process group of its own, with a
// parent-death signal, so that none outlives its launcher even when the launcher is killed (SIGKILL);
// each with its log file; stopped in order. Used by the scenario runner and the integration tests, and by
// the per-host launcher of a deployed station.
#pragma once
#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace meridian::launch {

struct ProcessSpec {
  std::string name;               // e.g. "meridian-servo"
  std::vector<std::string> argv;  // argv[0] is the executable's path
  std::filesystem::path log;      // stdout and stderr, appended
};

/// How a process ended.
struct Exit {
  bool exited = false;  // with a code (else killed by a signal)
  int code = 0;
  int signal = 0;
  std::string text() const;
};

class Process {
 public:
  explicit Process(ProcessSpec spec);
  ~Process();  // stops it
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  /// Starts the process (again). Throws std::runtime_error when it cannot be forked.
  void start();
  /// Changes what a later start() runs (a restart with other arguments). Not while it runs.
  void respec(ProcessSpec spec) {
    if (pid_ <= 0) spec_ = std::move(spec);
  }
  /// SIGTERM to its group, then SIGKILL after `grace`; waits for it. Returns how it ended (nothing when it
  /// was not running).
  std::optional<Exit> stop(std::chrono::milliseconds grace = std::chrono::milliseconds(3000));
  /// Sends a signal to its process group (SIGKILL, SIGSTOP, SIGCONT, ...).
  void signal(int sig);
  /// Reaps it when it has ended; true while it runs.
  bool alive();
  /// How it ended, once it has (and was reaped by alive() or stop()).
  const std::optional<Exit>& exit() const { return exit_; }
  pid_t pid() const { return pid_; }
  const ProcessSpec& spec() const { return spec_; }
  const std::string& name() const { return spec_.name; }
  int starts() const { return starts_; }
  /// It ended because we stopped it or sent it a terminating signal.
  bool ended_by_us() const { return ended_by_us_; }

 private:
  ProcessSpec spec_;
  pid_t pid_ = -1;
  int starts_ = 0;
  std::optional<Exit> exit_;
  bool ended_by_us_ = false;
};

/// A set of processes, stopped in the reverse of their start order when it goes (the guard tests rely
/// on: an ASSERT between starts leaks nothing).
class Launcher {
 public:
  Launcher() = default;
  ~Launcher();
  Launcher(const Launcher&) = delete;
  Launcher& operator=(const Launcher&) = delete;

  /// Adds and starts a process; returns it.
  Process& start(ProcessSpec spec);
  /// Adds a process without starting it.
  Process& add(ProcessSpec spec);
  Process* find(const std::string& name);
  std::vector<std::unique_ptr<Process>>& processes() { return procs_; }
  /// Stops every process, last started first.
  void stop_all(std::chrono::milliseconds grace = std::chrono::milliseconds(3000));
  /// The first process found no longer running that was not stopped or signalled by us; nullptr when
  /// all that should run do.
  Process* first_dead();

 private:
  std::vector<std::unique_ptr<Process>> procs_;
};

/// The running processes (zombies aside) whose command line contains `text` (a station file's path: the
/// processes a launcher started on it), by executable name, those named in `except` left out.
std::map<std::string, pid_t> processes_naming(const std::string& text, const std::set<std::string>& except);

}  // namespace meridian::launch
