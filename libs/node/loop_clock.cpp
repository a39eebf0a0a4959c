// Real-time and lockstep ticks, and the waits for a tick's inputs.
#include "node/loop_clock.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

namespace meridian::node {

using steady = std::chrono::steady_clock;

namespace {
steady::duration secs(double s) {
  return std::chrono::duration_cast<steady::duration>(std::chrono::duration<double>(s));
}
// How often a lockstep wait re-checks its peer's liveliness (which wakes no WaitSet by itself).
constexpr auto kAliveRecheck = std::chrono::milliseconds(200);
}  // namespace

LoopClock::LoopClock(double period_s) : period_s_(period_s) {}

LoopClock::LoopClock(double period_s, std::string antenna,
                     meridian::dds::Reader<meridian::msg::ClockTick>* clock_reader, double guard_s)
    : period_s_(period_s), antenna_(std::move(antenna)), reader_(clock_reader), guard_s_(guard_s) {}

meridian::time::TaiNs LoopClock::now() const {
  if (!lockstep()) return real_.now();
  std::lock_guard lock(mutex_);
  return tai_;
}

meridian::time::TaiNs LoopClock::first_heard() const {
  if (!lockstep()) return real_.now();
  std::lock_guard lock(mutex_);
  return first_;
}

bool LoopClock::poll_ticks() {
  meridian::msg::ClockTick t;
  while (reader_->take(t)) {
    if (t.antenna() != antenna_) continue;
    if (have_ && t.tick() <= last_k_) continue;  // duplicates and reordering
    if (pending_ && t.tick() <= pending_tick_.tick()) continue;
    pending_tick_ = t;
    pending_ = true;
  }
  return pending_;
}

void LoopClock::observe() {
  if (!lockstep() || tick_driven_) return;
  meridian::msg::ClockTick t;
  while (reader_->take(t)) {
    if (t.antenna() != antenna_) continue;
    std::lock_guard lock(mutex_);
    tai_ = std::max(tai_, t.tai_ns());
    if (first_ == 0) first_ = t.tai_ns();
  }
}

bool LoopClock::next(Tick& t, Waiter& w, const std::function<bool()>& on_wake) {
  tick_driven_ = true;
  if (lockstep()) {
    for (;;) {
      if (stop_requested()) return false;
      if (poll_ticks()) {
        pending_ = false;
        {
          std::lock_guard lock(mutex_);
          tai_ = pending_tick_.tai_ns();
          if (first_ == 0) first_ = tai_;
        }
        last_k_ = pending_tick_.tick();
        have_ = true;
        t.k = last_k_;
        t.tai = pending_tick_.tai_ns();
        return true;
      }
      if (on_wake) on_wake();
      // The clock reader is on the waiter; the timeout bounds how long a late reader of this process's
      // streams waits for their newest sample again (the waiter's hook).
      if (w.wait_for(kAliveRecheck) == Wake::kStop) return false;
    }
  }
  const auto period = secs(period_s_);
  if (!started_) {
    start_ = steady::now();
    deadline_ = start_;
    started_ = true;
  }
  bool early = false;
  for (;;) {
    if (stop_requested()) return false;
    if (on_wake && on_wake()) {
      early = true;
      break;
    }
    if (steady::now() >= deadline_) break;
    if (w.wait_until(deadline_) == Wake::kStop) return false;
  }
  const auto now = steady::now();
  if (!early && now > deadline_ + period) {
    ++overruns_;
    if (overruns_ % 100 == 1)
      spdlog::warn("loop overran its deadline by a whole period ({} so far)", overruns_);
  }
  if (last_tick_at_.time_since_epoch().count() != 0) {
    last_interval_s_ = std::chrono::duration<double>(now - last_tick_at_).count();
    last_jitter_s_ = std::abs(last_interval_s_ - period_s_);
  }
  last_tick_at_ = now;
  if (fallback_ > 0.0) {
    deadline_ = now + secs(fallback_ * period_s_);
  } else {
    deadline_ += period;
    if (deadline_ <= now) {
      // Skip the ticks that were missed instead of running them back to back.
      const auto behind = now - deadline_;
      deadline_ += period * (behind / period + 1);
    }
  }
  t.k = k_rt_++;
  t.tai = real_.now();
  return true;
}

Await LoopClock::await(Waiter& w, const std::function<void()>& refresh, const std::function<bool()>& ready,
                       const std::function<bool()>& alive, steady::time_point deadline) {
  const auto guard = steady::now() + secs(guard_s_);
  for (;;) {
    if (refresh) refresh();
    if (ready()) return Await::kReady;
    if (stop_requested()) return Await::kStop;
    const auto now = steady::now();
    if (lockstep()) {
      if (tick_driven_ && poll_ticks()) {
        ++counters_.newer_tick;
        return Await::kNewerTick;
      }
      if (alive && !alive()) {
        ++counters_.peer_lost;
        return Await::kPeerGone;
      }
      if (now >= guard) {
        ++counters_.expired;
        spdlog::error(
            "lockstep: waited {:.1f} s for an input of tick {} from a live peer; answering "
            "without it (this run is not exact)",
            guard_s_, last_k_);
        return Await::kExpired;
      }
      if (w.wait_until(std::min(guard, now + kAliveRecheck)) == Wake::kStop) return Await::kStop;
    } else {
      if (now >= deadline) return Await::kDeadline;
      if (w.wait_until(deadline) == Wake::kStop) return Await::kStop;
    }
  }
}

}  // namespace meridian::node
