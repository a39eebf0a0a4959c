// Predict tables from target requests.
#include "predict_core.hpp"

#include <cmath>

#include "astro/elements.hpp"
#include "astro/sgp4.hpp"
#include "astro/sky.hpp"

namespace meridian::predict {

namespace ma = meridian::astro;

std::string build_table(const Request& r, const ma::GeodeticSite& site, Table& out) {
  out = Table{};
  if (r.kind != TargetKind::kEnv) {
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
        for (auto t = r.from; t <= r.to; t += meridian::time::kNsPerSecond) {
          out.rows.push_back(r.kind == TargetKind::kStar  ? ma::star_look(r.ra_rad, r.dec_rad, 0, 0, site, t)
                             : r.kind == TargetKind::kSun ? ma::sun_look(site, t)
                                                          : ma::moon_look(site, t));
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
