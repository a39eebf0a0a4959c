// Targets and predict tables from target requests.
#include "predict_core.hpp"

#include <cmath>
#include <cstdio>
#include <functional>
#include <optional>

#include "astro/elements.hpp"
#include "astro/sgp4.hpp"
#include "astro/sky.hpp"
#include "dds/fields.hpp"

namespace meridian::predict {

namespace ma = meridian::astro;
namespace fields = meridian::dds::fields;
using meridian::time::kNsPerSecond;
using meridian::time::TaiNs;

struct Target::Impl {
  Request r;
  ma::GeodeticSite site;
  ma::Weather weather;
  std::string name;
  std::optional<ma::Sgp4> sat;
  ma::PredictPoint fixed{};
  std::vector<ma::PredictPoint> env;
  double interpolation_error = 0;
  std::string warning;
};

Target::Target() : impl_(std::make_unique<Impl>()) {}
Target::~Target() = default;
Target::Target(Target&&) noexcept = default;
Target& Target::operator=(Target&&) noexcept = default;
const std::string& Target::name() const { return impl_->name; }
TargetKind Target::kind() const { return impl_->r.kind; }
const std::vector<ma::PredictPoint>& Target::env_rows() const { return impl_->env; }
double Target::interpolation_error_rad() const { return impl_->interpolation_error; }
const std::string& Target::warning() const { return impl_->warning; }

bool Target::has_range() const {
  switch (impl_->r.kind) {
    case TargetKind::kStar:
    case TargetKind::kFixedAzEl:
    case TargetKind::kFixedXy:
    case TargetKind::kXy:
      return false;
    default:
      return true;
  }
}

namespace {
/// Why an ENV or X/Y message is too coarse for the beam ("" when it is not, or the beam is not known).
std::string spacing_warning(const Request& r, int spacing_min, std::size_t points, double error_rad,
                            const char* method, const char* advice) {
  if (!(r.beamwidth_rad > 0)) return "";
  if (std::isnan(error_rad))
    return r.source + ": " + std::to_string(spacing_min) + " min spacing, only " + std::to_string(points) +
           " points: the interpolation's error cannot be estimated (six are needed)";
  if (error_rad <= 0.1 * r.beamwidth_rad) return "";
  char b[400];
  std::snprintf(b, sizeof b,
                "%s: %d min spacing, the %s interpolation errs by about %.3f deg, more than a tenth of the "
                "%.3f deg beam%s",
                r.source.c_str(), spacing_min, method, error_rad * 180 / M_PI, r.beamwidth_rad * 180 / M_PI,
                advice);
  return b;
}
}  // namespace

std::string Target::resolve(const Request& r, const ma::GeodeticSite& site, const ma::Weather& weather,
                            Target& out) {
  out = Target{};
  auto& t = *out.impl_;
  t.r = r;
  t.site = site;
  t.weather = weather;
  if (const std::string why = fields::first_of(fields::too_long("name", r.name),
                                               fields::too_long("text", r.text, fields::kMaxText));
      !why.empty())
    return why;
  try {
    switch (r.kind) {
      case TargetKind::kTle:
      case TargetKind::kOmm: {
        const auto sets =
            r.kind == TargetKind::kTle ? ma::parse_tle(r.source, r.text) : ma::parse_omm(r.source, r.text);
        const ma::ElementSet* e = nullptr;
        for (const auto& s : sets) {
          if (r.norad == 0 || s.norad == r.norad) {
            e = &s;
            break;
          }
        }
        if (!e) return "no element set for NORAD " + std::to_string(r.norad) + " in " + r.source;
        t.sat.emplace(*e);
        if (t.sat->init_error() != ma::Sgp4Error::kNone && t.sat->init_error() != ma::Sgp4Error::kSubOrbital)
          return "SGP4 refuses NORAD " + std::to_string(e->norad) + ": " +
                 ma::sgp4_error_text(t.sat->init_error());
        t.name = r.name.empty() ? (e->name.empty() ? "NORAD " + std::to_string(e->norad) : e->name) : r.name;
        return "";
      }
      case TargetKind::kEnv: {
        const auto env = ma::parse_env(r.source, r.text);
        t.name = r.name.empty() ? env.satellite : r.name;
        t.env = ma::predict_table_from_env(env, r.env_interpolation);
        t.interpolation_error = ma::env_interpolation_error(env, r.env_interpolation);
        const bool angles = r.env_interpolation == ma::EnvInterpolation::kAngles;
        const double vec = angles ? ma::env_interpolation_error(env, ma::EnvInterpolation::kVector) : 0.0;
        t.warning = spacing_warning(
            r, env.spacing_min, env.vectors.size(), t.interpolation_error, angles ? "angle" : "vector",
            angles && vec <= 0.1 * r.beamwidth_rad ? " (the vector interpolation would not)"
                                                   : "; closer vectors are needed");
        return "";
      }
      case TargetKind::kXy: {
        // Angles only: the report's angle interpolation is the only one the message allows.
        const auto xy = ma::parse_xy(r.source, r.text);
        t.name = r.name.empty() ? xy.satellite : r.name;
        t.env = ma::predict_table_from_xy(xy);
        t.interpolation_error = ma::xy_interpolation_error(xy);
        t.warning = spacing_warning(r, xy.spacing_min, xy.points.size(), t.interpolation_error, "angle",
                                    "; closer points are needed (or ENV vectors, interpolated as vectors)");
        return "";
      }
      case TargetKind::kStar:
        if (const std::string why =
                fields::first_of(fields::not_finite("ra_rad", r.ra_rad),
                                 fields::outside("dec_rad", r.dec_rad, -M_PI / 2, M_PI / 2, "rad"),
                                 fields::outside("pm_ra_rad_yr", r.pm_ra_rad_yr, -1e-3, 1e-3, "rad/yr"),
                                 fields::outside("pm_dec_rad_yr", r.pm_dec_rad_yr, -1e-3, 1e-3, "rad/yr"));
            !why.empty())
          return "star: " + why;
        t.name = r.name.empty() ? "star" : r.name;
        return "";
      case TargetKind::kSun:
        t.name = r.name.empty() ? "Sun" : r.name;
        return "";
      case TargetKind::kMoon:
        t.name = r.name.empty() ? "Moon" : r.name;
        return "";
      case TargetKind::kCircular: {
        const auto& c = r.circular;
        if (const std::string why = fields::first_of(
                fields::outside("circular_height_km", c.height_km, 80, 50000, "km"),
                fields::outside("circular_cross_track_km", c.cross_track_km, -5000, 5000, "km"),
                fields::not_finite("circular_track_az_rad", c.track_az_rad));
            !why.empty())
          return "circular orbit: " + why;
        t.name = r.name.empty() ? "circular " + std::to_string(c.height_km) + " km" : r.name;
        return "";
      }
      case TargetKind::kFixedAzEl:
      case TargetKind::kFixedXy: {
        const double lim1 = r.kind == TargetKind::kFixedXy ? M_PI / 2 : 1e3;
        if (const std::string why =
                fields::first_of(fields::outside("fixed1_rad", r.fixed1_rad, -lim1, lim1, "rad"),
                                 fields::outside("fixed2_rad", r.fixed2_rad, -M_PI / 2, M_PI / 2, "rad"));
            !why.empty())
          return "fixed position: " + why;
        if (r.kind == TargetKind::kFixedAzEl) {
          const double c = std::cos(r.fixed2_rad);
          const ma::Look l = ma::look_from_env(c * std::sin(r.fixed1_rad), c * std::cos(r.fixed1_rad),
                                               std::sin(r.fixed2_rad));
          t.fixed = {0, l.az_rad, l.el_rad, l.x_rad, l.y_rad, 0, 0};
        } else {
          const ma::Look l = ma::look_from_xy(r.fixed1_rad, r.fixed2_rad);
          t.fixed = {0, l.az_rad, l.el_rad, r.fixed1_rad, r.fixed2_rad, 0, 0};
        }
        t.name = r.name.empty() ? "fixed" : r.name;
        return "";
      }
    }
  } catch (const std::exception& e) {
    return e.what();
  }
  return "unknown target kind " + std::to_string(static_cast<int>(r.kind));
}

LookStatus Target::look(TaiNs t, ma::PredictPoint& p, std::string& why) const {
  const auto& x = *impl_;
  switch (x.r.kind) {
    case TargetKind::kTle:
    case TargetKind::kOmm: {
      const auto err = ma::satellite_look(*x.sat, x.site, t, p);
      if (err == ma::Sgp4Error::kNone) return LookStatus::kOk;
      why = "SGP4 at " + meridian::time::iso_utc(t) + ": " + ma::sgp4_error_text(err);
      return err == ma::Sgp4Error::kDecayed ? LookStatus::kDecayed : LookStatus::kFailed;
    }
    case TargetKind::kEnv:
    case TargetKind::kXy:
      for (const auto& row : x.env) {
        if (row.tai == t) {
          p = row;
          return LookStatus::kOk;
        }
      }
      why = std::string(x.r.kind == TargetKind::kEnv ? "the ENV" : "the X/Y") + " table has no row at " +
            meridian::time::iso_utc(t);
      return LookStatus::kFailed;
    case TargetKind::kStar:
      p = ma::star_look(x.r.ra_rad, x.r.dec_rad, x.r.pm_ra_rad_yr, x.r.pm_dec_rad_yr, x.site, t, x.weather);
      return LookStatus::kOk;
    case TargetKind::kSun:
    case TargetKind::kMoon: {
      auto at = [&](TaiNs u) {
        return x.r.kind == TargetKind::kSun ? ma::sun_look(x.site, u, x.weather)
                                            : ma::moon_look(x.site, u, x.weather);
      };
      p = at(t);
      // Range rate from the neighbouring half-seconds (the Sun and the Moon move slowly enough for this).
      p.range_rate_km_s = at(t + kNsPerSecond / 2).range_km - at(t - kNsPerSecond / 2).range_km;
      return LookStatus::kOk;
    }
    case TargetKind::kCircular:
      p = ma::circular_look(x.r.circular, t);
      return LookStatus::kOk;
    case TargetKind::kFixedAzEl:
    case TargetKind::kFixedXy:
      p = x.fixed;
      p.tai = t;
      return LookStatus::kOk;
  }
  why = "unknown target kind";
  return LookStatus::kFailed;
}

std::vector<ma::Pass> Target::passes(TaiNs from, TaiNs to, double mask) const {
  const auto& x = *impl_;
  switch (x.r.kind) {
    case TargetKind::kTle:
    case TargetKind::kOmm:
      return ma::satellite_passes(*x.sat, x.site, from, to, mask);
    case TargetKind::kEnv:
    case TargetKind::kXy: {
      // An ENV or X/Y message is one pass: AOS and LOS where it is above the mask inside the window.
      ma::Pass pass;
      const ma::PredictPoint* best = nullptr;
      for (const auto& p : x.env) {
        if (p.tai < from || p.tai > to || p.el_rad < mask) continue;
        if (!best) pass.aos = p.tai;
        pass.los = p.tai;
        if (!best || p.el_rad > best->el_rad) best = &p;
      }
      if (!best) return {};
      pass.tca = best->tai;
      pass.max_el_rad = best->el_rad;
      return {pass};
    }
    case TargetKind::kFixedAzEl:
    case TargetKind::kFixedXy:
      return {};
    default: {
      // Stars, the Sun, the Moon, circular orbits: a scan every 2 min (5 s for a circular LEO pass).
      const TaiNs step = (x.r.kind == TargetKind::kCircular ? 5 : 120) * kNsPerSecond;
      const auto el = [&](TaiNs t) {
        ma::PredictPoint p;
        std::string why;
        return look(t, p, why) == LookStatus::kFailed ? -M_PI : p.el_rad;
      };
      return ma::passes_of(el, from, to, mask, step);
    }
  }
}

namespace {
std::string check_span(const Request& request, const Table& out, TaiNs now) {
  if (out.rows.empty()) return "the table is empty";
  const TaiNs first = out.rows.front().tai, last = out.rows.back().tai;
  if (request.to != 0 && (first > request.from + kNsPerSecond || last + kNsPerSecond < request.to))
    return "the table covers " + meridian::time::iso_utc(first) + " .. " + meridian::time::iso_utc(last) +
           ", not the span asked for (" + meridian::time::iso_utc(request.from) + " .. " +
           meridian::time::iso_utc(request.to) + ")";
  if (now != 0 && last < now)
    return "the table (" + meridian::time::iso_utc(first) + " .. " + meridian::time::iso_utc(last) +
           ") lies wholly before now (" + meridian::time::iso_utc(now) + "): nothing ahead to fly";
  return "";
}
}  // namespace

namespace {
std::string build_rows(const Request& request, const ma::GeodeticSite& site, Table& out,
                       const ma::Weather& weather, double mask) {
  // Emptied, not replaced: a caller that keeps its Table (the service) keeps its buffers.
  out.target.clear();
  out.rows.clear();
  out.warning.clear();
  // Times from the wire: within 1970..2200, so that spans and offsets are differences that fit.
  const auto in_range = [](const char* field, TaiNs t) {
    return t >= 0 && t <= meridian::time::kLatestTai
               ? std::string()
               : std::string(field) + " = " + std::to_string(t) + " ns is outside 1970..2200";
  };
  if (const std::string why =
          fields::first_of(in_range("from_tai_ns", request.from), in_range("to_tai_ns", request.to),
                           in_range("circular_tca_tai_ns", request.circular.tca));
      !why.empty())
    return why;
  if (request.kind == TargetKind::kCircular &&
      std::abs(request.circular.tca - request.from) > 86400 * kNsPerSecond)
    return "circular_tca_tai_ns: the pass's closest approach lies more than a day from from_tai_ns";
  Target target;
  if (const std::string why = Target::resolve(request, site, weather, target); !why.empty()) return why;
  out.target = target.name();
  if (request.kind == TargetKind::kEnv || request.kind == TargetKind::kXy) {
    out.rows = target.env_rows();
    out.warning = target.warning();
    if (static_cast<long>(out.rows.size()) > kMaxRows)
      return std::string(request.kind == TargetKind::kEnv ? "ENV" : "X/Y") + " pass longer than 20000 s";
    return "";
  }
  TaiNs from = request.from, to = request.to;
  if (to != 0) {
    if (to < from) return "to_tai_ns is before from_tai_ns";
  } else {
    if (request.kind == TargetKind::kFixedAzEl || request.kind == TargetKind::kFixedXy)
      return "a fixed position needs an explicit span";
    // No end given: the next pass above the mask, found within a day of `from`.
    const auto passes = target.passes(from, from + 86400 * kNsPerSecond, mask);
    if (passes.empty()) return "no pass above the mask within a day of " + meridian::time::iso_utc(from);
    from = passes.front().aos;
    to = passes.front().los;
  }
  if ((to - from) / kNsPerSecond + 1 > kMaxRows)
    return request.to != 0 ? "span longer than 20000 s: request a pass, not a day"
                           : "the pass (rise to set) is longer than 20000 s: give an explicit span";
  for (TaiNs t = from; t <= to; t += kNsPerSecond) {
    ma::PredictPoint p;
    std::string why;
    if (target.look(t, p, why) != LookStatus::kOk) return why;
    out.rows.push_back(p);
  }
  return "";
}

}  // namespace

std::string build_table(const Request& request, const ma::GeodeticSite& site, Table& out,
                        const ma::Weather& weather, double mask, TaiNs now) {
  const std::string why = build_rows(request, site, out, weather, mask);
  return why.empty() ? check_span(request, out, now) : why;
}

}  // namespace meridian::predict
