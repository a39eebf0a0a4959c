// SGP4 as revised by Vallado, Crawford, Hujsak and Kelso (AIAA 2006-6753), WGS-72 constants, written
// here from the published algorithm. Output: TEME position (km) and velocity (km/s). Pure; thread-safe
// after construction.
#pragma once
#include <array>

#include "astro/elements.hpp"

namespace meridian::astro {

/// SGP4's error codes, as the revised algorithm defines them, plus the one this build adds.
enum class Sgp4Error : int {
  kNone = 0,
  kMeanElements = 1,       // mean eccentricity >= 1 or < -0.001, or semi-major axis < 0.95 Earth radii
  kMeanMotion = 2,         // mean motion <= 0
  kPertElements = 3,       // perturbed eccentricity outside [0, 1]
  kSemiLatus = 4,          // semi-latus rectum < 0
  kSubOrbital = 5,         // epoch elements are sub-orbital
  kDecayed = 6,            // the satellite has decayed
  kDeepSpaceNotBuilt = 7,  // period >= 225 min: SDP4's deep-space terms are not in this build yet
};
const char* sgp4_error_text(Sgp4Error e);

struct TemeState {
  std::array<double, 3> r_km{};
  std::array<double, 3> v_km_s{};
};

class Sgp4 {
 public:
  explicit Sgp4(const ElementSet& elements);
  /// Error found at initialisation (kNone when the element set can be propagated).
  Sgp4Error init_error() const { return init_error_; }
  bool deep_space() const { return deep_; }
  double epoch_jd_utc() const { return epoch_jd_; }
  /// State at tsince minutes from epoch. Safe in the periodic path (no allocation).
  Sgp4Error propagate(double tsince_min, TemeState& out) const;

 private:
  double epoch_jd_ = 0;
  Sgp4Error init_error_ = Sgp4Error::kNone;
  bool deep_ = false;
  bool isimp_ = false;
  // Mean elements (radians, rad/min) and the coefficients sgp4init derives from them.
  double bstar_ = 0, ecco_ = 0, argpo_ = 0, inclo_ = 0, mo_ = 0, no_ = 0, nodeo_ = 0;
  double con41_ = 0, cc1_ = 0, cc4_ = 0, cc5_ = 0, d2_ = 0, d3_ = 0, d4_ = 0, delmo_ = 0, eta_ = 0;
  double argpdot_ = 0, omgcof_ = 0, sinmao_ = 0, t2cof_ = 0, t3cof_ = 0, t4cof_ = 0, t5cof_ = 0;
  double x1mth2_ = 0, x7thm1_ = 0, mdot_ = 0, nodedot_ = 0, xlcof_ = 0, xmcof_ = 0, nodecf_ = 0, aycof_ = 0;
};

}  // namespace meridian::astro
