// SGP4 as revised by Vallado, Crawford, Hujsak and Kelso (AIAA 2006-6753), WGS-72 constants, written
// here from the published algorithm. Output: TEME position (km) and velocity (km/s). Pure; thread-safe
// after construction.
#pragma once
#include <array>
#include <cmath>
#include <mutex>

#include "astro/elements.hpp"

namespace meridian::astro {

/// SGP4's error codes, as the revised algorithm defines them, plus the one this build adds.
enum class Sgp4Error : int {
  kNone = 0,
  kMeanElements = 1,  // mean eccentricity >= 1 or < -0.001, or semi-major axis < 0.95 Earth radii
  kMeanMotion = 2,    // mean motion <= 0
  kPertElements = 3,  // perturbed eccentricity outside [0, 1]
  kSemiLatus = 4,     // semi-latus rectum < 0
  kSubOrbital = 5,    // epoch elements are sub-orbital
  kDecayed = 6,       // the satellite has decayed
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
  /// State at tsince minutes from epoch. Safe in the periodic path (no allocation) and from several
  /// threads at once. A resonant (12 h or 24 h) orbit's integration continues from the furthest point
  /// reached so far in the same direction, so its cost per call is flat however far from epoch.
  Sgp4Error propagate(double tsince_min, TemeState& out) const;
  /// 0: no resonance, 1: synchronous (one day), 2: half-day (SDP4's irez).
  int resonance() const { return ds_.irez; }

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

  // SDP4: lunar-solar periodics (dscom/dpper) and resonance (dsinit/dspace) for periods >= 225 min.
  struct Deep {
    double gsto = 0;
    double e3 = 0, ee2 = 0, se2 = 0, se3 = 0, sgh2 = 0, sgh3 = 0, sgh4 = 0, sh2 = 0, sh3 = 0, si2 = 0,
           si3 = 0;
    double sl2 = 0, sl3 = 0, sl4 = 0, xgh2 = 0, xgh3 = 0, xgh4 = 0, xh2 = 0, xh3 = 0, xi2 = 0, xi3 = 0;
    double xl2 = 0, xl3 = 0, xl4 = 0, zmol = 0, zmos = 0;
    int irez = 0;
    double d2201 = 0, d2211 = 0, d3210 = 0, d3222 = 0, d4410 = 0, d4422 = 0, d5220 = 0, d5232 = 0, d5421 = 0,
           d5433 = 0;
    double dedt = 0, didt = 0, dmdt = 0, dnodt = 0, domdt = 0, del1 = 0, del2 = 0, del3 = 0, xfact = 0,
           xlamo = 0;
  };
  Deep ds_{};
  void deep_init(double epoch1950, double eccsq, double xpidot);
  // Long-period lunar-solar periodics at t minutes (zero at epoch by design).
  void dpper(double t, double& ep, double& inclp, double& nodep, double& argpp, double& mp) const;
  // Secular lunar-solar rates and the resonance integration at t minutes.
  void dspace(double t, double& em, double& argpm, double& inclm, double& mm, double& nodem,
              double& nm) const;

  // The resonance integrator's furthest grid point (720-minute steps from epoch), shared by every call.
  // Continuing from it takes exactly the steps a restart from epoch would, so results are the same to the
  // bit; the mutex makes the shared point safe, and the integration itself runs outside it.
  struct Checkpoint {
    double atime = 0.0, xli = 0.0, xni = 0.0;
    bool valid = false;
  };
  class SharedCheckpoint {
   public:
    SharedCheckpoint() = default;
    SharedCheckpoint(const SharedCheckpoint& o) : c_(o.get()) {}
    SharedCheckpoint& operator=(const SharedCheckpoint& o) {
      if (this != &o) set(o.get());
      return *this;
    }
    Checkpoint get() const {
      std::lock_guard lock(mutex_);
      return c_;
    }
    void set(const Checkpoint& c) {
      std::lock_guard lock(mutex_);
      c_ = c;
    }
    /// Keeps `c` when it lies further from epoch than the one kept (or on the other side).
    void offer(const Checkpoint& c) {
      std::lock_guard lock(mutex_);
      if (!c_.valid || c_.atime * c.atime < 0.0 || std::abs(c.atime) > std::abs(c_.atime)) c_ = c;
    }

   private:
    mutable std::mutex mutex_;
    Checkpoint c_;
  };
  mutable SharedCheckpoint checkpoint_;
};

}  // namespace meridian::astro
