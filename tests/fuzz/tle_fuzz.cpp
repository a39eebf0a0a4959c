// Fuzz target: TLE and OMM (CSV and XML). Any text parses or is refused with an ElementsError naming the
// file; parsed elements are within their documented ranges.
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "astro/elements.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  for (const bool strict : {true, false}) {
    try {
      for (const auto& e : meridian::astro::parse_tle("fuzz.tle", text, {strict, !strict})) {
        if (!(e.eccentricity >= 0 && e.eccentricity < 1) || !(e.mean_motion_rev_day > 0) ||
            !std::isfinite(e.bstar))
          __builtin_trap();
      }
    } catch (const meridian::astro::ElementsError& err) {
      if (std::string(err.what()).rfind("fuzz.tle:", 0) != 0) __builtin_trap();
    }
  }
  try {
    for (const auto& e : meridian::astro::parse_omm("fuzz.omm", text)) {
      if (!(e.eccentricity >= 0 && e.eccentricity < 1) || !std::isfinite(e.epoch_jd_utc)) __builtin_trap();
    }
  } catch (const meridian::astro::ElementsError& err) {
    if (std::string(err.what()).rfind("fuzz.omm:", 0) != 0) __builtin_trap();
  }
  return 0;
}
