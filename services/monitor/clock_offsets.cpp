#include "clock_offsets.hpp"

#include <algorithm>

namespace meridian::monitor {

void ClockOffsets::Window::add(std::int64_t received, std::int64_t d, std::int64_t window) {
  samples.emplace_back(received, d);
  while (!samples.empty() && samples.front().first < received - window) samples.pop_front();
  if (samples.size() > 4096) samples.pop_front();  // a flood of frames: the window stays bounded
}

std::optional<std::int64_t> ClockOffsets::Window::greatest(std::size_t min_samples) const {
  if (samples.size() < min_samples || samples.empty()) return std::nullopt;
  std::int64_t m = samples.front().second;
  for (const auto& [r, d] : samples) m = std::max(m, d);
  return m;
}

void ClockOffsets::host_sample(const std::string& host, std::int64_t stamp_ns, std::int64_t received_ns) {
  if (stamp_ns <= 0) return;  // a writer that does not stamp its host's clock
  hosts_[host].add(received_ns, stamp_ns - received_ns, window_ns_);
}

void ClockOffsets::hardware_sample(std::int64_t stamp_ns, std::int64_t received_ns) {
  if (stamp_ns <= 0) return;
  hardware_.add(received_ns, stamp_ns - received_ns, window_ns_);
}

std::optional<double> ClockOffsets::offset_s(const std::string& host, std::size_t min_samples) const {
  const auto it = hosts_.find(host);
  if (it == hosts_.end()) return std::nullopt;
  const auto h = it->second.greatest(min_samples);
  const auto hw = hardware_.greatest(min_samples);
  if (!h || !hw) return std::nullopt;
  return static_cast<double>(*h - *hw) * 1e-9;
}

std::map<std::string, double> ClockOffsets::offsets(std::size_t min_samples) const {
  std::map<std::string, double> out;
  for (const auto& [host, w] : hosts_)
    if (const auto o = offset_s(host, min_samples)) out[host] = *o;
  return out;
}

}  // namespace meridian::monitor
