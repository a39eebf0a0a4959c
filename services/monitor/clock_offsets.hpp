// Each host's clock against the hardware's: from stamps and arrival times on the monitor's own clock.
// A sample stamped at s by a clock off by o and received at r after a latency l gives s - r = o - l (all on
// the monitor's clock's scale); the greatest of these over a window is o less the window's least latency, so
// the difference of two hosts' greatest values is their clocks' offset to within the difference of their
// least latencies (well under a millisecond on a station LAN). Real time only: lockstep stamps are the
// sim's clock.
#pragma once
#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <string>

namespace meridian::monitor {

class ClockOffsets {
 public:
  /// `window_s`: how far back the greatest value looks (older samples are forgotten).
  explicit ClockOffsets(double window_s = 10.0) : window_ns_(static_cast<std::int64_t>(window_s * 1e9)) {}
  /// A sample from `host` stamped `stamp_ns` by its clock, received at `received_ns` (the monitor's clock).
  void host_sample(const std::string& host, std::int64_t stamp_ns, std::int64_t received_ns);
  /// A hardware frame stamped `stamp_ns`, received at `received_ns`.
  void hardware_sample(std::int64_t stamp_ns, std::int64_t received_ns);
  /// The host's clock minus the hardware's, seconds; none until both have at least `min_samples` in the
  /// window.
  std::optional<double> offset_s(const std::string& host, std::size_t min_samples = 4) const;
  /// Every host heard within the window.
  std::map<std::string, double> offsets(std::size_t min_samples = 4) const;

 private:
  struct Window {
    std::deque<std::pair<std::int64_t, std::int64_t>> samples;  // (received, stamp - received)
    void add(std::int64_t received, std::int64_t d, std::int64_t window);
    std::optional<std::int64_t> greatest(std::size_t min_samples) const;
  };
  std::int64_t window_ns_;
  Window hardware_;
  std::map<std::string, Window> hosts_;
};

}  // namespace meridian::monitor
