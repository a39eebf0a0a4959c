// A process stopped or starved whole for longer than its DDS participant's lease starts afresh.
//
// Its peers drop a participant they have not heard for its lease (5 s: deploy/profiles/meridian.xml),
// while the process itself, stopped, drops none of them: on SIGCONT it goes on as if nothing happened. Fast
// DDS 2.9.1 then does not exchange the endpoints of such a pair again (an old Fast DDS report, issue 155,
// describes the same with unequal leases), so inputs stay matched on one side and silent. Seen in the
// fault matrix: a servo frozen 5 s came back without its encoder, track error and correction, or without
// its pointing command, for good, while every new reader of those writers received them; making its
// readers again did not help (docs/reliability.md). A new process has a new participant, which everyone
// discovers afresh; a supervisor starts it again at once.
#pragma once
#include <atomic>
#include <chrono>
#include <string>
#include <thread>

namespace meridian::node {

/// Exit code of a process that stops to be started afresh (EX_TEMPFAIL).
inline constexpr int kExitRestart = 75;

/// The judgement, on a monotonic clock (seconds): a look later than the one before by more than its
/// period plus threshold_s is a gap (the process did not run between them).
class GapJudge {
 public:
  GapJudge(double period_s, double threshold_s) : period_s_(period_s), threshold_s_(threshold_s) {}
  /// The gap (seconds beyond the period) when it reaches the threshold, else 0.
  double look(double t_s) {
    const double gap = last_ ? t_s - last_s_ - period_s_ : 0.0;
    last_ = true;
    last_s_ = t_s;
    return gap >= threshold_s_ ? gap : 0.0;
  }

 private:
  double period_s_, threshold_s_;
  bool last_ = false;
  double last_s_ = 0.0;
};

/// A thread that looks every 200 ms. On a gap of at least threshold_s: with `restart` (a supervisor will
/// start it again) it logs why and requests the process's stop, and tripped() turns true (the process then
/// exits kExitRestart); without, it logs that the process should be restarted.
class FreezeWatch {
 public:
  FreezeWatch(std::string binary, double threshold_s, bool restart);
  ~FreezeWatch();
  FreezeWatch(const FreezeWatch&) = delete;
  FreezeWatch& operator=(const FreezeWatch&) = delete;
  bool tripped() const { return tripped_.load(); }

 private:
  void run();
  std::string binary_;
  double threshold_s_;
  bool restart_;
  std::atomic<bool> tripped_{false}, done_{false};
  std::thread thread_;
};

/// True when a supervisor restarts this process when it exits (MERIDIAN_SUPERVISED=1 in its environment:
/// meridian-launcher sets it for its children, the generated systemd units set it).
bool supervised();

}  // namespace meridian::node
