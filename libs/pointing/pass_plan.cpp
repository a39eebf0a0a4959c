// Pass planning: wrap, keyholes, feasibility, pointing model.
#include "pointing/pass_plan.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>

namespace meridian::pointing {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kRadToDeg = 180.0 / kPi;
constexpr int kSubsteps = 20;               // shaping runs at 20 steps a second between the 1 s samples
constexpr double kAnnounceErrorRad = 1e-4;  // a stretch the plan cannot follow closer than this is announced

std::string fmt(const char* f, double a, double b = 0, double c = 0, double d = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, f, a, b, c, d);
  return buf;
}

meridian::time::TaiNs at(meridian::time::TaiNs t0, std::size_t k) {
  return t0 + static_cast<meridian::time::TaiNs>(k) * 1'000'000'000LL;
}

/// Forward pass of a rate- and acceleration-limited follower over a 1 s trajectory (cubic between the
/// samples), sampled back at the seconds.
std::vector<double> follow(const std::vector<double>& req, const meridian::control::AxisLimitsRad& lim) {
  AxisPredict tab;
  tab.angle_rad = req;
  ProgramParams pp;
  pp.interpolation = Interpolation::kCubic;
  meridian::control::AxisShaper sh(lim);
  const ProgramSample s0 = position_program(tab, pp, 0, 0.0);
  sh.reset(req[0], std::clamp(s0.rate_rad_s, -lim.max_rate_rad_s, lim.max_rate_rad_s));
  std::vector<double> out(req.size());
  out[0] = req[0];
  const double dt = 1.0 / kSubsteps;
  for (std::size_t k = 1; k < req.size(); ++k) {
    for (int j = 1; j <= kSubsteps; ++j) {
      // Whole nanoseconds from the table's start, never past its last sample.
      const auto t =
          static_cast<meridian::time::TaiNs>(k - 1) * 1'000'000'000LL + j * (1'000'000'000LL / kSubsteps);
      const ProgramSample s = position_program(tab, pp, t, 0.0);
      sh.step_position(s.command_rad, s.rate_rad_s, dt);
    }
    out[k] = sh.last().position_rad;
  }
  return out;
}

/// The average of the forward and the time-reversed followers: both obey the rate and acceleration
/// limits, so their mean does too (the limits are convex), and where the limits do not act both equal the
/// trajectory. Where they act, the lag of one and the lead of the other balance: the limited stretch is
/// centred on the fast part (a keyhole is crossed half before and half after its middle).
std::vector<double> shape(const std::vector<double>& req, meridian::control::AxisLimitsRad lim,
                          double margin) {
  lim.min_rad = -1e9;
  lim.max_rad = 1e9;
  lim.max_rate_rad_s *= margin;
  lim.max_accel_rad_s2 *= margin;
  const auto f = follow(req, lim);
  std::vector<double> rev(req.rbegin(), req.rend());
  auto b = follow(rev, lim);
  std::reverse(b.begin(), b.end());
  std::vector<double> out(req.size());
  for (std::size_t k = 0; k < req.size(); ++k) out[k] = 0.5 * (f[k] + b[k]);
  return out;
}

struct Candidate {
  Strategy strategy = Strategy::kDirect;
  std::array<std::vector<double>, 2> req, axes;
  std::vector<double> error;
  double error_max = 0.0;
};

/// Stretches where pred(k) holds, as [first, last] sample indices.
template <typename Pred>
std::vector<std::pair<std::size_t, std::size_t>> stretches(std::size_t n, Pred pred) {
  std::vector<std::pair<std::size_t, std::size_t>> out;
  for (std::size_t k = 0; k < n; ++k) {
    if (!pred(k)) continue;
    if (!out.empty() && out.back().second + 1 == k) {
      out.back().second = k;
    } else {
      out.push_back({k, k});
    }
  }
  return out;
}
}  // namespace

const char* event_code_name(EventCode c) {
  switch (c) {
    case EventCode::kShort:
      return "SHORT";
    case EventCode::kRate:
      return "RATE";
    case EventCode::kAccel:
      return "ACCEL";
    case EventCode::kKeyhole:
      return "KEYHOLE";
    case EventCode::kXyKeyhole:
      return "XY_KEYHOLE";
    case EventCode::kLag:
      return "LAG";
    case EventCode::kWrap:
      return "WRAP";
    case EventCode::kWrapRange:
      return "WRAP_RANGE";
    case EventCode::kLimit:
      return "LIMIT";
    case EventCode::kEnd:
      return "END";
  }
  return "?";
}

const char* strategy_name(Strategy s) {
  switch (s) {
    case Strategy::kDirect:
      return "direct";
    case Strategy::kPassThrough:
      return "keyhole pass-through (slew-limited)";
    case Strategy::kFlip:
      return "keyhole flip (over the top)";
  }
  return "?";
}

meridian::time::TaiNs PassPlan::t_end() const { return size() == 0 ? t0() : at(t0(), size() - 1); }

PassPlan plan_pass(const MountConfig& mount, const PointingModel& model, const std::string& target,
                   meridian::time::TaiNs t0, const std::vector<Direction>& dirs, bool refracted,
                   double axis1_now) {
  PassPlan p;
  p.target = target;
  for (auto& a : p.axis) a.t0 = t0;
  const std::size_t n = dirs.size();
  if (n < 2) {
    p.feasible = false;
    p.events.push_back(
        {Severity::kSerious, EventCode::kShort, "predict table of " + target + " has fewer than 2 rows", t0, t0});
    return p;
  }
  p.target_dir.reserve(n);
  std::size_t k_tca = 0;
  for (std::size_t k = 0; k < n; ++k) {
    p.target_dir.push_back(refracted ? dirs[k] : refract(dirs[k], mount.refa_rad, mount.refb_rad));
    if (p.target_dir[k].u > p.target_dir[k_tca].u) k_tca = k;
  }
  p.max_el_rad = std::asin(std::clamp(p.target_dir[k_tca].u, -1.0, 1.0));
  p.culmination = at(t0, k_tca);
  const bool azel = mount.kind == MountKind::kAzEl;

  // The required (unlimited) axis trajectory of a branch: AZEL azimuth continuous through the pass.
  auto required = [&](bool flip_after_tca) {
    std::array<std::vector<double>, 2> r{std::vector<double>(n), std::vector<double>(n)};
    double prev = axis1_now;
    for (std::size_t k = 0; k < n; ++k) {
      const auto a = axes_from_direction(mount.kind, p.target_dir[k], prev, flip_after_tca && k > k_tca);
      r[0][k] = a[0];
      r[1][k] = a[1];
      prev = a[0];
    }
    return r;
  };
  auto evaluate = [&](Candidate& c) {
    c.axes[0] = shape(c.req[0], mount.limits[0], mount.plan_margin);
    if (azel && c.strategy != Strategy::kDirect) {
      // Elevation in the vertical plane the limited azimuth points in: the closest the antenna can come
      // to the target with that azimuth (beyond 90 deg when the azimuth lags by more than a quarter turn,
      // which only an over-the-top mount can follow).
      std::vector<double> el(n);
      for (std::size_t k = 0; k < n; ++k) {
        const auto& d = p.target_dir[k];
        const double along = d.e * std::sin(c.axes[0][k]) + d.n * std::cos(c.axes[0][k]);
        el[k] = std::atan2(d.u, along);
      }
      c.axes[1] = shape(el, mount.limits[1], mount.plan_margin);
    } else {
      c.axes[1] = shape(c.req[1], mount.limits[1], mount.plan_margin);
    }
    c.error.resize(n);
    c.error_max = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      c.error[k] = separation(direction_from_axes(mount.kind, c.axes[0][k], c.axes[1][k]), p.target_dir[k]);
      c.error_max = std::max(c.error_max, c.error[k]);
    }
  };

  Candidate best;
  best.req = required(false);
  // Stretches the required trajectory cannot be followed in (1 s central differences).
  for (int i = 0; i < 2; ++i) {
    const auto& r = best.req[static_cast<std::size_t>(i)];
    const auto& lim = mount.limits[static_cast<std::size_t>(i)];
    auto rate = [&](std::size_t k) {
      const std::size_t a = k == 0 ? 0 : k - 1, b = std::min(k + 1, n - 1);
      return (r[b] - r[a]) / static_cast<double>(b - a);
    };
    auto accel = [&](std::size_t k) { return k == 0 || k + 1 == n ? 0.0 : r[k + 1] - 2 * r[k] + r[k - 1]; };
    // One announcement per stretch above a limit, with the worst value in it.
    auto announce = [&](EventCode code, const std::function<double(std::size_t)>& value, double limit,
                        const char* unit) {
      for (const auto& [a, b] : stretches(n, [&](std::size_t k) { return std::abs(value(k)) > limit; })) {
        double worst = 0;
        for (std::size_t k = a; k <= b; ++k) worst = std::max(worst, std::abs(value(k)));
        p.events.push_back({Severity::kSerious, code,
                            "axis " + std::to_string(i + 1) + " needs " + fmt("%.2f", worst * kRadToDeg) +
                                " " + unit + ", above its " + fmt("%.2f", limit * kRadToDeg),
                            at(t0, a), at(t0, b)});
      }
    };
    announce(EventCode::kRate, rate, lim.max_rate_rad_s, "deg/s");
    announce(EventCode::kAccel, accel, lim.max_accel_rad_s2, "deg/s^2");
  }

  const bool keyhole = azel && p.max_el_rad > mount.keyhole_el_rad;
  best.strategy = keyhole ? Strategy::kPassThrough : Strategy::kDirect;
  evaluate(best);
  if (keyhole) {
    // Over the top: after culmination the other branch (az + 180, 180 - el), so the azimuth need not turn
    // half a revolution. Possible when the elevation axis reaches 180 deg minus the lowest elevation after
    // it.
    double need = 0.0;
    for (std::size_t k = k_tca + 1; k < n; ++k)
      need = std::max(need, kPi - std::asin(std::clamp(p.target_dir[k].u, -1.0, 1.0)));
    if (need <= mount.limits[1].max_rad) {
      Candidate flip;
      flip.strategy = Strategy::kFlip;
      flip.req = required(true);
      evaluate(flip);
      if (flip.error_max < best.error_max) best = std::move(flip);
    }
    p.events.push_back({Severity::kInfo, EventCode::kKeyhole,
                        "culmination at " + fmt("%.2f deg elevation", p.max_el_rad * kRadToDeg) +
                            " above the " + fmt("%.1f deg keyhole: ", mount.keyhole_el_rad * kRadToDeg) +
                            strategy_name(best.strategy) +
                            fmt(", largest planned error %.3f mrad", best.error_max * 1e3),
                        at(t0, k_tca), at(t0, k_tca)});
  }
  p.strategy = best.strategy;
  // Stretches the plan follows only approximately (keyholes, XY horizon keyholes, rate limits).
  for (const auto& [a, b] : stretches(n, [&](std::size_t k) { return best.error[k] > kAnnounceErrorRad; })) {
    double worst = 0;
    for (std::size_t k = a; k <= b; ++k) worst = std::max(worst, best.error[k]);
    const bool horizon = !azel && std::abs(p.target_dir[a].n) > 0.9;
    p.events.push_back(
        {worst > 1e-3 ? Severity::kSerious : Severity::kWarning, horizon ? EventCode::kXyKeyhole : EventCode::kLag,
         (horizon ? std::string("X/Y horizon keyhole: ") : std::string("rate-limited stretch: ")) +
             fmt("pointing error up to %.3f mrad", worst * 1e3),
         at(t0, a), at(t0, b)});
  }

  // Cable wrap: the whole number of turns that puts the whole pass inside the azimuth range, nearest to
  // where the axis is now; chosen once, before the pass, so it never unwinds mid-pass.
  if (azel) {
    const auto [lo_it, hi_it] = std::minmax_element(best.axes[0].begin(), best.axes[0].end());
    const double lo = *lo_it, hi = *hi_it;
    const auto& lim = mount.limits[0];
    int chosen = 0;
    bool fits = false;
    double best_cost = 1e300;
    for (int turns = -3; turns <= 3; ++turns) {
      const double off = 2 * kPi * turns;
      const bool ok = lo + off >= lim.min_rad && hi + off <= lim.max_rad;
      const double overflow = std::max(0.0, lim.min_rad - lo - off) + std::max(0.0, hi + off - lim.max_rad);
      const double cost = (ok ? 0.0 : 1e6 + overflow) + std::abs(best.axes[0][0] + off - axis1_now);
      if (cost < best_cost) {
        best_cost = cost;
        chosen = turns;
        fits = ok;
      }
    }
    for (auto& v : best.axes[0]) v += 2 * kPi * chosen;
    p.wrap_turns = chosen;
    p.events.push_back({fits ? Severity::kInfo : Severity::kSerious, fits ? EventCode::kWrap : EventCode::kWrapRange,
                        fits ? fmt("azimuth sector %.1f .. %.1f deg for the whole pass",
                                   (lo + 2 * kPi * chosen) * kRadToDeg, (hi + 2 * kPi * chosen) * kRadToDeg)
                             : fmt("azimuth travel %.1f deg does not fit the %.1f deg cable-wrap range",
                                   (hi - lo) * kRadToDeg, (lim.max_rad - lim.min_rad) * kRadToDeg),
                        t0, at(t0, n - 1)});
    if (!fits) p.feasible = false;
  }

  // The pointing model turns the true axis angles into the encoder angles to demand.
  for (auto& a : p.axis) a.angle_rad.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const auto enc = apply_model(model, {best.axes[0][k], best.axes[1][k]});
    p.axis[0].angle_rad[k] = enc[0];
    p.axis[1].angle_rad[k] = enc[1];
  }
  for (int i = 0; i < 2; ++i) {
    const auto& v = p.axis[static_cast<std::size_t>(i)].angle_rad;
    const auto& lim = mount.limits[static_cast<std::size_t>(i)];
    for (const auto& [a, b] :
         stretches(n, [&](std::size_t k) { return v[k] < lim.min_rad || v[k] > lim.max_rad; })) {
      p.events.push_back({Severity::kSerious, EventCode::kLimit,
                          "axis " + std::to_string(i + 1) +
                              fmt(" beyond its software limits %.1f .. %.1f deg (held at the limit)",
                                  lim.min_rad * kRadToDeg, lim.max_rad * kRadToDeg),
                          at(t0, a), at(t0, b)});
      p.feasible = false;
    }
  }
  p.planned_error_max_rad = best.error_max;
  for (const auto& e : p.events) {
    if (e.code == EventCode::kRate || e.code == EventCode::kAccel) p.feasible = p.feasible && best.error_max <= 1e-3;
  }
  return p;
}

}  // namespace meridian::pointing
