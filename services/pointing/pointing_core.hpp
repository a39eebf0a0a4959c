// The pointing service's pure core: a predict table in, a pass plan (wrap, keyhole, model, feasibility)
// made before AOS, then at every servo tick the axis command (position, velocity, acceleration) from the
// 1972 position program with the operator's time and position biases and the spiral scan on top.
// No DDS, no clocks.
#pragma once
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "config.pb.h"
#include "pointing/pass_plan.hpp"
#include "pointing/spiral_scan.hpp"

namespace meridian::pointing {

struct PointingParams {
  MountConfig mount;
  PointingModel model;
  Interpolation interpolation = Interpolation::kCubic;
  std::array<double, 2> encoder_correction_rad{0.0, 0.0};
  double scan_velocity_rad_s = 0.0;  // spiral defaults
  double scan_radius_rad = 0.0;
  double elevation_mask_rad = 0.0;  // a table ending above this ends mid-pass

  /// From a validated station file (mount, pointing block, weather for refraction).
  static PointingParams from_station(const meridian::config::Station& station);
};

struct TableRow {
  meridian::time::TaiNs tai = 0;
  double az_rad = 0, el_rad = 0;
};

struct AxisDemand {
  double position_rad = 0, velocity_rad_s = 0, accel_rad_s2 = 0;
};

struct Demand {
  bool valid = false;     // a plan exists
  bool tracking = false;  // inside the plan's span (otherwise holding at its first or last point)
  bool scanning = false;
  bool limited = false;  // a mount limit clamped the command
  std::array<AxisDemand, 2> axis{};
};

class PointingCore {
 public:
  explicit PointingCore(const PointingParams& params);

  /// Plans a new table (replacing the old plan); rows at 1 s. Returns "" or why it cannot be planned;
  /// a refused table leaves the old plan. A table that ends before `now` (station time, 0: unknown) is
  /// refused: there is nothing ahead to fly. A table that ends with the target still above the mask is
  /// planned with an END announcement: the antenna holds at its last point from then.
  std::string load(const std::string& target, const std::vector<TableRow>& rows, bool refracted,
                   double axis1_now_rad, meridian::time::TaiNs now = 0);
  void clear();

  void set_time_bias(double seconds) { time_bias_s_ = seconds; }
  void set_position_bias(double axis1_rad, double axis2_rad) { position_bias_ = {axis1_rad, axis2_rad}; }
  /// Starts the spiral about the current command at t (v, r_max > 0, else the station defaults).
  std::string start_scan(meridian::time::TaiNs t, double v_rad_s, double r_max_rad);
  void stop_scan() { scan_.reset(); }

  /// The command at station time t. Safe in the periodic path.
  Demand step(meridian::time::TaiNs t);

  const PassPlan* plan() const { return plan_ ? &*plan_ : nullptr; }
  double time_bias_s() const { return time_bias_s_; }
  const std::array<double, 2>& position_bias() const { return position_bias_; }
  bool scanning() const { return scan_.has_value(); }
  double scan_velocity() const { return scan_v_; }
  double scan_radius() const { return scan_r_; }
  const PointingParams& params() const { return p_; }

 private:
  PointingParams p_;
  std::optional<PassPlan> plan_;
  double time_bias_s_ = 0.0;
  std::array<double, 2> position_bias_{0.0, 0.0};
  std::optional<SpiralScan> scan_;
  meridian::time::TaiNs scan_t0_ = 0;
  double scan_v_ = 0, scan_r_ = 0;
};

}  // namespace meridian::pointing
