// The predict service's pure core: a target request resolved into a Target (element sets parsed, SGP4
// initialised), which gives look angles at any time, passes over a mask, and the 1 s predict table the
// service publishes. meridianctl predict uses the same Target. No DDS, no clocks.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "astro/circular_orbit.hpp"
#include "astro/env_predict.hpp"
#include "astro/sky.hpp"
#include "astro/topocentric.hpp"
#include "time/tai.hpp"

namespace meridian::predict {

/// Mirrors meridian::msg::TargetKind (idl/predict.idl); the service static_asserts the values.
enum class TargetKind : int {
  kTle = 0,
  kOmm = 1,
  kEnv = 2,
  kStar = 3,
  kSun = 4,
  kMoon = 5,
  kFixedAzEl = 6,
  kFixedXy = 7,
  kCircular = 8,
  kXy = 9  // the 1972 report's X/Y acquisition message (USB antennas): angles only, no range
};

struct Request {
  TargetKind kind = TargetKind::kTle;
  std::string name;
  std::string source = "request";  // how parser errors name the text ("request", or a file path)
  std::string text;                // file content for TLE, OMM, ENV, X/Y
  long norad = 0;
  double ra_rad = 0, dec_rad = 0;              // kStar: ICRS
  double pm_ra_rad_yr = 0, pm_dec_rad_yr = 0;  // kStar: proper motion (dRA/dt, not mu_alpha cos dec)
  double fixed1_rad = 0, fixed2_rad = 0;       // az/el or X/Y of a fixed position
  meridian::astro::CircularOrbit circular{};   // kCircular
  meridian::time::TaiNs from = 0, to = 0;  // to == 0: the next pass after `from` (within a day), AOS to LOS
  // ENV: how the vectors are interpolated. ENV and X/Y: the beam the interpolation's error is judged
  // against (its half-power width, rad; 0: not judged). An error above a tenth of it is a warning. An X/Y
  // message carries angles only, so it is always interpolated as angles.
  meridian::astro::EnvInterpolation env_interpolation = meridian::astro::EnvInterpolation::kVector;
  double beamwidth_rad = 0;
};

enum class LookStatus : std::uint8_t {
  kOk = 0,
  kDecayed = 1,  // SGP4 gave a point but the satellite has decayed
  kFailed = 2,   // no point: the reason says why
};

/// A resolved target. Not for the periodic path (SGP4 and ERFA per call).
class Target {
 public:
  /// Parses and checks the request's target (not its span). Returns "" or why not (parser errors name
  /// the source, line and field).
  static std::string resolve(const Request& request, const meridian::astro::GeodeticSite& site,
                             const meridian::astro::Weather& weather, Target& out);
  Target();
  ~Target();
  Target(Target&&) noexcept;
  Target& operator=(Target&&) noexcept;

  const std::string& name() const;
  TargetKind kind() const;
  /// Satellites, ENV vectors, the Sun, the Moon and circular orbits have a range; stars, fixed positions
  /// and X/Y messages do not.
  bool has_range() const;
  /// Where the target is seen from the site at `t` (the Sun's and the Moon's range rate from the
  /// neighbouring half-seconds). ENV and X/Y targets are tables: their rows only.
  LookStatus look(meridian::time::TaiNs t, meridian::astro::PredictPoint& p, std::string& why) const;
  /// Passes above the mask over [from, to] (crossings to 1 ms); ENV and X/Y: the one pass a table holds.
  std::vector<meridian::astro::Pass> passes(meridian::time::TaiNs from, meridian::time::TaiNs to,
                                            double mask_rad) const;
  /// ENV and X/Y only: the message's own rows, interpolated to 1 s.
  const std::vector<meridian::astro::PredictPoint>& env_rows() const;
  /// ENV and X/Y only: the interpolation's estimated error (rad) and, when it is too coarse for the beam,
  /// why.
  double interpolation_error_rad() const;
  const std::string& warning() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct Table {
  std::string target;
  std::vector<meridian::astro::PredictPoint> rows;
  std::string
      warning;  // accepted, but the operator should know (an ENV or X/Y spacing too coarse for the beam)
};

constexpr long kMaxRows = 20001;

/// Builds the table at 1 s over [from, to] (to == 0: the next pass above the mask within a day). Returns
/// "" and fills `out` (emptied first, its buffers kept), or the reason. A table must cover the span asked for
/// (ENV vectors and X/Y messages carry their own) and, when `now` is known (station time, 0: unknown), reach
/// beyond it: a table wholly in the past is refused. Not for the periodic path.
std::string build_table(const Request& request, const meridian::astro::GeodeticSite& site, Table& out,
                        const meridian::astro::Weather& weather = {}, double mask_rad = 0.0,
                        meridian::time::TaiNs now = 0);

}  // namespace meridian::predict
