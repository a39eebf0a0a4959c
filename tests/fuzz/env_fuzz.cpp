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
