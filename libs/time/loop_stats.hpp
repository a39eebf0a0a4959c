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
  /// Not for the periodic path (sorts a copy).
  Percentiles summary() const {
    std::vector<double> v(buf_.begin(), buf_.begin() + static_cast<std::ptrdiff_t>(count()));
    Percentiles p;
    p.count = v.size();
    if (v.empty()) return p;
    std::sort(v.begin(), v.end());
    auto at = [&](double q) {
      return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5))];
    };
    p.p50 = at(0.5);
    p.p99 = at(0.99);
    p.max = v.back();
    double s = 0;
    for (double x : v) s += x;
    p.mean = s / static_cast<double>(v.size());
    return p;
  }
  /// {"count":..,"p50_s":..,"p99_s":..,"max_s":..,"mean_s":..}
  std::string json() const {
    const auto p = summary();
    return "{\"count\":" + std::to_string(p.count) + ",\"p50_s\":" + std::to_string(p.p50) +
           ",\"p99_s\":" + std::to_string(p.p99) + ",\"max_s\":" + std::to_string(p.max) +
           ",\"mean_s\":" + std::to_string(p.mean) + "}";
  }

 private:
  std::vector<double> buf_;
  std::size_t next_ = 0;
};

}  // namespace meridian::time
