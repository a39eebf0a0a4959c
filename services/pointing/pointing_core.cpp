// Pointing core.
#include "pointing_core.hpp"

#include <erfa.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "config/station.hpp"
#include "time/tai.hpp"

namespace meridian::pointing {

PointingParams PointingParams::from_station(const meridian::config::Station& s) {
  using meridian::config::kDegToRad;
  PointingParams p;
  p.mount.kind = s.mount().type() == meridian::config::XY ? MountKind::kXy : MountKind::kAzEl;
  for (int i = 0; i < 2; ++i)
    p.mount.limits[static_cast<std::size_t>(i)] = meridian::config::axis_limits_rad(s, i);
  const auto& pt = s.pointing();
  p.mount.keyhole_el_rad = pt.keyhole_el_deg() * kDegToRad;
  p.mount.plan_margin = pt.plan_margin();
  constexpr double kArcsec = kDegToRad / 3600.0;
  const auto& m = pt.model();
  p.model = {m.ia_arcsec() * kArcsec,   m.ie_arcsec() * kArcsec, m.ca_arcsec() * kArcsec,
             m.npae_arcsec() * kArcsec, m.an_arcsec() * kArcsec, m.aw_arcsec() * kArcsec,
             m.ecec_arcsec() * kArcsec, m.tf_arcsec() * kArcsec};
  p.elevation_mask_rad = s.site().elevation_mask_deg() * kDegToRad;
  p.interpolation =
      pt.interpolation() == meridian::config::LINEAR ? Interpolation::kLinear : Interpolation::kCubic;
  if (pt.encoder_correction_deg_size() == 2)
    p.encoder_correction_rad = {pt.encoder_correction_deg(0) * kDegToRad,
                                pt.encoder_correction_deg(1) * kDegToRad};
  p.scan_velocity_rad_s = pt.scan_velocity_deg_s() * kDegToRad;
  p.scan_radius_rad = pt.scan_radius_deg() * kDegToRad;
  const auto& w = s.weather();
  if (w.pressure_hpa() > 0.0) {
    eraRefco(w.pressure_hpa(), w.temperature_c(), w.relative_humidity(), w.wavelength_um(), &p.mount.refa_rad,
             &p.mount.refb_rad);
  }
  return p;
}

PointingCore::PointingCore(const PointingParams& params) : p_(params) {}

std::string PointingCore::load(const std::string& target, const std::vector<TableRow>& rows, bool refracted,
                               double axis1_now, meridian::time::TaiNs now) {
  if (rows.size() < 2) return "predict table of '" + target + "' has fewer than two rows";
  if (now != 0 && rows.back().tai < now)
    return "predict table of '" + target + "' spans " + meridian::time::iso_utc(rows.front().tai) + " .. " +
           meridian::time::iso_utc(rows.back().tai) + ", wholly before now (" + meridian::time::iso_utc(now) +
           "): nothing ahead to fly, the antenna does not move";
  std::vector<Direction> dirs;
  dirs.reserve(rows.size());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const auto& r = rows[k];
    if (!std::isfinite(r.az_rad) || !std::isfinite(r.el_rad))
      return "predict table of '" + target + "': row " + std::to_string(k) + " is not finite";
    if (k > 0 && r.tai - rows[k - 1].tai != 1'000'000'000LL)
      return "predict table of '" + target + "': row " + std::to_string(k) +
             " is not 1 s after the row before";
    dirs.push_back(direction_from_azel(r.az_rad, r.el_rad));
  }
  scan_.reset();
  plan_ = plan_pass(p_.mount, p_.model, target, rows.front().tai, dirs, refracted, axis1_now);
  constexpr double kUp = 0.5 * 0.017453292519943295;  // a table ending this far above the mask ends mid-pass
  if (rows.back().el_rad > p_.elevation_mask_rad + kUp) {
    char text[200];
    std::snprintf(text, sizeof text,
                  "the table ends at %s with the target at %.1f deg elevation: the antenna holds at the last "
                  "point from then",
                  meridian::time::iso_utc(rows.back().tai).c_str(), rows.back().el_rad * 57.29577951308232);
    plan_->events.push_back({Severity::kWarning, EventCode::kEnd, text, rows.back().tai, rows.back().tai});
  }
  return "";
}

void PointingCore::clear() {
  plan_.reset();
  scan_.reset();
}

std::string PointingCore::start_scan(meridian::time::TaiNs t, double v, double r) {
  if (const std::string why = SpiralScan::check(v, r, "value[0]", "value[1]"); !why.empty()) return why;
  if (v == 0) v = p_.scan_velocity_rad_s;
  if (r == 0) r = p_.scan_radius_rad;
  if (!(v > 0) || !(r > 0) || !std::isfinite(v) || !std::isfinite(r))
    return "scan needs a velocity and a radius > 0 (none given and no station default)";
  scan_.emplace(v, r);
  scan_t0_ = t;
  scan_v_ = v;
  scan_r_ = r;
  return "";
}

Demand PointingCore::step(meridian::time::TaiNs t) {
  Demand d;
  if (!plan_ || plan_->size() < 2) return d;
  d.valid = true;
  // Outside the span the command holds the first (pre-positioning before AOS) or the last point.
  const double span_s = static_cast<double>(plan_->size() - 1);
  const double ts = meridian::time::seconds(t - plan_->t0()) + time_bias_s_;
  const double tc = std::clamp(ts, 0.0, span_s);
  d.tracking = ts >= 0.0 && ts <= span_s;
  const meridian::time::TaiNs t_eval =
      plan_->t0() + meridian::time::nanoseconds(tc) - meridian::time::nanoseconds(time_bias_s_);
  for (std::size_t i = 0; i < 2; ++i) {
    ProgramParams pp;
    pp.time_bias_s = time_bias_s_;
    pp.position_bias_rad = position_bias_[i];
    pp.encoder_correction_rad = p_.encoder_correction_rad[i];
    pp.min_rad = p_.mount.limits[i].min_rad;
    pp.max_rad = p_.mount.limits[i].max_rad;
    pp.interpolation = p_.interpolation;
    const ProgramSample s = position_program(plan_->axis[i], pp, t_eval, 0.0);
    auto& a = d.axis[i];
    // The encoder correction constant: the 1972 report's servo error E_xm = X'_pm - X_em + X_corr, so the
    // servo is given X'_pm + X_corr to follow.
    a.position_rad = s.command_rad + p_.encoder_correction_rad[i];
    a.velocity_rad_s = d.tracking ? s.rate_rad_s : 0.0;
    a.accel_rad_s2 = d.tracking ? s.accel_rad_s2 : 0.0;
    d.limited = d.limited || s.limited;
  }
  if (scan_) {
    const double ts_scan = meridian::time::seconds(t - scan_t0_);
    if (ts_scan > scan_->duration_s()) {
      scan_.reset();
    } else {
      double ox = 0, oy = 0, vx = 0, vy = 0;
      scan_->offset(ts_scan, ox, oy);
      scan_->rate(ts_scan, vx, vy);
      // Offsets on the sky: across the secondary axis they need 1/cos of its angle on the primary axis.
      const double c = std::max(0.1, std::abs(std::cos(d.axis[1].position_rad)));
      d.axis[0].position_rad += ox / c;
      d.axis[0].velocity_rad_s += vx / c;
      d.axis[1].position_rad += oy;
      d.axis[1].velocity_rad_s += vy;
      d.scanning = true;
      for (std::size_t i = 0; i < 2; ++i) {
        const auto& lim = p_.mount.limits[i];
        if (d.axis[i].position_rad > lim.max_rad || d.axis[i].position_rad < lim.min_rad) {
          d.axis[i].position_rad = std::clamp(d.axis[i].position_rad, lim.min_rad, lim.max_rad);
          d.limited = true;
        }
      }
    }
  }
  return d;
}

}  // namespace meridian::pointing
