// Test harness: the servo core closing the loop around the simulated hardware in lockstep, in one
// process (the same cores the processes run, without DDS and TCP between them).
#pragma once
#include <optional>
#include <complex>
#include <functional>
#include <string>

#include "config/station.hpp"
#include "hardware_sim.hpp"
#include "servo_core.hpp"

namespace meridian::testing {

class ClosedLoop {
 public:
  /// An empty station means deploy/stations/sim40.pbtxt.
  explicit ClosedLoop(const std::string& station = {}, double rate_hz = 0.0, double axis1_rad = 0.1745,
                      double axis2_rad = 0.349,
                      const std::function<void(meridian::config::Station&)>& edit = {})
      : file_(meridian::config::load_station(
            station.empty() ? std::string(MERIDIAN_SOURCE_DIR) + "/deploy/stations/sim40.pbtxt" : station)),
        station_(edited(file_.station, edit)),
        params_(meridian::servo::ServoParams::from_station(station_, rate_hz)),
        core_(params_),
        hw_(station_, params_.period_s, kEpoch) {
    hw_.set_initial_angles(axis1_rad, axis2_rad);
  }

  /// One lockstep tick. `measurement_offset_rad` is subtracted from axis 1's encoder before the servo
  /// sees it (loop-gain injection); `corrupt` may spoil the input.
  meridian::servo::ServoOutput tick(double measurement_offset_rad = 0.0,
                                    const std::function<void(meridian::servo::ServoInput&)>& corrupt = {}) {
    const auto f = hw_.frame(true);
    meridian::servo::ServoInput in;
    in.now = f.tai_ns();
    in.encoder_tai = f.tai_ns();
    in.watchdog_tripped = f.watchdog_tripped();
    in.interlock_open = f.has_health() && !f.health().interlocks_ok();
    for (int i = 0; i < 2; ++i) {
      auto& a = in.axis[static_cast<std::size_t>(i)];
      a.angle_rad = f.axis(i).encoder_rad() - (i == 0 ? measurement_offset_rad : 0.0);
      a.tach_v = f.axis(i).tach_v();
      a.limit_pos = f.axis(i).limit_pos();
      a.limit_neg = f.axis(i).limit_neg();
    }
    if (corrupt) corrupt(in);
    last_in_ = in;
    const auto out = core_.step(in);
    meridian::hw::DriveCommand c;
    c.set_answers_tick(f.tick());
    for (const auto& o : out.axis) {
      auto* a = c.add_axis();
      a->set_valve_ma(o.valve_ma);
      a->set_brake_release(o.brake_release);
      a->set_enable(o.enable);
    }
    if (send_drive_) hw_.apply(c);
    hw_.advance();
    return out;
  }
  void run(double seconds) {
    for (int k = 0; k < static_cast<int>(std::lround(seconds / params_.period_s)); ++k) tick();
  }
  std::optional<meridian::servo::Cause> request(meridian::servo::ServoMode mode, double v1 = 0.0, double v2 = 0.0) {
    return core_.request(meridian::servo::ModeRequest{mode, {v1, v2}}, 0);
  }
  double angle(int axis) const { return hw_.axis(axis).state().load_angle_rad; }
  double rate(int axis) const { return hw_.axis(axis).state().load_rate_rad_s; }
  double t() const { return static_cast<double>(hw_.tick()) * params_.period_s; }
  void cut_drive(bool cut) { send_drive_ = !cut; }
  meridian::servo::ServoCore& core() { return core_; }
  meridian::sim::HardwareSim& hw() { return hw_; }
  const meridian::servo::ServoParams& params() const { return params_; }
  const meridian::servo::ServoInput& last_input() const { return last_in_; }

  /// Open-loop gain of axis 1 at omega, measured by injecting a sinusoid at the encoder input of the
  /// servo and comparing what comes back around the loop: L = -X2/X1 (DFT over whole cycles).
  std::complex<double> loop_gain(double omega_rad_s, double amplitude_rad) {
    const double T = params_.period_s;
    const int n0 = static_cast<int>(4.0 / T);
    const int n1 = n0 + static_cast<int>(std::lround(6 * 2 * M_PI / omega_rad_s / T));
    std::complex<double> x1 = 0, x2 = 0;
    const int start = static_cast<int>(hw_.tick());
    for (int k = 0; k < n1; ++k) {
      const double ts = (start + k) * T;
      const double d = amplitude_rad * std::sin(omega_rad_s * ts);
      const auto out = tick(d);
      if (k >= n0) {
        const std::complex<double> e = std::exp(std::complex<double>(0, -omega_rad_s * ts));
        x1 += out.axis[0].error_rad * e;        // controller input: e + d
        x2 += (out.axis[0].error_rad - d) * e;  // what the loop returns: e
      }
    }
    return -x2 / x1;
  }

  static constexpr meridian::time::TaiNs kEpoch = 1'767'225'637'000'000'000LL;  // 2026-01-01 TAI

 private:
  static meridian::config::Station edited(meridian::config::Station s,
                                          const std::function<void(meridian::config::Station&)>& edit) {
    if (edit) edit(s);
    return s;
  }
  meridian::config::StationFile file_;
  meridian::config::Station station_;
  meridian::servo::ServoParams params_;
  meridian::servo::ServoCore core_;
  meridian::sim::HardwareSim hw_;
  meridian::servo::ServoInput last_in_{};
  bool send_drive_ = true;
};

}  // namespace meridian::testing
