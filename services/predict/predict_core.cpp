// Predict tables from target requests.
#include "predict_core.hpp"

#include <cmath>
#include <functional>

#include "astro/elements.hpp"
#include "astro/sgp4.hpp"
#include "astro/sky.hpp"

namespace meridian::predict {

namespace ma = meridian::astro;

std::string build_table(const Request& request, const ma::GeodeticSite& site, Table& out,
                        const ma::Weather& weather, double mask) {
  out = Table{};
  Request r = request;
  // No end given: the next pass above the mask, found within a day of `from`.
  auto next_pass = [&](const std::function<double(meridian::time::TaiNs)>& el,
                       meridian::time::TaiNs step) -> std::string {
    const auto passes = ma::passes_of(el, r.from, r.from + 86400 * meridian::time::kNsPerSecond, mask, step);
    if (passes.empty()) return "no pass above the mask within a day of " + meridian::time::iso_utc(r.from);
    r.from = passes.front().aos;
    r.to = passes.front().los;
    return "";
  };
  if (r.kind != TargetKind::kEnv && r.to != 0) {
    if (r.to < r.from) return "to is before from";
    if ((r.to - r.from) / meridian::time::kNsPerSecond + 1 > kMaxRows)
      return "span longer than 20000 s: request a pass, not a day";
  }
  try {
    switch (r.kind) {
      case TargetKind::kTle:
      case TargetKind::kOmm: {
        const auto sets =
            r.kind == TargetKind::kTle ? ma::parse_tle("request", r.text) : ma::parse_omm("request", r.text);
        const ma::ElementSet* e = nullptr;
        for (const auto& s : sets) {
          if (r.norad == 0 || s.norad == r.norad) {
            e = &s;
            break;
          }
        }
        if (!e) return "no element set for NORAD " + std::to_string(r.norad);
        const ma::Sgp4 sat(*e);
        if (sat.init_error() != ma::Sgp4Error::kNone && sat.init_error() != ma::Sgp4Error::kSubOrbital) {
          return std::string("SGP4: ") + ma::sgp4_error_text(sat.init_error());
        }
        out.target =
            r.name.empty() ? (e->name.empty() ? "NORAD " + std::to_string(e->norad) : e->name) : r.name;
        if (r.to == 0) {
          const std::string why = next_pass(
              [&](meridian::time::TaiNs t) {
                ma::PredictPoint p;
                return ma::satellite_look(sat, site, t, p) == ma::Sgp4Error::kNone ? p.el_rad : -M_PI;
              },
              10 * meridian::time::kNsPerSecond);
          if (!why.empty()) return why;
          if ((r.to - r.from) / meridian::time::kNsPerSecond + 1 > kMaxRows)
            return "pass longer than 20000 s";
        }
        for (auto t = r.from; t <= r.to; t += meridian::time::kNsPerSecond) {
          ma::PredictPoint p;
          const auto err = ma::satellite_look(sat, site, t, p);
          if (err != ma::Sgp4Error::kNone)
            return "SGP4 at " + meridian::time::iso_utc(t) + ": " + ma::sgp4_error_text(err);
          out.rows.push_back(p);
        }
        return "";
      }
      case TargetKind::kEnv: {
        const auto env = ma::parse_env("request", r.text);
        out.target = r.name.empty() ? env.satellite : r.name;
        out.rows = ma::predict_table_from_env(env);
        if (static_cast<long>(out.rows.size()) > kMaxRows) return "ENV pass longer than 20000 s";
        return "";
      }
      case TargetKind::kStar:
      case TargetKind::kSun:
      case TargetKind::kMoon: {
        if (r.kind == TargetKind::kStar &&
            (!std::isfinite(r.ra_rad) || !std::isfinite(r.dec_rad) || std::abs(r.dec_rad) > M_PI / 2)) {
          return "star coordinates must be finite, |dec| <= 90 deg";
        }
        out.target = r.name.empty() ? (r.kind == TargetKind::kSun    ? "Sun"
                                       : r.kind == TargetKind::kMoon ? "Moon"
                                                                     : "star")
                                    : r.name;
        const auto look = [&](meridian::time::TaiNs t) {
          return r.kind == TargetKind::kStar  ? ma::star_look(r.ra_rad, r.dec_rad, 0, 0, site, t, weather)
                 : r.kind == TargetKind::kSun ? ma::sun_look(site, t, weather)
                                              : ma::moon_look(site, t, weather);
        };
        if (r.to == 0) {
          const std::string why = next_pass([&](meridian::time::TaiNs t) { return look(t).el_rad; },
                                            120 * meridian::time::kNsPerSecond);
          if (!why.empty()) return why;
          if ((r.to - r.from) / meridian::time::kNsPerSecond + 1 > kMaxRows) {
            return "the pass (rise to set) is longer than 20000 s: give an explicit span";
          }
        }
        for (auto t = r.from; t <= r.to; t += meridian::time::kNsPerSecond) out.rows.push_back(look(t));
        return "";
      }
      case TargetKind::kCircular: {
        const auto& c = r.circular;
        if (!(c.height_km > 80 && c.height_km < 50000) || !std::isfinite(c.cross_track_km) ||
            std::abs(c.cross_track_km) > 5000 || !std::isfinite(c.track_az_rad))
          return "circular orbit needs 80 < height_km < 50000, |cross_track_km| <= 5000, a finite track "
                 "azimuth";
        out.target = r.name.empty() ? "circular " + std::to_string(c.height_km) + " km" : r.name;
        if (r.to == 0) {
          const std::string why =
              next_pass([&](meridian::time::TaiNs t) { return ma::circular_look(c, t).el_rad; },
                        5 * meridian::time::kNsPerSecond);
          if (!why.empty()) return why;
        }
        for (auto t = r.from; t <= r.to; t += meridian::time::kNsPerSecond)
          out.rows.push_back(ma::circular_look(c, t));
        return "";
      }
      case TargetKind::kFixedAzEl:
      case TargetKind::kFixedXy: {
        if (r.to == 0) return "a fixed position needs an explicit span";
        if (!std::isfinite(r.fixed1_rad) || !std::isfinite(r.fixed2_rad) ||
            std::abs(r.fixed2_rad) > M_PI / 2 ||
            (r.kind == TargetKind::kFixedXy && std::abs(r.fixed1_rad) > M_PI / 2)) {
          return "fixed position out of range (|el|, |X|, |Y| <= 90 deg)";
        }
        ma::PredictPoint p;
        if (r.kind == TargetKind::kFixedAzEl) {
          const double c = std::cos(r.fixed2_rad);
          const ma::Look l = ma::look_from_env(c * std::sin(r.fixed1_rad), c * std::cos(r.fixed1_rad),
                                               std::sin(r.fixed2_rad));
          p = {0, l.az_rad, l.el_rad, l.x_rad, l.y_rad, 0, 0};
        } else {
          const ma::Look l = ma::look_from_xy(r.fixed1_rad, r.fixed2_rad);
          p = {0, l.az_rad, l.el_rad, r.fixed1_rad, r.fixed2_rad, 0, 0};
        }
        out.target = r.name.empty() ? "fixed" : r.name;
        for (auto t = r.from; t <= r.to; t += meridian::time::kNsPerSecond) {
          p.tai = t;
          out.rows.push_back(p);
        }
        return "";
      }
    }
  } catch (const std::exception& e) {
    return e.what();
  }
  return "unknown target kind";
}

}  // namespace meridian::predict
