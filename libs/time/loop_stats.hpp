// Loop statistics: samples of a duration kept in a buffer sized at start-up, summarised as percentiles.
#pragma once
#include <algorithm>
#include <cstddef>
#include <string>
#include <vector>

namespace meridian::time {

struct Percentiles {
  std::size_t count = 0;
  double p50 = 0, p99 = 0, max = 0, mean = 0;
};

class DurationSamples {
 public:
  /// capacity: samples kept; later ones overwrite the oldest. Allocates here only.
  explicit DurationSamples(std::size_t capacity = 100000) : buf_(capacity) {}
  /// Safe in the periodic path.
  void add(double seconds) {
    if (buf_.empty()) return;
    buf_[next_ % buf_.size()] = seconds;
    ++next_;
  }
  std::size_t count() const { return std::min(next_, buf_.size()); }
  /// Percentiles of the samples kept, worked out in `scratch`. A scratch whose capacity is this buffer's
  /// is not reallocated, so a caller that keeps one (LoopStats) allocates nothing here: O(count()), about
  /// once a second in the periodic path.
  Percentiles summary(std::vector<double>& scratch) const {
    const auto n = count();
    scratch.assign(buf_.begin(), buf_.begin() + static_cast<std::ptrdiff_t>(n));
    Percentiles p;
    p.count = n;
    if (n == 0) return p;
    double s = 0;
    for (double x : scratch) s += x;
    p.mean = s / static_cast<double>(n);
    auto rank = [&](double q) {
      return std::min(n - 1, static_cast<std::size_t>(q * static_cast<double>(n - 1) + 0.5));
    };
    const auto at50 = scratch.begin() + static_cast<std::ptrdiff_t>(rank(0.5));
    const auto at99 = scratch.begin() + static_cast<std::ptrdiff_t>(rank(0.99));
    // Order statistics by selection: after the first, everything from at50 on is at least *at50, so the
    // 99th is found among those.
    std::nth_element(scratch.begin(), at50, scratch.end());
    p.p50 = *at50;  // before the second selection reorders from at50 on
    std::nth_element(at50, at99, scratch.end());
    p.p99 = *at99;
    p.max = *std::max_element(at99, scratch.end());
    return p;
  }
  /// The same in a scratch of its own, which it allocates: for tools and the end of a run.
  Percentiles summary() const {
    std::vector<double> scratch;
    return summary(scratch);
  }
  std::size_t capacity() const { return buf_.size(); }
  /// {"count":..,"p50_s":..,"p99_s":..,"max_s":..,"mean_s":..}
  std::string json() const { return json(summary()); }
  static std::string json(const Percentiles& p) {
    return "{\"count\":" + std::to_string(p.count) + ",\"p50_s\":" + std::to_string(p.p50) +
           ",\"p99_s\":" + std::to_string(p.p99) + ",\"max_s\":" + std::to_string(p.max) +
           ",\"mean_s\":" + std::to_string(p.mean) + "}";
  }

 private:
  std::vector<double> buf_;
  std::size_t next_ = 0;
};

}  // namespace meridian::time
