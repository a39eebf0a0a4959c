// The readiness equations of the 1972 report, sections 2.3 to 2.11.
#include "diag/readiness.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace meridian::diag {

namespace {

double mean(const std::vector<double>& v, std::size_t from = 0) {
  if (v.size() <= from) return 0.0;
  return std::accumulate(v.begin() + static_cast<std::ptrdiff_t>(from), v.end(), 0.0) /
         static_cast<double>(v.size() - from);
}

double rms_about_mean(const std::vector<double>& v, std::size_t from = 0) {
  if (v.size() <= from) return 0.0;
  const double m = mean(v, from);
  double s = 0;
  for (std::size_t i = from; i < v.size(); ++i) s += (v[i] - m) * (v[i] - m);
  return std::sqrt(s / static_cast<double>(v.size() - from));
}

}  // namespace

double mean_velocity(const std::vector<double>& theta, double dt_s) {
  if (theta.size() < 2 || !(dt_s > 0)) return 0.0;
  const auto n = static_cast<double>(theta.size() - 1);
  double sum = 0;
  for (std::size_t k = 1; k < theta.size(); ++k) sum += theta[k] - theta[0];
  return 2.0 * sum / (n * (n + 1.0) * dt_s);
}

double mean_velocity(const std::vector<double>& theta, const std::vector<double>& t) {
  const std::size_t n = std::min(theta.size(), t.size());
  double num = 0, den = 0;
  for (std::size_t k = 1; k < n; ++k) {
    num += theta[k] - theta[0];
    den += t[k] - t[0];
  }
  return den > 0 ? num / den : 0.0;
}

double velocity_ripple(const std::vector<double>& theta, double dt_s) {
  if (theta.size() < 3 || !(dt_s > 0)) return 0.0;
  std::vector<double> v;
  v.reserve(theta.size() - 1);
  for (std::size_t k = 1; k < theta.size(); ++k) v.push_back((theta[k] - theta[k - 1]) / dt_s);
  return rms_about_mean(v);
}

double velocity_ripple(const std::vector<double>& theta, const std::vector<double>& t) {
  const std::size_t n = std::min(theta.size(), t.size());
  if (n < 3) return 0.0;
  std::vector<double> v;
  v.reserve(n - 1);
  for (std::size_t k = 1; k < n; ++k)
    if (t[k] > t[k - 1]) v.push_back((theta[k] - theta[k - 1]) / (t[k] - t[k - 1]));
  return rms_about_mean(v);
}

TachFigures tach_gain_and_ripple(const std::vector<double>& tach_v, const std::vector<double>& theta,
                                 double dt_s) {
  TachFigures f;
  f.velocity_rad_s = mean_velocity(theta, dt_s);
  if (f.velocity_rad_s == 0.0) return f;
  f.gain_v_per_rad_s = mean(tach_v) / f.velocity_rad_s;
  const double tach_ripple = rms_about_mean(tach_v) / std::abs(f.gain_v_per_rad_s);
  const double enc_ripple = velocity_ripple(theta, dt_s);
  f.ripple_rad_s = std::sqrt(std::max(0.0, tach_ripple * tach_ripple - enc_ripple * enc_ripple));
  return f;
}

DecelerationFigures deceleration(double velocity_before_rad_s, double tach_before_v,
                                 const std::vector<double>& tach_after_v, double dt_after_s) {
  DecelerationFigures f;
  if (!(dt_after_s > 0) || tach_before_v == 0.0 || velocity_before_rad_s == 0.0) {
    f.why = "no motion before the brakes";
    return f;
  }
  // Work on the magnitude, so that either direction of motion gives a positive deceleration.
  const double s = tach_before_v > 0 ? 1.0 : -1.0;
  const double v_ave = s * tach_before_v;
  std::optional<std::size_t> ka, kb;
  for (std::size_t k = 0; k < tach_after_v.size(); ++k) {
    const double v = s * tach_after_v[k];
    if (!ka && v <= 0.9 * v_ave) ka = k;
    if (!kb && v <= 0.1 * v_ave) kb = k;
  }
  if (!ka || !kb) {
    f.why = "the tach did not fall from 90 % to 10 % of its speed within the samples";
    return f;
  }
  if (*kb == *ka) {
    // 90 % to 10 % within one sample interval: the drop across it is a lower bound.
    const double before = *ka == 0 ? v_ave : s * tach_after_v[*ka - 1];
    f.deceleration_rad_s2 =
        (before - s * tach_after_v[*ka]) / dt_after_s * std::abs(velocity_before_rad_s) / v_ave;
    f.resolved = false;
  } else {
    const double va = s * tach_after_v[*ka];
    double sum = 0;
    for (std::size_t k = *ka; k <= *kb; ++k) sum += va - s * tach_after_v[k];
    const double n = static_cast<double>(*kb - *ka);
    f.deceleration_rad_s2 = 2.0 / (dt_after_s * n * n) * std::abs(velocity_before_rad_s) / v_ave * sum;
  }
  // Stopped: the first sample at or below 1 % of the speed after which none is above it.
  std::optional<std::size_t> stop;
  for (std::size_t k = tach_after_v.size(); k-- > 0;) {
    if (std::abs(tach_after_v[k]) > 0.01 * v_ave) break;
    stop = k;
  }
  if (!stop) {
    f.why = "the antenna had not stopped at the end of the samples";
    return f;
  }
  f.stop_time_s = static_cast<double>(*stop) * dt_after_s;
  f.valid = true;
  return f;
}

BreakawayFigures breakaway(const std::vector<double>& motor_dp_pa, const std::vector<double>& theta,
                           double k_m) {
  BreakawayFigures f;
  const std::size_t n = std::min(motor_dp_pa.size(), theta.size());
  for (std::size_t k = 1; k < n; ++k) {
    if (theta[k] != theta[0]) {
      f.k_b = k;
      break;
    }
  }
  if (f.k_b == 0) return f;
  double sum = 0;
  for (std::size_t k = 0; k <= f.k_b; ++k) sum += motor_dp_pa[k];
  f.torque_nm = 2.0 * k_m / static_cast<double>(f.k_b) * sum;
  f.torque_at_break_nm = k_m * motor_dp_pa[f.k_b - 1];
  if (f.k_b >= 4) {
    // Least squares P = c0 + c1 k + c2 k^2 over k = 0 .. K_b - 1 (normal equations, k centred for
    // conditioning), at k = K_b - 1/2.
    const double kc = 0.5 * static_cast<double>(f.k_b - 1);
    double m[3][4] = {};
    for (std::size_t k = 0; k < f.k_b; ++k) {
      const double x = static_cast<double>(k) - kc, b[3] = {1.0, x, x * x};
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) m[r][c] += b[r] * b[c];
        m[r][3] += b[r] * motor_dp_pa[k];
      }
    }
    for (int c = 0; c < 3; ++c)  // Gauss-Jordan; the matrix is positive definite
      for (int r = 0; r < 3; ++r) {
        if (r == c) continue;
        const double q = m[r][c] / m[c][c];
        for (int j = c; j < 4; ++j) m[r][j] -= q * m[c][j];
      }
    const double x = static_cast<double>(f.k_b) - 0.5 - kc;
    f.torque_at_break_nm = k_m * (m[0][3] / m[0][0] + m[1][3] / m[1][1] * x + m[2][3] / m[2][2] * x * x);
  }
  f.valid = true;
  return f;
}

namespace {
/// k_m times the least-squares quadratic through p[from..to) evaluated at x (sample index).
double quadratic_at(const std::vector<double>& p, std::size_t from, std::size_t to, double x, double k_m) {
  const double kc = 0.5 * static_cast<double>(from + to - 1);
  double m[3][4] = {};
  for (std::size_t k = from; k < to; ++k) {
    const double u = static_cast<double>(k) - kc, b[3] = {1.0, u, u * u};
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) m[r][c] += b[r] * b[c];
      m[r][3] += b[r] * p[k];
    }
  }
  for (int c = 0; c < 3; ++c)  // Gauss-Jordan; positive definite for three or more samples
    for (int r = 0; r < 3; ++r) {
      if (r == c) continue;
      const double q = m[r][c] / m[c][c];
      for (int j = c; j < 4; ++j) m[r][j] -= q * m[c][j];
    }
  const double u = x - kc;
  return k_m * (m[0][3] / m[0][0] + m[1][3] / m[1][1] * u + m[2][3] / m[2][2] * u * u);
}
/// A recording of the motor's pressure and the load's encoder that begins at rest (before rest_end): the
/// rest's mean angle and pressure, the encoder's largest excursion there, and the build-up's start.
struct FromRest {
  std::size_t n = 0;
  double th = 0, pr = 0, band = 0;
  std::vector<double> p;  // the pressure, as long as both
  std::size_t k0 = 0;
  std::string why;  // no rest, or the pressure never left it
  /// The first sample after the build-up's start at which the load's encoder has left the rest band by
  /// more than two counts (n when it never does).
  std::size_t load_moved(const std::vector<double>& theta, double lsb) const {
    for (std::size_t k = k0 + 1; k < n; ++k)
      if (std::abs(theta[k] - th) > band + 2.0 * lsb) return k;
    return n;
  }
};
FromRest from_rest(const std::vector<double>& motor_dp_pa, const std::vector<double>& theta,
                   std::size_t rest_end) {
  FromRest r;
  r.n = std::min(motor_dp_pa.size(), theta.size());
  if (rest_end < 2 || rest_end >= r.n) {
    r.why = "the recording holds no rest before the drive";
    return r;
  }
  for (std::size_t k = 0; k < rest_end; ++k) r.th += theta[k], r.pr += motor_dp_pa[k];
  r.th /= static_cast<double>(rest_end);
  r.pr /= static_cast<double>(rest_end);
  for (std::size_t k = 0; k < rest_end; ++k) r.band = std::max(r.band, std::abs(theta[k] - r.th));
  r.p.assign(motor_dp_pa.begin(), motor_dp_pa.begin() + static_cast<long>(r.n));
  r.k0 = step_onset(r.p, rest_end);
  if (r.k0 >= r.n) r.why = "the motor pressure never left rest";
  return r;
}

/// The mean and standard deviation of x over [0, rest_end) (rest_end > 0, within x).
struct RestNoise {
  double mean = 0, sd = 0;
};
RestNoise rest_noise(const std::vector<double>& x, std::size_t rest_end) {
  RestNoise r;
  for (std::size_t k = 0; k < rest_end; ++k) r.mean += x[k];
  r.mean /= static_cast<double>(rest_end);
  double v = 0;
  for (std::size_t k = 0; k < rest_end; ++k) v += (x[k] - r.mean) * (x[k] - r.mean);
  r.sd = std::sqrt(v / static_cast<double>(rest_end));
  return r;
}

/// The first k in [from, to) that starts `run` samples in a row (all below n, n within x) farther than
/// `limit` from `mean`; `to` when there is none.
std::size_t first_beyond(const std::vector<double>& x, std::size_t n, std::size_t from, std::size_t to,
                         double mean, double limit, std::size_t run) {
  for (std::size_t k = from; k < to && k + run <= n; ++k) {
    bool all = true;
    for (std::size_t j = k; j < k + run && all; ++j) all = std::abs(x[j] - mean) > limit;
    if (all) return k;
  }
  return to;
}

}  // namespace

BreakawayFigures breakaway_from_rest(const std::vector<double>& motor_dp_pa, const std::vector<double>& theta,
                                     double k_m, std::size_t rest_end, double lsb) {
  BreakawayFigures f;
  const FromRest r = from_rest(motor_dp_pa, theta, rest_end);
  if (!r.why.empty()) {
    f.why = r.why;
    return f;
  }
  const std::size_t n = r.n, k0 = r.k0;
  const double pr = r.pr;
  const std::vector<double>& p = r.p;
  const std::size_t km = r.load_moved(theta, lsb);
  if (km >= n) {
    f.why = "the encoder never left its rest band";
    return f;
  }
  // The peak of the smoothed build-up, in the build-up's own sense.
  const double sense = p[km] - pr >= 0 ? 1.0 : -1.0;
  std::size_t peak = k0;
  double best = -INFINITY;
  for (std::size_t k = k0; k <= km; ++k) {
    // Trailing: a centred mean would take in the fall after the break and find the peak early.
    const std::size_t a = k >= k0 + 4 ? k - 4 : k0, b = k + 1;
    double sm = 0;
    for (std::size_t j = a; j < b; ++j) sm += p[j];
    sm = sense * (sm / static_cast<double>(b - a) - pr);
    if (sm > best) best = sm, peak = k;
  }
  f.k_onset = k0;
  f.k_b = peak - k0;
  if (f.k_b == 0) {
    f.why = "the break came with the step";
    return f;
  }
  double sum = 0;
  for (std::size_t k = k0; k <= peak; ++k) sum += p[k] - pr;
  f.torque_nm = 2.0 * k_m / static_cast<double>(f.k_b) * sum;
  f.torque_at_break_nm = f.k_b >= 4 ? quadratic_at(p, k0, peak + 1, static_cast<double>(peak), k_m) - k_m * pr
                                    : k_m * sense * best;
  f.valid = true;
  return f;
}

BreakawayFigures breakaway_held(const std::vector<double>& motor_dp_pa, const std::vector<double>& theta,
                                const std::vector<double>& tach_v, double k_m, std::size_t rest_end,
                                double lsb, double rate_hz, double window_s) {
  BreakawayFigures f;
  const FromRest r = from_rest(motor_dp_pa, theta, rest_end);
  if (!r.why.empty()) {
    f.why = r.why;
    return f;
  }
  const std::size_t n = r.n, k0 = r.k0;
  const std::vector<double>& p = r.p;
  const std::size_t km = r.load_moved(theta, lsb);  // ringing allowed for, as breakaway_from_rest
  // The motor has turned: three tach samples in a row beyond three times the rest's noise.
  std::size_t kt = km;
  const std::size_t nt = std::min(n, tach_v.size());
  if (nt > rest_end) {
    const RestNoise rest = rest_noise(tach_v, rest_end);
    kt = first_beyond(tach_v, nt, k0 + 1, km, rest.mean, 3.0 * rest.sd, 3);
  }
  if (kt >= n) {
    f.why = "neither the tach nor the encoder showed the axis move";
    return f;
  }
  const auto w = static_cast<std::size_t>(
      std::max(1.0, std::round((std::isfinite(window_s * rate_hz) ? window_s * rate_hz : 1.0))));
  if (kt < k0 + w) {
    f.why = "the break came with the step";
    return f;
  }
  // In the build-up's own sense: the highest window mean from the build-up's start to the break.
  const double sense = p[kt] - r.pr >= 0 ? 1.0 : -1.0;
  double held = -INFINITY, sum = 0;
  for (std::size_t k = k0; k <= kt; ++k) {
    sum += p[k];
    if (k >= k0 + w) sum -= p[k - w];
    if (k + 1 >= k0 + w) held = std::max(held, sense * (sum / static_cast<double>(w) - r.pr));
  }
  f.k_onset = k0;
  f.k_b = kt - k0;
  double total = 0;
  for (std::size_t k = k0; k <= kt; ++k) total += p[k] - r.pr;
  f.torque_nm = 2.0 * k_m / static_cast<double>(f.k_b) * total;
  f.torque_at_break_nm = k_m * sense * held;
  f.valid = true;
  return f;
}

BrakeHoldFigures brake_hold(const std::vector<double>& motor_dp_pa, const std::vector<double>& theta,
                            const std::vector<double>& tach_v, double k_m, std::size_t rest_end, double lsb,
                            bool servo_saw_slip) {
  BrakeHoldFigures h;
  const FromRest r = from_rest(motor_dp_pa, theta, rest_end);
  if (!r.why.empty()) {
    h.why = r.why;
    return h;
  }
  const std::size_t n = r.n, k0 = r.k0;
  const double th = r.th, pr = r.pr, band = r.band;
  const std::vector<double>& p = r.p;
  // Where the motor began to turn: the tach (on the motor) out of its rest noise.
  const std::size_t nt = std::min(n, tach_v.size());
  std::size_t kt = nt;
  if (rest_end < nt) {
    const RestNoise rest = rest_noise(tach_v, rest_end);
    if (rest.sd > 0) kt = first_beyond(tach_v, nt, k0 + 1, nt, rest.mean, 5.0 * rest.sd, 1);
  }
  // Slipped: the load's encoder left its rest band by eight counts; or, on the axis the servo saw slip, by
  // two once the tach showed the motor turning (a structure settling by a count or two is not a slip, and
  // with the tach's noise and the settling together a held axis could pass that test: a clean-clone run
  // read a healthy 60 kN m brake as slipped at 11 kN m so).
  std::size_t moved = n;
  for (std::size_t k = k0 + 1; k < n && moved == n; ++k) {
    const double off = std::abs(theta[k] - th) - band;
    if (off > 8.0 * lsb || (servo_saw_slip && k >= kt && off > 2.0 * lsb)) moved = k;
  }
  h.judged = true;
  if (moved == n) {  // held: the most the brakes were seen to hold
    double best = 0;
    for (std::size_t k = k0; k < n; ++k) {
      const std::size_t a = k >= k0 + 4 ? k - 4 : k0;
      double sm = 0;
      for (std::size_t j = a; j <= k; ++j) sm += p[j];
      sm = sm / static_cast<double>(k + 1 - a) - pr;
      if (std::abs(sm) > std::abs(best)) best = sm;
    }
    h.torque_nm = k_m * std::abs(best);
    return h;
  }
  h.slipped = true;
  if (kt <= moved && kt < nt) {
    h.k_slip = kt;
    h.torque_nm = kt - k0 >= 4 ? quadratic_at(p, k0, kt + 1, static_cast<double>(kt), k_m) - k_m * pr
                               : k_m * (p[kt] - pr);
    h.torque_nm = std::abs(h.torque_nm);
    return h;
  }
  const BreakawayFigures b = breakaway_from_rest(motor_dp_pa, theta, k_m, rest_end, lsb);
  h.k_slip = b.k_onset + b.k_b;
  h.torque_nm = std::abs(b.torque_at_break_nm);
  if (!b.valid) {
    h.judged = false;
    h.why = "slipped, but the break is not located: " + b.why;
  }
  return h;
}

std::vector<StuckBit> stuck_encoder_bits(const std::vector<double>& theta, double lsb, int bits) {
  std::vector<StuckBit> out;
  if (theta.size() < 16 || !(lsb > 0)) return out;
  std::vector<long long> c;
  for (double x : theta) c.push_back(std::llround(x / lsb));
  const auto [lo, hi] = std::minmax_element(c.begin(), c.end());
  const double range = static_cast<double>(*hi - *lo);
  double step = 0;
  for (std::size_t k = 1; k < c.size(); ++k) step += std::abs(static_cast<double>(c[k] - c[k - 1]));
  step /= static_cast<double>(c.size() - 1);
  for (int b = 0; b < std::min(bits, 62); ++b) {
    const double w = std::ldexp(1.0, b);
    if (!(range >= 4.0 * w || step >= 16.0 * w)) continue;  // the run does not make this bit change
    const bool first = (c[0] >> b) & 1;
    bool same = true;
    for (long long x : c) same = same && (((x >> b) & 1) == first);
    if (same) out.push_back({b, first});
  }
  return out;
}

std::size_t step_onset(const std::vector<double>& x, std::size_t rest_end) {
  const std::size_t n = x.size();
  rest_end = std::min(std::max<std::size_t>(rest_end, 2), n);
  if (rest_end == 0) return n;
  double m = 0, big = 0;
  for (std::size_t k = 0; k < rest_end; ++k) m += x[k];
  m /= static_cast<double>(rest_end);
  double v = 0;
  for (std::size_t k = 0; k < rest_end; ++k) v += (x[k] - m) * (x[k] - m);
  const double sd = std::sqrt(v / static_cast<double>(std::max<std::size_t>(rest_end - 1, 1)));
  for (double y : x) big = std::max(big, std::abs(y));
  const double band = std::max(5.0 * sd, 1e-9 * big);
  for (std::size_t k = rest_end; k < n; ++k)
    if (std::abs(x[k] - m) > band) return k - 1;
  return n;
}

SensitivityFigures error_sensitivity(const std::vector<double>& eps_i, const std::vector<double>& theta_i,
                                     const std::vector<double>& eps_f, const std::vector<double>& theta_f) {
  SensitivityFigures f;
  const double dtheta = mean(theta_f) - mean(theta_i);
  if (dtheta == 0.0 || eps_i.empty() || eps_f.empty()) return f;
  f.sensitivity_v_per_rad = (mean(eps_f) - mean(eps_i)) / dtheta;
  const double a = rms_about_mean(eps_i), b = rms_about_mean(eps_f);
  f.noise_v = std::sqrt(0.5 * (a * a + b * b));
  f.valid = true;
  return f;
}

double synchro_alignment(const std::vector<double>& theta, const std::vector<double>& eps,
                         double s_v_per_rad) {
  return mean(theta) + (s_v_per_rad != 0.0 ? mean(eps) / s_v_per_rad : 0.0);
}

HydraulicFigures hydraulic(const HydraulicPoint& a, const HydraulicPoint& b, double d_m) {
  HydraulicFigures f;
  if (!(a.q1 > 0 && a.q2 > 0 && b.q1 > 0 && a.valve_ma != 0.0)) {
    f.why = "no flow at the fast reading";
    return f;
  }
  if (!(a.p3 > a.p4 && b.p3 > b.p4)) {
    f.why = "motor one is not driving (P3 <= P4): run the other direction or use motor two's equations";
    return f;
  }
  f.kf1 = a.dp1 / (a.q1 * a.q1);
  f.kf2 = a.dp2 / (a.q2 * a.q2);
  f.ke1 = (a.p1 - a.p2) / (a.q1 * a.q1);
  f.ke2 = (a.p5 - a.dp2) / (a.q2 * a.q2);
  // Q1 - D_m w = L_m P3 + L_d (P3 - P4), at both speeds.
  const double ra = a.q1 - d_m * a.motor_rate_rad_s, rb = b.q1 - d_m * b.motor_rate_rad_s;
  const double a11 = a.p3, a12 = a.p3 - a.p4, a21 = b.p3, a22 = b.p3 - b.p4;
  const double det = a11 * a22 - a12 * a21;
  if (std::abs(det) < 1e-9 * std::abs(a11 * a22)) {
    f.why = "the two readings do not separate the leakages (take them at speeds further apart)";
    return f;
  }
  f.lm = (ra * a22 - a12 * rb) / det;
  f.ld = (a11 * rb - a21 * ra) / det;
  // A relative error e in each right-hand side moves L_m by (|ra a22| + |a12 rb|) e / |det|.
  f.lm_sensitivity = f.lm != 0.0 ? (std::abs(ra * a22) + std::abs(a12 * rb)) / std::abs(det * f.lm) : 0.0;
  f.ld_sensitivity = f.ld != 0.0 ? (std::abs(a11 * rb) + std::abs(a21 * ra)) / std::abs(det * f.ld) : 0.0;
  if (!(a.p2 > a.p3)) {
    f.why = "P2 <= P3: no pressure drop across the valve";
    return f;
  }
  f.ks = a.q1 / (a.valve_ma * std::sqrt(a.p2 - a.p3));
  f.kh = a.motor_rate_rad_s / a.valve_ma;
  f.valid = true;
  return f;
}

FrictionFigures running_friction(const HydraulicPoint& a, const HydraulicPoint& b, double d_m) {
  FrictionFigures f;
  const double dw = a.motor_rate_rad_s - b.motor_rate_rad_s;
  if (!(std::abs(dw) > 0) || a.motor_rate_rad_s * b.motor_rate_rad_s <= 0) return f;
  const double ta = d_m * (a.p3 - a.p4), tb = d_m * (b.p3 - b.p4);
  f.viscous_nm_s = (ta - tb) / dw;
  f.coulomb_nm = (ta - f.viscous_nm_s * a.motor_rate_rad_s) * (a.motor_rate_rad_s > 0 ? 1.0 : -1.0);
  f.valid = true;
  return f;
}

StepFigures step_figures(const std::vector<double>& r, double dt_s) {
  StepFigures f;
  if (r.size() < 10 || !(dt_s > 0)) return f;
  f.final_value = mean(r, r.size() - r.size() / 5);
  const double fin = f.final_value;
  if (fin == 0.0) return f;
  const double s = fin > 0 ? 1.0 : -1.0;
  std::optional<std::size_t> k10, k90;
  double peak = 0;
  for (std::size_t k = 0; k < r.size(); ++k) {
    const double v = s * r[k];
    if (!k10 && v >= 0.1 * s * fin) k10 = k;
    if (!k90 && v >= 0.9 * s * fin) k90 = k;
    peak = std::max(peak, v);
  }
  if (!k10 || !k90) return f;
  f.rise_time_s = static_cast<double>(*k90 - *k10) * dt_s;
  f.overshoot_pct = std::max(0.0, (peak - s * fin) / (s * fin) * 100.0);
  std::size_t last_out = 0;
  for (std::size_t k = 0; k < r.size(); ++k)
    if (std::abs(r[k] - fin) > 0.05 * std::abs(fin)) last_out = k + 1;
  f.settling_time_s = static_cast<double>(last_out) * dt_s;
  f.valid = true;
  return f;
}

RpiFigures rate_loop_index(const std::vector<double>& velocity, double step_rad_s, double dt_s) {
  RpiFigures f;
  const auto st = step_figures(velocity, dt_s);
  if (!st.valid || step_rad_s == 0.0) {
    f.why = "no step response in the samples";
    return f;
  }
  const std::size_t tail = std::min<std::size_t>(300, velocity.size() * 3 / 5);
  std::vector<double> err;
  for (std::size_t k = velocity.size() - tail; k < velocity.size(); ++k)
    err.push_back(step_rad_s - velocity[k]);
  const double ave = mean(err);
  if (ave == 0.0) {
    f.why = "the mean velocity error is zero: the index's ratio has no value";
    return f;
  }
  f.rise_time_s = st.rise_time_s;
  f.error_ave = ave;
  f.error_rms = rms_about_mean(err);
  f.rise_term = st.rise_time_s / 0.07;
  f.rpi = f.rise_term + 10.0 * f.error_rms / std::abs(ave);
  f.ratio_meaningful = std::abs(ave) >= 3.0 * f.error_rms;
  f.in_range = st.rise_time_s >= 0.07;
  f.valid = true;
  return f;
}

PpiFigures position_loop_index_type1(const std::vector<double>& position, double dt_s) {
  PpiFigures f;
  f.step = step_figures(position, dt_s);
  if (!f.step.valid) return f;
  f.ppi = (f.step.overshoot_pct / 8.0 + f.step.settling_time_s) / 0.75;
  f.in_range = f.step.settling_time_s >= 0.75;
  f.valid = true;
  return f;
}

PpiFigures position_loop_index_type2(const std::vector<double>& position, double dt_s) {
  PpiFigures f;
  f.step = step_figures(position, dt_s);
  if (!f.step.valid) return f;
  f.ppi = (3.0 * f.step.overshoot_pct / 40.0 + f.step.settling_time_s / 3.0) / 3.5;
  f.in_range = f.step.overshoot_pct >= 40.0 && f.step.settling_time_s >= 1.5;
  f.valid = true;
  return f;
}

std::optional<double> cooler_effectiveness(double oil_c, double out_c, double air_c, double min_excess_c) {
  const double excess = oil_c - air_c;
  if (!std::isfinite(excess) || !std::isfinite(out_c) || !(excess >= min_excess_c)) return std::nullopt;
  return (oil_c - out_c) / excess;
}

}  // namespace meridian::diag
