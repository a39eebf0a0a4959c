// Pass planning before AOS: the predict table's directions become axis tables at 1 s for the position
// program, with the cable-wrap sector (AZEL), the zenith keyhole strategy (AZEL) or the horizon keyholes
// (XY) chosen, the pointing model and refraction applied, and every infeasible stretch (rate,
// acceleration, software limits, wrap range) announced with its times. Not for the periodic path.
#pragma once
#include <array>
#include <string>
#include <vector>

#include "control/shaper.hpp"
#include "pointing/mount.hpp"
#include "pointing/position_program.hpp"
#include "time/tai.hpp"

namespace meridian::pointing {

struct MountConfig {
  MountKind kind = MountKind::kAzEl;
  std::array<meridian::control::AxisLimitsRad, 2> limits{};
  double keyhole_el_rad = 1.4835;  // AZEL: a pass culminating above this (85 deg) is a keyhole pass
  double plan_margin = 0.9;        // planned rates and accelerations stay within this share of the maxima
  double refa_rad = 0.0, refb_rad = 0.0;  // refraction for geometric predicts (0: none)
};

enum class Strategy { kDirect = 0, kPassThrough = 1, kFlip = 2 };
const char* strategy_name(Strategy s);

/// Mirrors meridian::msg::Severity (idl/common.idl): a plan's announcements are INFO, WARNING or SERIOUS.
enum class Severity { kInfo = 0, kWarning = 1, kSerious = 2 };

/// What an announcement is about. Mirrors meridian::msg::PlanEventCode (idl/pointing.idl) in order.
enum class EventCode {
  kShort = 0,      // the predict table has fewer than two rows
  kRate = 1,       // a stretch needs more than an axis's maximum rate
  kAccel = 2,      // ... or acceleration
  kKeyhole = 3,    // AZEL: culmination above the zenith keyhole, and the strategy chosen
  kXyKeyhole = 4,  // X-Y: a horizon keyhole stretch followed approximately
  kLag = 5,        // a rate-limited stretch followed approximately
  kWrap = 6,       // AZEL: the cable-wrap sector of the whole pass
  kWrapRange = 7,  // ... does not fit the cable-wrap range
  kLimit = 8,      // an axis beyond its software limits (held at the limit)
  kEnd = 9,        // the table ends with the target still up: the antenna holds at its last point
};
/// "SHORT", "RATE", ... (the code without the IDL prefix).
const char* event_code_name(EventCode c);

/// An announcement of the plan: what will happen, when, before it does.
struct PlanEvent {
  Severity severity = Severity::kInfo;
  EventCode code = EventCode::kShort;
  std::string text;
  meridian::time::TaiNs from = 0, to = 0;
};

struct PassPlan {
  std::string target;
  std::array<AxisPredict, 2> axis{};  // demanded axis angles at 1 s (model applied)
  std::vector<Direction> target_dir;  // apparent target direction at each sample
  Strategy strategy = Strategy::kDirect;
  int wrap_turns = 0;       // AZEL: turns added to the azimuth
  double max_el_rad = 0.0;  // culmination (AZEL: elevation; XY: 90 deg - |angle from X|)
  meridian::time::TaiNs culmination = 0;
  double planned_error_max_rad = 0.0;  // largest error the plan itself accepts (keyholes, limits)
  bool feasible = true;                // every sample within limits and the plan within the maxima
  std::vector<PlanEvent> events;
  meridian::time::TaiNs t0() const { return axis[0].t0; }
  meridian::time::TaiNs t_end() const;
  std::size_t size() const { return axis[0].angle_rad.size(); }
};

/// Plans a pass. `dirs` are the target's directions at 1 s from t0 (apparent when `refracted`, else
/// geometric, refracted here with the mount's coefficients); `axis1_now_rad` is where axis 1 is now (the
/// wrap sector is the one nearest it that holds the whole pass).
PassPlan plan_pass(const MountConfig& mount, const PointingModel& model, const std::string& target,
                   meridian::time::TaiNs t0, const std::vector<Direction>& dirs, bool refracted,
                   double axis1_now_rad);

}  // namespace meridian::pointing
