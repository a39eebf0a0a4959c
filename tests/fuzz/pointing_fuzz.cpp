// Fuzz target: predict tables into the pointing core. Bytes become rows (az, el as doubles, any bits, and
// the spacing of their stamps); any table is either refused with a reason naming the row, or planned, and
// then every command is finite and inside the mount's software limits, at any time, with any biases.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "config/station.hpp"
#include "pointing_core.hpp"

namespace {
const meridian::pointing::PointingParams& params(int which) {
  static const auto azel = meridian::pointing::PointingParams::from_station(
      meridian::config::load_station(std::string(MERIDIAN_SOURCE_DIR) + "/deploy/stations/sim34_azel.pbtxt")
          .station);
  static const auto xy = meridian::pointing::PointingParams::from_station(
      meridian::config::load_station(std::string(MERIDIAN_SOURCE_DIR) + "/deploy/stations/sim40.pbtxt")
          .station);
  return which ? xy : azel;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 4) return 0;
  const auto& p = params(data[0] & 1);
  meridian::pointing::PointingCore core(p);
  const bool gaps = data[1] & 1;
  std::vector<meridian::pointing::TableRow> rows;
  const meridian::time::TaiNs t0 = 1'800'000'000'000'000'000LL;
  for (std::size_t off = 4, k = 0; off + 16 <= size && rows.size() < 2000; off += 16, ++k) {
    double az = 0, el = 0;
    std::memcpy(&az, data + off, 8);
    std::memcpy(&el, data + off + 8, 8);
    // Mostly plausible angles (wrapped), sometimes the raw bits (NaN, inf, huge).
    if ((data[2] & 3) != 0 && std::isfinite(az) && std::isfinite(el)) {
      az = std::remainder(az, 2 * M_PI);
      el = std::remainder(el, M_PI / 2);
    }
    const auto step = gaps && (k % 7 == 3) ? 1'500'000'000LL : 1'000'000'000LL;
    rows.push_back({rows.empty() ? t0 : rows.back().tai + step, az, el});
  }
  const std::string why = core.load("fuzz", rows, (data[3] & 1) != 0, 0.0);
  if (!why.empty()) {
    if (why.find("fuzz") == std::string::npos) __builtin_trap();
    return 0;
  }
  core.set_time_bias((data[3] >> 1) % 7 - 3.0);
  core.set_position_bias(1e-3 * ((data[3] >> 4) % 5), -1e-3);
  if (data[1] & 2) core.start_scan(t0, 0.001, 0.01);
  for (int i = 0; i < 64; ++i) {
    const auto t = t0 + static_cast<meridian::time::TaiNs>((i - 8) * 0.37e9 * (1 + rows.size() / 64));
    const auto d = core.step(t);
    if (!d.valid) __builtin_trap();
    for (std::size_t a = 0; a < 2; ++a) {
      const auto& ax = d.axis[a];
      if (!std::isfinite(ax.position_rad) || !std::isfinite(ax.velocity_rad_s) ||
          !std::isfinite(ax.accel_rad_s2))
        __builtin_trap();
      if (ax.position_rad < p.mount.limits[a].min_rad - 1e-9 ||
          ax.position_rad > p.mount.limits[a].max_rad + 1e-9)
        __builtin_trap();
    }
  }
  return 0;
}
