// The 1972 report's antenna position program (section 3.2): predicts at one a second, operator time bias,
// interpolation to the servo rate (the 1972 report's linear formula, or a smooth cubic with continuous
// velocity), position bias, encoder correction constant, the mount's limits and the servo error limit.
// Pure; safe in the periodic path once the table is loaded.
#pragma once
#include <cstdint>
#include <vector>

#include "time/tai.hpp"

namespace meridian::pointing {

enum class Interpolation : std::uint8_t { kLinear = 0, kCubic = 1 };

struct AxisPredict {
  std::vector<double> angle_rad;  // one value a second from t0
  meridian::time::TaiNs t0 = 0;
};

struct ProgramParams {
  double time_bias_s = 0.0;              // T_bias: the predict is read at t + T_bias
  double position_bias_rad = 0.0;        // X_bias
  double encoder_correction_rad = 0.0;   // X_corr
  double min_rad = -1e9, max_rad = 1e9;  // the mount's physical limits
  double error_limit_rad = 1e9;          // largest servo error passed on
  Interpolation interpolation = Interpolation::kLinear;
};

struct ProgramSample {
  bool valid = false;        // the time lies inside the table
  double command_rad = 0.0;  // X'_pm, limited
  double rate_rad_s = 0.0;   // its rate (for feed-forward)
  double accel_rad_s2 = 0.0;
  double error_rad = 0.0;  // E_xm = X'_pm - X_em + X_corr, limited
  bool limited = false;    // the mount limit or the error limit acted
};

/// Evaluates the program for one axis at time t with the encoder reading encoder_rad.
ProgramSample position_program(const AxisPredict& table, const ProgramParams& p, meridian::time::TaiNs t,
                               double encoder_rad);

}  // namespace meridian::pointing
