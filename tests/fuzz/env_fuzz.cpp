// Fuzz target: ENV predict vectors and X/Y acquisition messages. Any text either parses into a finite
// predict table or is refused with a PredictFileError naming file and line.
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "astro/env_predict.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const auto env = meridian::astro::parse_env("fuzz.env", text);
    for (const auto& p : meridian::astro::predict_table_from_env(env)) {
      if (!std::isfinite(p.x_rad) || !std::isfinite(p.y_rad) || !std::isfinite(p.range_km)) __builtin_trap();
    }
  } catch (const meridian::astro::PredictFileError& e) {
    if (std::string(e.what()).rfind("fuzz.env:", 0) != 0) __builtin_trap();
  }
  try {
    const auto xy = meridian::astro::parse_xy("fuzz.xy", text);
    for (const auto& p : meridian::astro::predict_table_from_xy(xy)) {
      if (!std::isfinite(p.az_rad) || !std::isfinite(p.el_rad)) __builtin_trap();
    }
  } catch (const meridian::astro::PredictFileError& e) {
    if (std::string(e.what()).rfind("fuzz.xy:", 0) != 0) __builtin_trap();
  }
  return 0;
}

std::vector<std::string> fuzz_seeds() {
  std::string env = "satellite SEED\nspacing_min 1\nutc e_km n_km v_km\n", xy = "spacing_min 2\n";
  const char* times[] = {"2026-06-01T00:00:00Z", "2026-06-01T00:01:00Z", "2026-06-01T00:02:00Z",
                         "2026-06-01T00:03:00Z", "2026-06-01T00:04:00Z", "2026-06-01T00:05:00Z"};
  const char* xtimes[] = {"2026-06-01T00:00:00Z", "2026-06-01T00:02:00Z", "2026-06-01T00:04:00Z",
                          "2026-06-01T00:06:00Z", "2026-06-01T00:08:00Z"};
  for (int i = 0; i < 6; ++i)
    env += std::string(times[i]) + " " + std::to_string(100.0 * i - 250) + " 300.5 " +
           std::to_string(160.9 + i) + "\n";
  for (int i = 0; i < 5; ++i) xy += std::string(xtimes[i]) + " " + std::to_string(-40.0 + 20 * i) + " 3.5\n";
  return {env, xy};
}
