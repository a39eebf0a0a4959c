// SGP4 and its deep-space part SDP4 ("improved" operation mode). Equations and their order follow the
// revised algorithm (AIAA 2006-6753) so that the published verification output is reproduced to the
// millimetre. The resonance integrator continues from the furthest 720-minute grid point reached (as the
// published code does with its satrec), kept behind a mutex so that propagate() stays const and
// thread-safe; the steps are the same as from epoch, so the results are too.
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
  if (kTwoPi / no_ >= 225.0) {
    deep_ = true;
    isimp_ = true;
    deep_init(epoch_jd_ - 2433281.5, eccsq, argpdot_ + nodedot_);
  }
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
  // A sub-orbital perigee at epoch is reported but does not stop propagation (the revision carries on
  // until the orbit decays); any other error at epoch does.
  if (init_error_ == Sgp4Error::kNone || init_error_ == Sgp4Error::kSubOrbital) {
    TemeState s;
    const Sgp4Error at_epoch = propagate(0.0, s);
    if (at_epoch != Sgp4Error::kNone) init_error_ = at_epoch;
  }
}

Sgp4Error Sgp4::propagate(double t, TemeState& out) const {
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
  double inclm = inclo_;
  if (deep_) dspace(t, em, argpm, inclm, mm, nodem, nm);
  if (nm <= 0.0) return Sgp4Error::kMeanMotion;
  const double am = std::pow(kXke / nm, kX2o3) * tempa * tempa;
  nm = kXke / std::pow(am, 1.5);
  em = em - tempe;
  if (em >= 1.0 || em < -0.001 || am < 0.95) return Sgp4Error::kMeanElements;
  if (em < 1.0e-6) em = 1.0e-6;  // the revision's tolerance against a divide by zero
  mm += no_ * templ;
  double xlm = mm + argpm + nodem;
  nodem = std::fmod(nodem, kTwoPi);
  argpm = std::fmod(argpm, kTwoPi);
  xlm = std::fmod(xlm, kTwoPi);
  mm = std::fmod(xlm - argpm - nodem, kTwoPi);
  // Lunar-solar periodics (deep space).
  double ep = em, xincp = inclm, argpp = argpm, nodep = nodem, mp = mm;
  double aycof = aycof_, xlcof = xlcof_, con41 = con41_, x1mth2 = x1mth2_, x7thm1 = x7thm1_;
  if (deep_) {
    dpper(t, ep, xincp, nodep, argpp, mp);
    if (xincp < 0.0) {
      xincp = -xincp;
      nodep += kPi;
      argpp -= kPi;
    }
    if (ep < 0.0 || ep > 1.0) return Sgp4Error::kPertElements;
  }
  const double sinip = std::sin(xincp), cosip = std::cos(xincp);
  if (deep_) {
    aycof = -0.5 * kJ3oJ2 * sinip;
    const double one_plus_cos = std::abs(cosip + 1.0) > 1.5e-12 ? 1.0 + cosip : 1.0 + std::cos(kPi - 1.0e-9);
    xlcof = -0.25 * kJ3oJ2 * sinip * (3.0 + 5.0 * cosip) / one_plus_cos;
  }
  // Long-period periodics.
  const double axnl = ep * std::cos(argpp);
  double temp = 1.0 / (am * (1.0 - ep * ep));
  const double aynl = ep * std::sin(argpp) + temp * aycof;
  const double xl = mp + argpp + nodep + temp * xlcof * axnl;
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
  if (deep_) {
    const double cosisq = cosip * cosip;
    con41 = 3.0 * cosisq - 1.0;
    x1mth2 = 1.0 - cosisq;
    x7thm1 = 7.0 * cosisq - 1.0;
  }
  const double mrt = rl * (1.0 - 1.5 * temp2 * betal * con41) + 0.5 * temp1 * x1mth2 * cos2u;
  su = su - 0.25 * temp2 * x7thm1 * sin2u;
  const double xnode = nodep + 1.5 * temp2 * cosip * sin2u;
  const double xinc = xincp + 1.5 * temp2 * cosip * sinip * cos2u;
  const double mvt = rdotl - nm * temp1 * x1mth2 * sin2u / kXke;
  const double rvdot = rvdotl + nm * temp1 * (x1mth2 * cos2u + 1.5 * con41) / kXke;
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

namespace {
// Greenwich mean sidereal time (IAU 1982) of a UT1 Julian date, as SGP4 uses it. Radians in [0, 2 pi).
double gstime(double jdut1) {
  const double tut1 = (jdut1 - 2451545.0) / 36525.0;
  double temp = -6.2e-6 * tut1 * tut1 * tut1 + 0.093104 * tut1 * tut1 +
                (876600.0 * 3600 + 8640184.812866) * tut1 + 67310.54841;
  temp = std::fmod(temp * kDeg / 240.0, kTwoPi);
  return temp < 0.0 ? temp + kTwoPi : temp;
}
constexpr double kZns = 1.19459e-5, kZes = 0.01675, kZnl = 1.5835218e-4, kZel = 0.05490;
constexpr double kRptim = 4.37526908801129966e-3;  // Earth rotation, rad/min
}  // namespace

void Sgp4::deep_init(double epoch, double eccsq, double xpidot) {
  Deep& d = ds_;
  d.gsto = gstime(epoch + 2433281.5);
  // --- dscom: lunar and solar terms common to the secular and periodic parts (tc = 0).
  constexpr double c1ss = 2.9864797e-6, c1l = 4.7968065e-7, zsinis = 0.39785416, zcosis = 0.91744867;
  constexpr double zcosgs = 0.1945905, zsings = -0.98088458;
  const double nm = no_, em = ecco_;
  const double snodm = std::sin(nodeo_), cnodm = std::cos(nodeo_);
  const double sinomm = std::sin(argpo_), cosomm = std::cos(argpo_);
  const double sinim = std::sin(inclo_), cosim = std::cos(inclo_);
  double emsq = em * em;
  const double betasq = 1.0 - emsq;
  const double rtemsq = std::sqrt(betasq);
  const double day = epoch + 18261.5;
  const double xnodce = std::fmod(4.5236020 - 9.2422029e-4 * day, kTwoPi);
  const double stem = std::sin(xnodce), ctem = std::cos(xnodce);
  const double zcosil = 0.91375164 - 0.03568096 * ctem;
  const double zsinil = std::sqrt(1.0 - zcosil * zcosil);
  const double zsinhl = 0.089683511 * stem / zsinil;
  const double zcoshl = std::sqrt(1.0 - zsinhl * zsinhl);
  const double gam = 5.8351514 + 0.0019443680 * day;
  double zx = 0.39785416 * stem / zsinil;
  const double zy = zcoshl * ctem + 0.91744867 * zsinhl * stem;
  zx = std::atan2(zx, zy);
  zx = gam + zx - xnodce;
  const double zcosgl = std::cos(zx), zsingl = std::sin(zx);
  double zcosg = zcosgs, zsing = zsings, zcosi = zcosis, zsini = zsinis, zcosh = cnodm, zsinh = snodm,
         cc = c1ss;
  const double xnoi = 1.0 / nm;
  // Index 0: the sun, 1: the moon.
  double s1[2], s2[2], s3[2], s4[2], s5[2], s6[2], s7[2];
  double z1[2], z2[2], z3[2], z11[2], z12[2], z13[2], z21[2], z22[2], z23[2], z31[2], z32[2], z33[2];
  for (int k = 0; k < 2; ++k) {
    const double a1 = zcosg * zcosh + zsing * zcosi * zsinh;
    const double a3 = -zsing * zcosh + zcosg * zcosi * zsinh;
    const double a7 = -zcosg * zsinh + zsing * zcosi * zcosh;
    const double a8 = zsing * zsini;
    const double a9 = zsing * zsinh + zcosg * zcosi * zcosh;
    const double a10 = zcosg * zsini;
    const double a2 = cosim * a7 + sinim * a8;
    const double a4 = cosim * a9 + sinim * a10;
    const double a5 = -sinim * a7 + cosim * a8;
    const double a6 = -sinim * a9 + cosim * a10;
    const double x1 = a1 * cosomm + a2 * sinomm, x2 = a3 * cosomm + a4 * sinomm;
    const double x3 = -a1 * sinomm + a2 * cosomm, x4 = -a3 * sinomm + a4 * cosomm;
    const double x5 = a5 * sinomm, x6 = a6 * sinomm, x7 = a5 * cosomm, x8 = a6 * cosomm;
    z31[k] = 12.0 * x1 * x1 - 3.0 * x3 * x3;
    z32[k] = 24.0 * x1 * x2 - 6.0 * x3 * x4;
    z33[k] = 12.0 * x2 * x2 - 3.0 * x4 * x4;
    z1[k] = 3.0 * (a1 * a1 + a2 * a2) + z31[k] * emsq;
    z2[k] = 6.0 * (a1 * a3 + a2 * a4) + z32[k] * emsq;
    z3[k] = 3.0 * (a3 * a3 + a4 * a4) + z33[k] * emsq;
    z11[k] = -6.0 * a1 * a5 + emsq * (-24.0 * x1 * x7 - 6.0 * x3 * x5);
    z12[k] = -6.0 * (a1 * a6 + a3 * a5) + emsq * (-24.0 * (x2 * x7 + x1 * x8) - 6.0 * (x3 * x6 + x4 * x5));
    z13[k] = -6.0 * a3 * a6 + emsq * (-24.0 * x2 * x8 - 6.0 * x4 * x6);
    z21[k] = 6.0 * a2 * a5 + emsq * (24.0 * x1 * x5 - 6.0 * x3 * x7);
    z22[k] = 6.0 * (a4 * a5 + a2 * a6) + emsq * (24.0 * (x2 * x5 + x1 * x6) - 6.0 * (x4 * x7 + x3 * x8));
    z23[k] = 6.0 * a4 * a6 + emsq * (24.0 * x2 * x6 - 6.0 * x4 * x8);
    z1[k] = z1[k] + z1[k] + betasq * z31[k];
    z2[k] = z2[k] + z2[k] + betasq * z32[k];
    z3[k] = z3[k] + z3[k] + betasq * z33[k];
    s3[k] = cc * xnoi;
    s2[k] = -0.5 * s3[k] / rtemsq;
    s4[k] = s3[k] * rtemsq;
    s1[k] = -15.0 * em * s4[k];
    s5[k] = x1 * x3 + x2 * x4;
    s6[k] = x2 * x3 + x1 * x4;
    s7[k] = x2 * x4 - x1 * x3;
    // Then the moon.
    zcosg = zcosgl;
    zsing = zsingl;
    zcosi = zcosil;
    zsini = zsinil;
    zcosh = zcoshl * cnodm + zsinhl * snodm;
    zsinh = snodm * zcoshl - cnodm * zsinhl;
    cc = c1l;
  }
  d.zmol = std::fmod(4.7199672 + 0.22997150 * day - gam, kTwoPi);
  d.zmos = std::fmod(6.2565837 + 0.017201977 * day, kTwoPi);
  d.se2 = 2.0 * s1[0] * s6[0];
  d.se3 = 2.0 * s1[0] * s7[0];
  d.si2 = 2.0 * s2[0] * z12[0];
  d.si3 = 2.0 * s2[0] * (z13[0] - z11[0]);
  d.sl2 = -2.0 * s3[0] * z2[0];
  d.sl3 = -2.0 * s3[0] * (z3[0] - z1[0]);
  d.sl4 = -2.0 * s3[0] * (-21.0 - 9.0 * emsq) * kZes;
  d.sgh2 = 2.0 * s4[0] * z32[0];
  d.sgh3 = 2.0 * s4[0] * (z33[0] - z31[0]);
  d.sgh4 = -18.0 * s4[0] * kZes;
  d.sh2 = -2.0 * s2[0] * z22[0];
  d.sh3 = -2.0 * s2[0] * (z23[0] - z21[0]);
  d.ee2 = 2.0 * s1[1] * s6[1];
  d.e3 = 2.0 * s1[1] * s7[1];
  d.xi2 = 2.0 * s2[1] * z12[1];
  d.xi3 = 2.0 * s2[1] * (z13[1] - z11[1]);
  d.xl2 = -2.0 * s3[1] * z2[1];
  d.xl3 = -2.0 * s3[1] * (z3[1] - z1[1]);
  d.xl4 = -2.0 * s3[1] * (-21.0 - 9.0 * emsq) * kZel;
  d.xgh2 = 2.0 * s4[1] * z32[1];
  d.xgh3 = 2.0 * s4[1] * (z33[1] - z31[1]);
  d.xgh4 = -18.0 * s4[1] * kZel;
  d.xh2 = -2.0 * s2[1] * z22[1];
  d.xh3 = -2.0 * s2[1] * (z23[1] - z21[1]);
  // (dpper at epoch applies nothing: its periodics are zero there by construction.)

  // --- dsinit: secular lunar-solar rates and the geopotential resonance terms.
  constexpr double q22 = 1.7891679e-6, q31 = 2.1460748e-6, q33 = 2.2123015e-7, root22 = 1.7891679e-6;
  constexpr double root44 = 7.3636953e-9, root54 = 2.1765803e-9, root32 = 3.7393792e-7, root52 = 1.1428639e-7;
  d.irez = 0;
  if (nm < 0.0052359877 && nm > 0.0034906585) d.irez = 1;
  if (nm >= 8.26e-3 && nm <= 9.24e-3 && em >= 0.5) d.irez = 2;
  const double ses = s1[0] * kZns * s5[0];
  const double sis = s2[0] * kZns * (z11[0] + z13[0]);
  const double sls = -kZns * s3[0] * (z1[0] + z3[0] - 14.0 - 6.0 * emsq);
  const double sghs = s4[0] * kZns * (z31[0] + z33[0] - 6.0);
  double shs = -kZns * s2[0] * (z21[0] + z23[0]);
  if (inclo_ < 5.2359877e-2 || inclo_ > kPi - 5.2359877e-2) shs = 0.0;
  if (sinim != 0.0) shs = shs / sinim;
  const double sgs = sghs - cosim * shs;
  d.dedt = ses + s1[1] * kZnl * s5[1];
  d.didt = sis + s2[1] * kZnl * (z11[1] + z13[1]);
  d.dmdt = sls - kZnl * s3[1] * (z1[1] + z3[1] - 14.0 - 6.0 * emsq);
  const double sghl = s4[1] * kZnl * (z31[1] + z33[1] - 6.0);
  double shll = -kZnl * s2[1] * (z21[1] + z23[1]);
  if (inclo_ < 5.2359877e-2 || inclo_ > kPi - 5.2359877e-2) shll = 0.0;
  d.domdt = sgs + sghl;
  d.dnodt = shs;
  if (sinim != 0.0) {
    d.domdt = d.domdt - cosim / sinim * shll;
    d.dnodt = d.dnodt + shll / sinim;
  }
  const double theta = std::fmod(d.gsto, kTwoPi);
  if (d.irez == 0) return;
  const double aonv = std::pow(nm / kXke, kX2o3);
  if (d.irez == 2) {
    // 12-hour resonance, with the epoch eccentricity.
    const double cosisq = cosim * cosim;
    const double e = ecco_, esq = eccsq, eoc = e * esq;
    const double g201 = -0.306 - (e - 0.64) * 0.440;
    double g211, g310, g322, g410, g422, g520, g533, g521, g532;
    if (e <= 0.65) {
      g211 = 3.616 - 13.2470 * e + 16.2900 * esq;
      g310 = -19.302 + 117.3900 * e - 228.4190 * esq + 156.5910 * eoc;
      g322 = -18.9068 + 109.7927 * e - 214.6334 * esq + 146.5816 * eoc;
      g410 = -41.122 + 242.6940 * e - 471.0940 * esq + 313.9530 * eoc;
      g422 = -146.407 + 841.8800 * e - 1629.014 * esq + 1083.4350 * eoc;
      g520 = -532.114 + 3017.977 * e - 5740.032 * esq + 3708.2760 * eoc;
    } else {
      g211 = -72.099 + 331.819 * e - 508.738 * esq + 266.724 * eoc;
      g310 = -346.844 + 1582.851 * e - 2415.925 * esq + 1246.113 * eoc;
      g322 = -342.585 + 1554.908 * e - 2366.899 * esq + 1215.972 * eoc;
      g410 = -1052.797 + 4758.686 * e - 7193.992 * esq + 3651.957 * eoc;
      g422 = -3581.690 + 16178.110 * e - 24462.770 * esq + 12422.520 * eoc;
      g520 = e > 0.715 ? -5149.66 + 29936.92 * e - 54087.36 * esq + 31324.56 * eoc
                       : 1464.74 - 4664.75 * e + 3763.64 * esq;
    }
    if (e < 0.7) {
      g533 = -919.22770 + 4988.6100 * e - 9064.7700 * esq + 5542.21 * eoc;
      g521 = -822.71072 + 4568.6173 * e - 8491.4146 * esq + 5337.524 * eoc;
      g532 = -853.66600 + 4690.2500 * e - 8624.7700 * esq + 5341.4 * eoc;
    } else {
      g533 = -37995.780 + 161616.52 * e - 229838.20 * esq + 109377.94 * eoc;
      g521 = -51752.104 + 218913.95 * e - 309468.16 * esq + 146349.42 * eoc;
      g532 = -40023.880 + 170470.89 * e - 242699.48 * esq + 115605.82 * eoc;
    }
    const double sini2 = sinim * sinim;
    const double f220 = 0.75 * (1.0 + 2.0 * cosim + cosisq);
    const double f221 = 1.5 * sini2;
    const double f321 = 1.875 * sinim * (1.0 - 2.0 * cosim - 3.0 * cosisq);
    const double f322 = -1.875 * sinim * (1.0 + 2.0 * cosim - 3.0 * cosisq);
    const double f441 = 35.0 * sini2 * f220;
    const double f442 = 39.3750 * sini2 * sini2;
    const double f522 =
        9.84375 * sinim *
        (sini2 * (1.0 - 2.0 * cosim - 5.0 * cosisq) + 0.33333333 * (-2.0 + 4.0 * cosim + 6.0 * cosisq));
    const double f523 = sinim * (4.92187512 * sini2 * (-2.0 - 4.0 * cosim + 10.0 * cosisq) +
                                 6.56250012 * (1.0 + 2.0 * cosim - 3.0 * cosisq));
    const double f542 =
        29.53125 * sinim * (2.0 - 8.0 * cosim + cosisq * (-12.0 + 8.0 * cosim + 10.0 * cosisq));
    const double f543 =
        29.53125 * sinim * (-2.0 - 8.0 * cosim + cosisq * (12.0 + 8.0 * cosim - 10.0 * cosisq));
    const double xno2 = nm * nm, ainv2 = aonv * aonv;
    double temp1 = 3.0 * xno2 * ainv2;
    double temp = temp1 * root22;
    d.d2201 = temp * f220 * g201;
    d.d2211 = temp * f221 * g211;
    temp1 = temp1 * aonv;
    temp = temp1 * root32;
    d.d3210 = temp * f321 * g310;
    d.d3222 = temp * f322 * g322;
    temp1 = temp1 * aonv;
    temp = 2.0 * temp1 * root44;
    d.d4410 = temp * f441 * g410;
    d.d4422 = temp * f442 * g422;
    temp1 = temp1 * aonv;
    temp = temp1 * root52;
    d.d5220 = temp * f522 * g520;
    d.d5232 = temp * f523 * g532;
    temp = 2.0 * temp1 * root54;
    d.d5421 = temp * f542 * g521;
    d.d5433 = temp * f543 * g533;
    d.xlamo = std::fmod(mo_ + nodeo_ + nodeo_ - theta - theta, kTwoPi);
    d.xfact = mdot_ + d.dmdt + 2.0 * (nodedot_ + d.dnodt - kRptim) - no_;
  }
  if (d.irez == 1) {
    // Synchronous (one-day) resonance.
    const double g200 = 1.0 + emsq * (-2.5 + 0.8125 * emsq);
    const double g310 = 1.0 + 2.0 * emsq;
    const double g300 = 1.0 + emsq * (-6.0 + 6.60937 * emsq);
    const double f220 = 0.75 * (1.0 + cosim) * (1.0 + cosim);
    const double f311 = 0.9375 * sinim * sinim * (1.0 + 3.0 * cosim) - 0.75 * (1.0 + cosim);
    double f330 = 1.0 + cosim;
    f330 = 1.875 * f330 * f330 * f330;
    d.del1 = 3.0 * nm * nm * aonv * aonv;
    d.del2 = 2.0 * d.del1 * f220 * g200 * q22;
    d.del3 = 3.0 * d.del1 * f330 * g300 * q33 * aonv;
    d.del1 = d.del1 * f311 * g310 * q31 * aonv;
    d.xlamo = std::fmod(mo_ + nodeo_ + argpo_ - theta, kTwoPi);
    d.xfact = mdot_ + xpidot - kRptim + d.dmdt + d.domdt + d.dnodt - no_;
  }
}

void Sgp4::dpper(double t, double& ep, double& inclp, double& nodep, double& argpp, double& mp) const {
  const Deep& d = ds_;
  double zm = d.zmos + kZns * t;
  double zf = zm + 2.0 * kZes * std::sin(zm);
  double sinzf = std::sin(zf);
  double f2 = 0.5 * sinzf * sinzf - 0.25;
  double f3 = -0.5 * sinzf * std::cos(zf);
  const double ses = d.se2 * f2 + d.se3 * f3;
  const double sis = d.si2 * f2 + d.si3 * f3;
  const double sls = d.sl2 * f2 + d.sl3 * f3 + d.sl4 * sinzf;
  const double sghs = d.sgh2 * f2 + d.sgh3 * f3 + d.sgh4 * sinzf;
  const double shs = d.sh2 * f2 + d.sh3 * f3;
  zm = d.zmol + kZnl * t;
  zf = zm + 2.0 * kZel * std::sin(zm);
  sinzf = std::sin(zf);
  f2 = 0.5 * sinzf * sinzf - 0.25;
  f3 = -0.5 * sinzf * std::cos(zf);
  const double sel = d.ee2 * f2 + d.e3 * f3;
  const double sil = d.xi2 * f2 + d.xi3 * f3;
  const double sll = d.xl2 * f2 + d.xl3 * f3 + d.xl4 * sinzf;
  const double sghl = d.xgh2 * f2 + d.xgh3 * f3 + d.xgh4 * sinzf;
  const double shll = d.xh2 * f2 + d.xh3 * f3;
  const double pe = ses + sel, pinc = sis + sil, pl = sls + sll;
  double pgh = sghs + sghl, ph = shs + shll;
  inclp += pinc;
  ep += pe;
  const double sinip = std::sin(inclp), cosip = std::cos(inclp);
  if (inclp >= 0.2) {
    ph /= sinip;
    pgh -= cosip * ph;
    argpp += pgh;
    nodep += ph;
    mp += pl;
  } else {
    // Lyddane's modification near zero inclination.
    const double sinop = std::sin(nodep), cosop = std::cos(nodep);
    double alfdp = sinip * sinop, betdp = sinip * cosop;
    const double dalf = ph * cosop + pinc * cosip * sinop;
    const double dbet = -ph * sinop + pinc * cosip * cosop;
    alfdp += dalf;
    betdp += dbet;
    nodep = std::fmod(nodep, kTwoPi);
    double xls = mp + argpp + cosip * nodep;
    const double dls = pl + pgh - pinc * nodep * sinip;
    xls += dls;
    const double xnoh = nodep;
    nodep = std::atan2(alfdp, betdp);
    if (std::abs(xnoh - nodep) > kPi) nodep = nodep < xnoh ? nodep + kTwoPi : nodep - kTwoPi;
    mp += pl;
    argpp = xls - mp - cosip * nodep;
  }
}

void Sgp4::dspace(double t, double& em, double& argpm, double& inclm, double& mm, double& nodem,
                  double& nm) const {
  const Deep& d = ds_;
  constexpr double fasx2 = 0.13130908, fasx4 = 2.8843198, fasx6 = 0.37448087;
  constexpr double g22 = 5.7686396, g32 = 0.95240898, g44 = 1.8014998, g52 = 1.0508330, g54 = 4.4108898;
  constexpr double stepp = 720.0, stepn = -720.0, step2 = 259200.0;
  const double theta = std::fmod(d.gsto + t * kRptim, kTwoPi);
  em += d.dedt * t;
  inclm += d.didt * t;
  argpm += d.domdt * t;
  nodem += d.dnodt * t;
  mm += d.dmdt * t;
  if (d.irez == 0) return;
  // Euler-Maclaurin integration of the resonance in 720-minute steps: from epoch, or from the furthest grid
  // point already reached on the same side of epoch when t lies beyond it.
  double atime = 0.0, xni = no_, xli = d.xlamo, ft = 0.0;
  if (const Checkpoint c = checkpoint_.get(); c.valid && c.atime * t > 0.0 && std::abs(c.atime) <= std::abs(t)) {
    atime = c.atime;
    xli = c.xli;
    xni = c.xni;
  }
  const double start_atime = atime;
  const double delt = t > 0.0 ? stepp : stepn;
  double xndt = 0, xldot = 0, xnddt = 0;
  for (;;) {
    if (d.irez != 2) {
      xndt = d.del1 * std::sin(xli - fasx2) + d.del2 * std::sin(2.0 * (xli - fasx4)) +
             d.del3 * std::sin(3.0 * (xli - fasx6));
      xldot = xni + d.xfact;
      xnddt = d.del1 * std::cos(xli - fasx2) + 2.0 * d.del2 * std::cos(2.0 * (xli - fasx4)) +
              3.0 * d.del3 * std::cos(3.0 * (xli - fasx6));
      xnddt *= xldot;
    } else {
      const double xomi = argpo_ + argpdot_ * atime;
      const double x2omi = xomi + xomi, x2li = xli + xli;
      xndt = d.d2201 * std::sin(x2omi + xli - g22) + d.d2211 * std::sin(xli - g22) +
             d.d3210 * std::sin(xomi + xli - g32) + d.d3222 * std::sin(-xomi + xli - g32) +
             d.d4410 * std::sin(x2omi + x2li - g44) + d.d4422 * std::sin(x2li - g44) +
             d.d5220 * std::sin(xomi + xli - g52) + d.d5232 * std::sin(-xomi + xli - g52) +
             d.d5421 * std::sin(xomi + x2li - g54) + d.d5433 * std::sin(-xomi + x2li - g54);
      xldot = xni + d.xfact;
      xnddt = d.d2201 * std::cos(x2omi + xli - g22) + d.d2211 * std::cos(xli - g22) +
              d.d3210 * std::cos(xomi + xli - g32) + d.d3222 * std::cos(-xomi + xli - g32) +
              d.d5220 * std::cos(xomi + xli - g52) + d.d5232 * std::cos(-xomi + xli - g52) +
              2.0 * (d.d4410 * std::cos(x2omi + x2li - g44) + d.d4422 * std::cos(x2li - g44) +
                     d.d5421 * std::cos(xomi + x2li - g54) + d.d5433 * std::cos(-xomi + x2li - g54));
      xnddt *= xldot;
    }
    if (std::abs(t - atime) >= stepp) {
      xli += xldot * delt + xndt * step2;
      xni += xndt * delt + xnddt * step2;
      atime += delt;
    } else {
      ft = t - atime;
      break;
    }
  }
  if (atime != start_atime) checkpoint_.offer({atime, xli, xni, true});
  nm = xni + xndt * ft + xnddt * ft * ft * 0.5;
  const double xl = xli + xldot * ft + xndt * ft * ft * 0.5;
  if (d.irez != 1) {
    mm = xl - 2.0 * nodem + 2.0 * theta;
  } else {
    mm = xl - nodem - argpm + theta;
  }
}

}  // namespace meridian::astro
