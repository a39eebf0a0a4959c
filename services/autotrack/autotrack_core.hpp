// The autotrack service's pure core: receiver error voltages to angular track errors (error sensitivity
// from the station file), validity from lock and AGC; and the acquisition sequence (spiral scan about the
// predicted position until the AGC crosses the threshold, then AUTOTRACK or AUGMENT). No DDS, no clocks.
#pragma once
#include <array>
#include <optional>
#include <string>

#include "config.pb.h"
#include "time/tai.hpp"

namespace meridian::autotrack {

struct AutotrackParams {
  double sensitivity_v_per_rad = 500.0;
  double agc_threshold_v = 6.5;
  double error_limit_v = 10.0;
  double scan_velocity_rad_s = 0.0;  // acquisition defaults (the pointing section's)
  double scan_radius_rad = 0.0;
  static AutotrackParams from_station(const meridian::config::Station& station);
};

struct ReceiverIn {
  double error_x_v = 0, error_y_v = 0, agc_v = 0;
  bool lock = false;
};

/// Why a track error is not valid. Mirrors meridian::msg::TrackCause (idl/track.idl) in order.
enum class TrackCause { kValid = 0, kNonFinite = 1, kNoLock = 2, kLowAgc = 3, kSaturated = 4 };
const char* cause_text(TrackCause c);

struct Track {
  bool valid = false;
  TrackCause cause = TrackCause::kNonFinite;
  std::array<double, 2> axis_rad{0, 0};  // axis frame
  std::array<double, 2> sky_rad{0, 0};
};

/// Volts to angles: sky error = volts / sensitivity; axis 1 takes 1/cos(axis 2) of it (moving axis 1 by d
/// moves the beam by d cos(axis 2) on the sky, for both AZEL and X-Y mounts).
Track convert(const AutotrackParams& p, const ReceiverIn& r, double axis2_rad);

/// Mirrors meridian::msg::AcquirePhase (idl/track.idl) in order.
enum class Phase { kIdle = 0, kStarting = 1, kScanning = 2, kAcquired = 3, kFailed = 4 };
const char* phase_name(Phase p);

/// The mode an acquisition ends in.
enum class ThenMode { kAutotrack = 0, kAugment = 1 };

/// What the node must send this tick.
struct AcquireActions {
  bool program = false;     // servo to PROGRAM (the scan rides on the pointing command)
  bool scan_start = false;  // pointing: start the spiral
  bool scan_stop = false;
  std::optional<ThenMode> mode;  // servo mode to command now
  std::string announce;  // what happened, for the state and the log
};

class Acquisition {
 public:
  /// Starts the scan; returns "" or why refused.
  std::string start(meridian::time::TaiNs t, ThenMode then, double scan_duration_s);
  void stop() { phase_ = Phase::kIdle; }
  /// One receiver sample: consecutive valid samples (3) end the scan.
  AcquireActions step(meridian::time::TaiNs t, const Track& track);
  Phase phase() const { return phase_; }

 private:
  Phase phase_ = Phase::kIdle;
  ThenMode then_ = ThenMode::kAutotrack;
  meridian::time::TaiNs t0_ = 0, deadline_ = 0;
  int valid_run_ = 0;
};

}  // namespace meridian::autotrack
