// TargetRequest <-> Request.
#include "predict_wire.hpp"

namespace meridian::predict {

namespace msg = meridian::msg;
static_assert(static_cast<int>(msg::TARGET_TLE) == static_cast<int>(TargetKind::kTle));
static_assert(static_cast<int>(msg::TARGET_MOON) == static_cast<int>(TargetKind::kMoon));
static_assert(static_cast<int>(msg::TARGET_FIXED_XY) == static_cast<int>(TargetKind::kFixedXy));
static_assert(static_cast<int>(msg::TARGET_CIRCULAR) == static_cast<int>(TargetKind::kCircular));
static_assert(static_cast<int>(msg::TARGET_XY) == static_cast<int>(TargetKind::kXy));

Request from_wire(const msg::TargetRequest& r) {
  Request q;
  q.kind = static_cast<TargetKind>(static_cast<int>(r.kind()));
  q.name = r.name();
  q.text = r.text();
  q.norad = r.norad();
  q.ra_rad = r.ra_rad();
  q.dec_rad = r.dec_rad();
  q.pm_ra_rad_yr = r.pm_ra_rad_yr();
  q.pm_dec_rad_yr = r.pm_dec_rad_yr();
  q.fixed1_rad = r.fixed1_rad();
  q.fixed2_rad = r.fixed2_rad();
  q.circular.height_km = r.circular_height_km();
  q.circular.cross_track_km = r.circular_cross_track_km();
  q.circular.track_az_rad = r.circular_track_az_rad();
  q.circular.tca = r.circular_tca_tai_ns();
  q.from = r.from_tai_ns();
  q.to = r.to_tai_ns();
  return q;
}

msg::TargetRequest to_wire(const Request& q) {
  msg::TargetRequest r;
  r.kind(static_cast<msg::TargetKind>(static_cast<int>(q.kind)));
  r.name(q.name);
  r.text(q.text);
  r.norad(static_cast<std::int32_t>(q.norad));
  r.ra_rad(q.ra_rad);
  r.dec_rad(q.dec_rad);
  r.pm_ra_rad_yr(q.pm_ra_rad_yr);
  r.pm_dec_rad_yr(q.pm_dec_rad_yr);
  r.fixed1_rad(q.fixed1_rad);
  r.fixed2_rad(q.fixed2_rad);
  r.circular_height_km(q.circular.height_km);
  r.circular_cross_track_km(q.circular.cross_track_km);
  r.circular_track_az_rad(q.circular.track_az_rad);
  r.circular_tca_tai_ns(q.circular.tca);
  r.from_tai_ns(q.from);
  r.to_tai_ns(q.to);
  return r;
}

}  // namespace meridian::predict
