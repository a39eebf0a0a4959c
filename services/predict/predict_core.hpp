// The predict service's pure core: a target request in, a 1 s predict table or the reason it cannot be
// made out. No DDS, no clocks.
#pragma once
#include <string>
#include <vector>

#include "astro/circular_orbit.hpp"
#include "astro/env_predict.hpp"
#include "astro/sky.hpp"
#include "astro/topocentric.hpp"
#include "time/tai.hpp"

namespace meridian::predict {

enum class TargetKind : int {
  kTle = 0,
  kOmm = 1,
  kEnv = 2,
  kStar = 3,
  kSun = 4,
  kMoon = 5,
  kFixedAzEl = 6,
  kFixedXy = 7,
  kCircular = 8
};

struct Request {
  TargetKind kind = TargetKind::kTle;
  std::string name;
  std::string text;  // file content for TLE, OMM, ENV
  long norad = 0;
  double ra_rad = 0, dec_rad = 0;
  double fixed1_rad = 0, fixed2_rad = 0;      // az/el or X/Y of a fixed position
  meridian::astro::CircularOrbit circular{};  // kCircular
  meridian::time::TaiNs from = 0, to = 0;  // to == 0: the next pass after `from` (within a day), AOS to LOS
};

struct Table {
  std::string target;
  std::vector<meridian::astro::PredictPoint> rows;
};

constexpr long kMaxRows = 20001;

/// Builds the table at 1 s over [from, to]. Returns "" and fills `out`, or the reason (parser errors name
/// the line and field). Not for the periodic path.
std::string build_table(const Request& request, const meridian::astro::GeodeticSite& site, Table& out,
                        const meridian::astro::Weather& weather = {}, double mask_rad = 0.0);

}  // namespace meridian::predict
