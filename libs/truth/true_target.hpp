// The simulated sky: the true target of a scenario (element set, star, circular orbit or ENV vectors),
// run independently of the predicts and with the errors the scenario injects (a time error; the RF axis
// misaligned from the mechanical axis), and the antenna's true RF axis from its true axis angles and the
// simulated mount's geometric errors. Pure.
#pragma once
#include <array>
#include <memory>
#include <string>

#include "config.pb.h"
#include "pointing/mount.hpp"
#include "scenario.pb.h"
#include "time/tai.hpp"

namespace meridian::truth {

class TrueTarget {
 public:
  /// Throws std::runtime_error naming the field when the spec is unusable.
  TrueTarget(const meridian::scenario::TruthSpec& spec, const meridian::config::Station& station);
  ~TrueTarget();
  /// The apparent direction of the target at t; false when it cannot be computed (SGP4 failure, outside
  /// the ENV span).
  bool direction(meridian::time::TaiNs t, meridian::pointing::Direction& out) const;
  /// Where the RF axis points for the true axis angles.
  meridian::pointing::Direction rf_axis(double axis1_rad, double axis2_rad) const;
  /// The target's offset from the RF axis (rad on the sky): along the direction axis 1 moves the beam and
  /// along the direction axis 2 moves it, for the true axis angles.
  void offsets(double axis1_rad, double axis2_rad, const meridian::pointing::Direction& target,
               double& dx_rad, double& dy_rad) const;
  /// Moves scenario time 0 to `epoch` (a real-time run fixes it once its station is up): a circular orbit's
  /// closest approach and a drifting time error move with it; element sets, stars and ENV vectors are in
  /// absolute time and stay. Throws std::invalid_argument for an epoch more than a day from the current
  /// one (a real-time start moves it by seconds).
  void set_epoch(meridian::time::TaiNs epoch);
  meridian::time::TaiNs epoch() const;
  /// Blanked (scenario loss of signal) at scenario time t_s.
  bool blanked(double t_s) const;
  /// The scenario's override of the receiver noise (mrad), or negative.
  double noise_override_mrad() const;
  const std::string& name() const { return name_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string name_;
};

}  // namespace meridian::truth
