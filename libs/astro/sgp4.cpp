// SGP4 (near-Earth). Equations and their order follow the revised algorithm (AIAA 2006-6753) so that the
// published verification output is reproduced to the millimetre.
#include "astro/sgp4.hpp"

#include <cmath>

namespace meridian::astro {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kTwoPi = 2.0 * kPi;
constexpr double kDeg = kPi / 180.0;
// WGS-72, as SGP4 is defined with.
constexpr double kMu = 398600.8;  // km^3/s^2
constexpr double kRe = 6378.135;  // km
constexpr double kJ2 = 0.001082616;
constexpr double kJ3 = -0.00000253881;
constexpr double kJ4 = -0.00000165597;
constexpr double kJ3oJ2 = kJ3 / kJ2;
constexpr double kX2o3 = 2.0 / 3.0;
const double kXke = 60.0 / std::sqrt(kRe * kRe * kRe / kMu);  // sqrt(mu) in Earth radii^1.5 per minute
const double kVkmPerSec = kRe * kXke / 60.0;
}  // namespace

const char* sgp4_error_text(Sgp4Error e) {
  switch (e) {
    case Sgp4Error::kNone:
      return "ok";
    case Sgp4Error::kMeanElements:
      return "mean elements: eccentricity >= 1 or < -0.001, or semi-major axis < 0.95 Earth radii";
    case Sgp4Error::kMeanMotion:
      return "mean motion <= 0";
    case Sgp4Error::kPertElements:
      return "perturbed eccentricity outside [0, 1]";
    case Sgp4Error::kSemiLatus:
      return "semi-latus rectum < 0";
    case Sgp4Error::kSubOrbital:
      return "epoch elements are sub-orbital";
    case Sgp4Error::kDecayed:
      return "satellite has decayed";
    case Sgp4Error::kDeepSpaceNotBuilt:
      return "deep-space orbit (period >= 225 min): SDP4 terms not in this build";
  }
  return "unknown";
}

Sgp4::Sgp4(const ElementSet& e) {
  epoch_jd_ = e.epoch_jd_utc;
  bstar_ = e.bstar;
  ecco_ = e.eccentricity;
  argpo_ = e.arg_perigee_deg * kDeg;
  inclo_ = e.inclination_deg * kDeg;
  mo_ = e.mean_anomaly_deg * kDeg;
  nodeo_ = e.raan_deg * kDeg;
  no_ = e.mean_motion_rev_day / (1440.0 / kTwoPi);  // rev/day -> rad/min (Kozai)

  // Recover the Brouwer mean motion and semi-major axis from the Kozai mean motion.
  const double eccsq = ecco_ * ecco_;
  const double omeosq = 1.0 - eccsq;
  const double rteosq = std::sqrt(omeosq);
  const double cosio = std::cos(inclo_);
  const double cosio2 = cosio * cosio;
  const double ak = std::pow(kXke / no_, kX2o3);
  const double d1 = 0.75 * kJ2 * (3.0 * cosio2 - 1.0) / (rteosq * omeosq);
  double del = d1 / (ak * ak);
  const double adel = ak * (1.0 - del * del - del * (1.0 / 3.0 + 134.0 * del * del / 81.0));
  del = d1 / (adel * adel);
  no_ = no_ / (1.0 + del);
  const double ao = std::pow(kXke / no_, kX2o3);
  const double sinio = std::sin(inclo_);
  const double po = ao * omeosq;
  const double con42 = 1.0 - 5.0 * cosio2;
  con41_ = -con42 - cosio2 - cosio2;
  const double posq = po * po;
  const double rp = ao * (1.0 - ecco_);

  if (rp < 1.0) init_error_ = Sgp4Error::kSubOrbital;
  if (kTwoPi / no_ >= 225.0) {
    deep_ = true;
    init_error_ = Sgp4Error::kDeepSpaceNotBuilt;
    return;
  }

  isimp_ = rp < (220.0 / kRe + 1.0);
  // Atmosphere: s and q0 - s to the fourth, altered for perigees below 156 km.
  double sfour = 78.0 / kRe + 1.0;
  double qzms24 = std::pow((120.0 - 78.0) / kRe, 4);
  const double perige = (rp - 1.0) * kRe;
  if (perige < 156.0) {
    sfour = perige < 98.0 ? 20.0 : perige - 78.0;
    qzms24 = std::pow((120.0 - sfour) / kRe, 4);
    sfour = sfour / kRe + 1.0;
  }
  const double pinvsq = 1.0 / posq;
  const double tsi = 1.0 / (ao - sfour);
  eta_ = ao * ecco_ * tsi;
  const double etasq = eta_ * eta_;
  const double eeta = ecco_ * eta_;
  const double psisq = std::abs(1.0 - etasq);
  const double tsi2 = tsi * tsi;
  const double coef = qzms24 * tsi2 * tsi2;
  const double coef1 = coef / std::pow(psisq, 3.5);
  const double cc2 = coef1 * no_ *
                     (ao * (1.0 + 1.5 * etasq + eeta * (4.0 + etasq)) +
                      0.375 * kJ2 * tsi / psisq * con41_ * (8.0 + 3.0 * etasq * (8.0 + etasq)));
  cc1_ = bstar_ * cc2;
  const double cc3 = ecco_ > 1.0e-4 ? -2.0 * coef * tsi * kJ3oJ2 * no_ * sinio / ecco_ : 0.0;
  x1mth2_ = 1.0 - cosio2;
  cc4_ = 2.0 * no_ * coef1 * ao * omeosq *
         (eta_ * (2.0 + 0.5 * etasq) + ecco_ * (0.5 + 2.0 * etasq) -
          kJ2 * tsi / (ao * psisq) *
              (-3.0 * con41_ * (1.0 - 2.0 * eeta + etasq * (1.5 - 0.5 * eeta)) +
               0.75 * x1mth2_ * (2.0 * etasq - eeta * (1.0 + etasq)) * std::cos(2.0 * argpo_)));
  cc5_ = 2.0 * coef1 * ao * omeosq * (1.0 + 2.75 * (etasq + eeta) + eeta * etasq);
  const double cosio4 = cosio2 * cosio2;
  const double temp1 = 1.5 * kJ2 * pinvsq * no_;
  const double temp2 = 0.5 * temp1 * kJ2 * pinvsq;
  const double temp3 = -0.46875 * kJ4 * pinvsq * pinvsq * no_;
  mdot_ =
      no_ + 0.5 * temp1 * rteosq * con41_ + 0.0625 * temp2 * rteosq * (13.0 - 78.0 * cosio2 + 137.0 * cosio4);
  argpdot_ = -0.5 * temp1 * con42 + 0.0625 * temp2 * (7.0 - 114.0 * cosio2 + 395.0 * cosio4) +
             temp3 * (3.0 - 36.0 * cosio2 + 49.0 * cosio4);
  const double xhdot1 = -temp1 * cosio;
  nodedot_ = xhdot1 + (0.5 * temp2 * (4.0 - 19.0 * cosio2) + 2.0 * temp3 * (3.0 - 7.0 * cosio2)) * cosio;
  omgcof_ = bstar_ * cc3 * std::cos(argpo_);
  xmcof_ = ecco_ > 1.0e-4 ? -kX2o3 * coef * bstar_ / eeta : 0.0;
  nodecf_ = 3.5 * omeosq * xhdot1 * cc1_;
  t2cof_ = 1.5 * cc1_;
  // Guard the division at 180 deg inclination as the revision does.
  const double one_plus_cos = std::abs(cosio + 1.0) > 1.5e-12 ? 1.0 + cosio : 1.0 + std::cos(kPi - 1.0e-9);
  xlcof_ = -0.25 * kJ3oJ2 * sinio * (3.0 + 5.0 * cosio) / one_plus_cos;
  aycof_ = -0.5 * kJ3oJ2 * sinio;
  const double tmp = 1.0 + eta_ * std::cos(mo_);
  delmo_ = tmp * tmp * tmp;
  sinmao_ = std::sin(mo_);
  x7thm1_ = 7.0 * cosio2 - 1.0;
  if (!isimp_) {
    const double cc1sq = cc1_ * cc1_;
    d2_ = 4.0 * ao * tsi * cc1sq;
    const double temp = d2_ * tsi * cc1_ / 3.0;
    d3_ = (17.0 * ao + sfour) * temp;
    d4_ = 0.5 * temp * ao * tsi * (221.0 * ao + 31.0 * sfour) * cc1_;
    t3cof_ = d2_ + 2.0 * cc1sq;
    t4cof_ = 0.25 * (3.0 * d3_ + cc1_ * (12.0 * d2_ + 10.0 * cc1sq));
    t5cof_ = 0.2 * (3.0 * d4_ + 12.0 * cc1_ * d3_ + 6.0 * d2_ * d2_ + 15.0 * cc1sq * (2.0 * d2_ + cc1sq));
  }
  if (init_error_ == Sgp4Error::kNone) {
    TemeState s;
    init_error_ = propagate(0.0, s);
  }
}

Sgp4Error Sgp4::propagate(double t, TemeState& out) const {
  if (deep_) return Sgp4Error::kDeepSpaceNotBuilt;
  Sgp4Error err = Sgp4Error::kNone;
  // Secular gravity and atmospheric drag.
  const double xmdf = mo_ + mdot_ * t;
  const double argpdf = argpo_ + argpdot_ * t;
  const double nodedf = nodeo_ + nodedot_ * t;
  double argpm = argpdf;
  double mm = xmdf;
  const double t2 = t * t;
  double nodem = nodedf + nodecf_ * t2;
  double tempa = 1.0 - cc1_ * t;
  double tempe = bstar_ * cc4_ * t;
  double templ = t2cof_ * t2;
  if (!isimp_) {
    const double delomg = omgcof_ * t;
    const double tmp = 1.0 + eta_ * std::cos(xmdf);
    const double delm = xmcof_ * (tmp * tmp * tmp - delmo_);
    const double temp = delomg + delm;
    mm = xmdf + temp;
    argpm = argpdf - temp;
    const double t3 = t2 * t, t4 = t3 * t;
    tempa = tempa - d2_ * t2 - d3_ * t3 - d4_ * t4;
    tempe = tempe + bstar_ * cc5_ * (std::sin(mm) - sinmao_);
    templ = templ + t3cof_ * t3 + t4 * (t4cof_ + t * t5cof_);
  }
  double nm = no_;
  double em = ecco_;
  const double inclm = inclo_;
  if (nm <= 0.0) return Sgp4Error::kMeanMotion;
  const double am = std::pow(kXke / nm, kX2o3) * tempa * tempa;
  nm = kXke / std::pow(am, 1.5);
  em = em - tempe;
  if (em >= 1.0 || em < -0.001 || am < 0.95) return Sgp4Error::kMeanElements;
  if (em < 0.0) em = 1.0e-6;
  mm += no_ * templ;
  double xlm = mm + argpm + nodem;
  nodem = std::fmod(nodem, kTwoPi);
  argpm = std::fmod(argpm, kTwoPi);
  xlm = std::fmod(xlm, kTwoPi);
  mm = std::fmod(xlm - argpm - nodem, kTwoPi);
  const double sinip = std::sin(inclm), cosip = std::cos(inclm);
  // Long-period periodics.
  const double ep = em, xincp = inclm, argpp = argpm, nodep = nodem, mp = mm;
  const double axnl = ep * std::cos(argpp);
  double temp = 1.0 / (am * (1.0 - ep * ep));
  const double aynl = ep * std::sin(argpp) + temp * aycof_;
  const double xl = mp + argpp + nodep + temp * xlcof_ * axnl;
  // Kepler's equation, with the revision's bounded corrections.
  const double u = std::fmod(xl - nodep, kTwoPi);
  double eo1 = u, tem5 = 9999.9, sineo1 = 0, coseo1 = 0;
  for (int ktr = 1; std::abs(tem5) >= 1.0e-12 && ktr <= 10; ++ktr) {
    sineo1 = std::sin(eo1);
    coseo1 = std::cos(eo1);
    tem5 = 1.0 - coseo1 * axnl - sineo1 * aynl;
    tem5 = (u - aynl * coseo1 + axnl * sineo1 - eo1) / tem5;
    if (std::abs(tem5) >= 0.95) tem5 = tem5 > 0.0 ? 0.95 : -0.95;
    eo1 += tem5;
  }
  // Short-period preliminaries.
  const double ecose = axnl * coseo1 + aynl * sineo1;
  const double esine = axnl * sineo1 - aynl * coseo1;
  const double el2 = axnl * axnl + aynl * aynl;
  const double pl = am * (1.0 - el2);
  if (pl < 0.0) return Sgp4Error::kSemiLatus;
  const double rl = am * (1.0 - ecose);
  const double rdotl = std::sqrt(am) * esine / rl;
  const double rvdotl = std::sqrt(pl) / rl;
  const double betal = std::sqrt(1.0 - el2);
  temp = esine / (1.0 + betal);
  const double sinu = am / rl * (sineo1 - aynl - axnl * temp);
  const double cosu = am / rl * (coseo1 - axnl + aynl * temp);
  double su = std::atan2(sinu, cosu);
  const double sin2u = (cosu + cosu) * sinu;
  const double cos2u = 1.0 - 2.0 * sinu * sinu;
  temp = 1.0 / pl;
  const double temp1 = 0.5 * kJ2 * temp;
  const double temp2 = temp1 * temp;
  // Short-period periodics.
  const double mrt = rl * (1.0 - 1.5 * temp2 * betal * con41_) + 0.5 * temp1 * x1mth2_ * cos2u;
  su = su - 0.25 * temp2 * x7thm1_ * sin2u;
  const double xnode = nodep + 1.5 * temp2 * cosip * sin2u;
  const double xinc = xincp + 1.5 * temp2 * cosip * sinip * cos2u;
  const double mvt = rdotl - nm * temp1 * x1mth2_ * sin2u / kXke;
  const double rvdot = rvdotl + nm * temp1 * (x1mth2_ * cos2u + 1.5 * con41_) / kXke;
  // Orientation.
  const double sinsu = std::sin(su), cossu = std::cos(su);
  const double snod = std::sin(xnode), cnod = std::cos(xnode);
  const double sini = std::sin(xinc), cosi = std::cos(xinc);
  const double xmx = -snod * cosi, xmy = cnod * cosi;
  const double ux = xmx * sinsu + cnod * cossu, uy = xmy * sinsu + snod * cossu, uz = sini * sinsu;
  const double vx = xmx * cossu - cnod * sinsu, vy = xmy * cossu - snod * sinsu, vz = sini * cossu;
  out.r_km = {mrt * ux * kRe, mrt * uy * kRe, mrt * uz * kRe};
  out.v_km_s = {(mvt * ux + rvdot * vx) * kVkmPerSec, (mvt * uy + rvdot * vy) * kVkmPerSec,
                (mvt * uz + rvdot * vz) * kVkmPerSec};
  if (mrt < 1.0) err = Sgp4Error::kDecayed;
  return err;
}

}  // namespace meridian::astro
