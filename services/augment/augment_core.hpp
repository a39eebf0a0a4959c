// The augmentation filter of the 1972 report's section 4.5: G_f(s) = K_f^2 / (s (s + K_f)), K_f = w_c / 10,
// an integrator K_f/s followed by the lag K_f/(s + K_f), each discretised by the bilinear (Tustin)
// transform at the servo rate. Driven by the track error, its output is added to the pointing command in
// AUGMENT. It integrates only while told to (the servo in AUGMENT and the track error valid): otherwise
// it freezes, keeping its state, so PROGRAM -> AUGMENT -> PROGRAM -> AUGMENT resumes where it was and an
// invalid error never winds it up. Pure; safe in the periodic path.
#pragma once
#include <array>

namespace meridian::augment {

class AugmentFilter {
 public:
  AugmentFilter() = default;
  AugmentFilter(double kf_rad_s, double period_s, double limit_rad);
  /// One sample of the error (rad). integrate = false: hold. Returns the correction (rad).
  double step(double error_rad, bool integrate);
  double output() const { return y_; }
  /// Rate of the correction (rad/s), from the lag's state: K_f (y1 - y).
  double rate() const { return kf_ * (y1_ - y_); }
  void reset() { y1_ = y_ = e_prev_ = 0.0; }

 private:
  double kf_ = 0.628, T_ = 0.05, limit_ = 0.01;
  double y1_ = 0.0, y_ = 0.0, e_prev_ = 0.0;
  bool have_prev_ = false;
};

}  // namespace meridian::augment
