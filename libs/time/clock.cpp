// Real and lockstep clocks.
#include "time/clock.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace meridian::time {

namespace {

/// MERIDIAN_CLOCK_OFFSET_S: a fault injection for tests, never set on a station: this process's real-time
/// clock reads this many seconds ahead (negative: behind), as on a host whose clock is off. Read once;
/// a value that is not a finite number within an hour is refused on stderr and ignored.
double injected_offset_s() {
  const char* v = std::getenv("MERIDIAN_CLOCK_OFFSET_S");
  if (!v || !*v) return 0.0;
  char* end = nullptr;
  const double s = std::strtod(v, &end);
  if (end == v || *end != '\0' || !std::isfinite(s) || std::fabs(s) > 3600.0) {
    std::fprintf(stderr, "MERIDIAN_CLOCK_OFFSET_S='%s' is not a number of seconds within 3600: ignored\n", v);
    return 0.0;
  }
  std::fprintf(stderr, "MERIDIAN_CLOCK_OFFSET_S: this process's clock reads %+.3f s off (a test's fault)\n",
               s);
  return s;
}

}  // namespace

TaiNs RealClock::now() const {
  static const double offset_s = injected_offset_s();
  const auto since = std::chrono::system_clock::now().time_since_epoch();
  const double unix_s = std::chrono::duration<double>(since).count() + offset_s;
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
