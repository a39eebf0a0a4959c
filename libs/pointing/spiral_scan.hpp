// The 1972 report's acquisition scan (section 3.4): an Archimedes spiral X = a z cos(w z), Y = a z sin(w z)
// with z = sqrt(t), so that the tangential velocity stays near v, of 2 1/2 turns out to r_max. Pure; safe
// in the periodic path.
#pragma once
#include <string>

namespace meridian::pointing {

struct SpiralScan {
  /// v: tangential velocity (rad/s), r_max: outer radius (rad). Exact constants of the 1972 report's
  /// derivation: a w = 2 v and a z_max = r_max with w z_max = 5 pi give a = sqrt(2/(5 pi)) sqrt(v r_max)
  /// (the 1972 report's 0.36) and w = sqrt(10 pi) sqrt(v / r_max) (its 5.6).
  SpiralScan(double v_rad_s, double r_max_rad);
  /// The largest velocity and radius a scan is asked for (no antenna scans faster or wider).
  static constexpr double kMaxVelocityRadS = 0.2;
  static constexpr double kMaxRadiusRad = 0.2;  // 11.5 deg
  /// Why a scan asked for with velocity v and radius r is refused ("" when it is not): each finite and in
  /// [0, max], 0 meaning the station's default. The fields are named as the asker knows them.
  static std::string check(double v, double r, const char* v_field, const char* r_field);
  /// Offset (rad) added to the command t seconds after the scan started; zero after it ends.
  void offset(double t_s, double& x_rad, double& y_rad) const;
  /// Rate of the offset (rad/s), for the servo's feed-forward.
  void rate(double t_s, double& vx_rad_s, double& vy_rad_s) const;
  double duration_s() const { return z_max_ * z_max_; }
  double a() const { return a_; }
  double omega() const { return w_; }

 private:
  double a_ = 0, w_ = 0, z_max_ = 0;
};

}  // namespace meridian::pointing
