// Real and lockstep clocks.
#include "time/clock.hpp"

namespace meridian::time {

TaiNs RealClock::now() const {
  const auto since = std::chrono::system_clock::now().time_since_epoch();
  const double unix_s = std::chrono::duration<double>(since).count();
  return tai_from_unix_utc(unix_s);
}

TaiNs SimClock::now() const {
  std::lock_guard lock(mutex_);
  return tai_;
}

bool SimClock::has_tick() const {
  std::lock_guard lock(mutex_);
  return have_;
}

void SimClock::on_tick(std::uint64_t tick, TaiNs tai) {
  {
    std::lock_guard lock(mutex_);
    if (have_ && tick <= tick_ && tai <= tai_) return;  // duplicates and reordering
    tick_ = tick;
    tai_ = tai;
    have_ = true;
  }
  cv_.notify_all();
}

bool SimClock::wait_tick(std::uint64_t after, std::chrono::milliseconds timeout, std::uint64_t& tick,
                         TaiNs& tai) {
  std::unique_lock lock(mutex_);
  const bool ok = cv_.wait_for(lock, timeout,
                               [&] { return stopped_ || (have_ && (tick_ > after || after == UINT64_MAX)); });
  if (!ok || stopped_) return false;
  tick = tick_;
  tai = tai_;
  return true;
}

void SimClock::stop() {
  {
    std::lock_guard lock(mutex_);
    stopped_ = true;
  }
  cv_.notify_all();
}

}  // namespace meridian::time
