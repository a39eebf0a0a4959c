// The clock a service loop runs on, injected: real time (system clock, absolute deadlines on the
// monotonic clock) or lockstep (the sim's meridian/clock ticks). A service has one loop; only the
// waiting differs. In lockstep nothing waits on wall time: a wait for a peer's sample of tick k lasts as
// long as that peer's writer lives; a wait that hits the guard is counted and reported (the run is then
// not exact) instead of silently changing the result.
#pragma once
#include <chrono>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>

#include "clockPubSubTypes.h"
#include "dds/participant.hpp"
#include "node/waiter.hpp"
#include "time/clock.hpp"

namespace meridian::node {

struct Tick {
  std::uint64_t k = 0;            // lockstep: the sim's tick; real time: periods since start
  meridian::time::TaiNs tai = 0;  // station time of the tick
};

enum class Await : std::uint8_t {
  kReady = 0,      // the input came
  kPeerGone = 1,   // lockstep: its writer is not (or no longer) alive; answered without it
  kNewerTick = 2,  // lockstep: the sim moved on; answer the newer tick instead
  kExpired = 3,    // lockstep: the guard expired with the peer alive (a hang; the run is not exact)
  kDeadline = 4,   // real time: the deadline passed
  kStop = 5,
};

struct LockstepCounters {
  std::uint64_t expired = 0;     // waits that hit the guard
  std::uint64_t peer_lost = 0;   // waits given up because the writer was not alive
  std::uint64_t newer_tick = 0;  // waits cut short by a newer tick
};

class LoopClock final : public meridian::time::Clock {
 public:
  /// Real time at `period_s`.
  explicit LoopClock(double period_s);
  /// Lockstep on `clock_reader` (meridian/clock) for `antenna`; waits for a live peer end after `guard_s`.
  LoopClock(double period_s, std::string antenna,
            meridian::dds::Reader<meridian::msg::ClockTick>* clock_reader, double guard_s);

  meridian::time::TaiNs now() const override;
  /// Lockstep: the first station time this process heard (0 before any tick); real time: now().
  meridian::time::TaiNs first_heard() const;
  bool lockstep() const override { return reader_ != nullptr; }
  double period_s() const { return period_s_; }

  /// Waits for the next tick. Lockstep: the next meridian/clock sample with a newer tick (the newest when
  /// several wait). Real time: the next deadline of an absolute schedule (a late loop does not drift; a
  /// whole period late counts an overrun and skips). `on_wake` runs on every wake while waiting (commands,
  /// inputs); in real time its true return starts the tick at once, and the fallback deadline then counts
  /// from this tick (set_fallback). Returns false on stop.
  bool next(Tick& t, Waiter& w, const std::function<bool()>& on_wake = {});
  /// Real time, event-started ticks: with no early start the tick still comes `factor` periods after the
  /// previous one (the servo answers each frame as it arrives, at worst 1.25 periods apart).
  void set_fallback(double factor) { fallback_ = factor; }

  /// Waits for `ready()`. Lockstep: as long as `alive()` holds, the guard has not expired and (in a loop
  /// driven by next()) no newer tick arrives; real time: until `deadline`. `refresh` runs on every wake
  /// before ready() (taking samples).
  Await await(Waiter& w, const std::function<void()>& refresh, const std::function<bool()>& ready,
              const std::function<bool()>& alive, std::chrono::steady_clock::time_point deadline);

  /// Lockstep loops driven by samples rather than ticks (autotrack, augment): keeps now() at the newest
  /// tick seen. Does nothing for a loop that takes its ticks from next(). Called between waits.
  void observe();

  const LockstepCounters& counters() const { return counters_; }
  /// For loops that wait on something other than DDS (the sim on its hardware link).
  void count_expired() { ++counters_.expired; }
  void count_peer_lost() { ++counters_.peer_lost; }
  std::uint64_t overruns() const { return overruns_; }
  /// |interval - period| of the last real-time tick, s (0 in lockstep).
  double last_jitter_s() const { return last_jitter_s_; }
  double last_interval_s() const { return last_interval_s_; }

 private:
  /// Lockstep: takes clock samples, keeping the newest newer than the last tick answered.
  bool poll_ticks();

  double period_s_;
  std::string antenna_;
  meridian::dds::Reader<meridian::msg::ClockTick>* reader_ = nullptr;
  double guard_s_ = 60.0;
  meridian::time::RealClock real_;
  mutable std::mutex mutex_;
  meridian::time::TaiNs tai_ = 0;    // lockstep: the tick being answered
  meridian::time::TaiNs first_ = 0;  // lockstep: the first tick heard
  std::uint64_t last_k_ = 0;
  bool have_ = false;
  bool pending_ = false;
  bool tick_driven_ = false;  // next() has been called: clock samples are its, and a newer one cuts a wait
  meridian::msg::ClockTick pending_tick_{};
  // Real time.
  std::chrono::steady_clock::time_point start_{}, deadline_{}, last_tick_at_{};
  bool started_ = false;
  double fallback_ = 0.0;
  std::uint64_t k_rt_ = 0;
  std::uint64_t overruns_ = 0;
  double last_jitter_s_ = 0.0, last_interval_s_ = 0.0;
  LockstepCounters counters_;
};

}  // namespace meridian::node
