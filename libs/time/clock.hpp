// The only way a process reads time: a real clock (system clock, monotonic deadlines) or the sim's
// lockstep clock fed from meridian/clock.
#pragma once
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>

#include "time/tai.hpp"

namespace meridian::time {

class Clock {
 public:
  virtual ~Clock() = default;
  /// Current station time, TAI ns.
  virtual TaiNs now() const = 0;
  virtual bool lockstep() const = 0;
};

/// System clock converted to TAI. Loops pace themselves with sleep_until on the monotonic clock.
class RealClock final : public Clock {
 public:
  TaiNs now() const override;
  bool lockstep() const override { return false; }
};

/// Lockstep clock: time is whatever the last tick said. Thread-safe; wait_tick blocks the loop thread
/// until a tick newer than `after` arrives or the wall-clock timeout passes.
class SimClock final : public Clock {
 public:
  TaiNs now() const override;
  bool lockstep() const override { return true; }
  /// Called by the node's reader with each meridian/clock sample.
  void on_tick(std::uint64_t tick, TaiNs tai);
  /// Returns true with the new tick's number and stamp; false on timeout or stop().
  bool wait_tick(std::uint64_t after, std::chrono::milliseconds timeout, std::uint64_t& tick, TaiNs& tai);
  bool has_tick() const;
  void stop();

 private:
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::uint64_t tick_ = 0;
  TaiNs tai_ = 0;
  bool have_ = false;
  bool stopped_ = false;
};

}  // namespace meridian::time
