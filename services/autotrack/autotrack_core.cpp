// Autotrack core.
#include "autotrack_core.hpp"

#include <cmath>

#include "config/station.hpp"

namespace meridian::autotrack {

AutotrackParams AutotrackParams::from_station(const meridian::config::Station& s) {
  AutotrackParams p;
  p.sensitivity_v_per_rad = s.receiver().error_sensitivity_v_per_mrad() * 1e3;
  p.agc_threshold_v = s.autotrack().agc_threshold_v();
  p.error_limit_v = s.receiver().error_limit_v();
  p.scan_velocity_rad_s = s.pointing().scan_velocity_deg_s() * meridian::config::kDegToRad;
  p.scan_radius_rad = s.pointing().scan_radius_deg() * meridian::config::kDegToRad;
  return p;
}

const char* cause_text(TrackCause c) {
  switch (c) {
    case TrackCause::kValid:
      return "valid";
    case TrackCause::kNonFinite:
      return "non-finite receiver sample";
    case TrackCause::kNoLock:
      return "receiver not locked";
    case TrackCause::kLowAgc:
      return "AGC below the threshold";
    case TrackCause::kSaturated:
      return "error channel saturated";
  }
  return "?";
}

Track convert(const AutotrackParams& p, const ReceiverIn& r, double axis2) {
  Track t;
  if (!std::isfinite(r.error_x_v) || !std::isfinite(r.error_y_v) || !std::isfinite(r.agc_v) ||
      !std::isfinite(axis2)) {
    t.cause = TrackCause::kNonFinite;
    return t;
  }
  t.sky_rad = {r.error_x_v / p.sensitivity_v_per_rad, r.error_y_v / p.sensitivity_v_per_rad};
  const double c = std::max(0.05, std::abs(std::cos(axis2)));
  t.axis_rad = {t.sky_rad[0] / c, t.sky_rad[1]};
  if (!r.lock) {
    t.cause = TrackCause::kNoLock;
  } else if (r.agc_v < p.agc_threshold_v) {
    t.cause = TrackCause::kLowAgc;
  } else if (std::abs(r.error_x_v) >= 0.999 * p.error_limit_v ||
             std::abs(r.error_y_v) >= 0.999 * p.error_limit_v) {
    t.cause = TrackCause::kSaturated;
  } else {
    t.valid = true;
    t.cause = TrackCause::kValid;
  }
  return t;
}

const char* phase_name(Phase p) {
  switch (p) {
    case Phase::kIdle:
      return "IDLE";
    case Phase::kStarting:
      return "STARTING";
    case Phase::kScanning:
      return "SCANNING";
    case Phase::kAcquired:
      return "ACQUIRED";
    case Phase::kFailed:
      return "FAILED";
  }
  return "?";
}

std::string Acquisition::start(meridian::time::TaiNs t, ThenMode then, double duration_s) {
  if (!(duration_s > 0) || !std::isfinite(duration_s)) return "scan has no duration";
  then_ = then;
  t0_ = t;
  deadline_ = t + meridian::time::nanoseconds(duration_s + 1.0);
  valid_run_ = 0;
  phase_ = Phase::kStarting;
  return "";
}

AcquireActions Acquisition::step(meridian::time::TaiNs t, const Track& track) {
  AcquireActions a;
  switch (phase_) {
    case Phase::kStarting:
      a.program = true;
      a.scan_start = true;
      a.announce = "scan started about the predicted position";
      phase_ = Phase::kScanning;
      break;
    case Phase::kScanning:
      valid_run_ = track.valid ? valid_run_ + 1 : 0;
      if (valid_run_ >= 3) {
        a.scan_stop = true;
        a.mode = then_;
        a.announce = std::string("signal acquired: AGC above the threshold, ") +
                     (then_ == ThenMode::kAutotrack ? "AUTOTRACK" : "AUGMENT");
        phase_ = Phase::kAcquired;
      } else if (t > deadline_) {
        a.scan_stop = true;
        a.announce = "no signal during the whole scan: acquisition failed";
        phase_ = Phase::kFailed;
      }
      break;
    default:
      break;
  }
  return a;
}

}  // namespace meridian::autotrack
