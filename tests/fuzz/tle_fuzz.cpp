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

std::vector<std::string> fuzz_seeds() {
  return {
      "ISS (ZARYA)\n1 25544U 98067A   08264.51782528 -.00002182  00000-0 -11606-4 0  2927\n"
      "2 25544  51.6416 247.4627 0006703 130.5360 325.0288 15.72125391563537\n",
      "OBJECT_NAME,EPOCH,MEAN_MOTION,ECCENTRICITY,INCLINATION,RA_OF_ASC_NODE,ARG_OF_PERICENTER,MEAN_ANOMALY,"
      "NORAD_CAT_ID,BSTAR\n"
      "X,2008-09-20T12:25:40.104192,15.72125391,.0006703,51.6416,247.4627,130.5360,325.0288,25544,-.11606E-"
      "4\n",
      "<segment><EPOCH>2008-09-20T12:25:40</EPOCH><MEAN_MOTION>15.7</MEAN_MOTION><ECCENTRICITY>.0006</"
      "ECCENTRICITY>"
      "<INCLINATION>51.6</INCLINATION><RA_OF_ASC_NODE>247.4</RA_OF_ASC_NODE><ARG_OF_PERICENTER>130.5</"
      "ARG_OF_PERICENTER>"
      "<MEAN_ANOMALY>325.0</MEAN_ANOMALY><NORAD_CAT_ID>25544</NORAD_CAT_ID></segment>"};
}
