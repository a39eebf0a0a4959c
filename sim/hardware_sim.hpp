// The simulated antenna as the hardware protocol sees it: two plant axes, slow health channels, raw
// bursts, and the hardware watchdog. Pure: the node passes commands in and takes frames out.
#pragma once
#include <array>
#include <cstdint>
#include <deque>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "config.pb.h"
#include "hardware.pb.h"
#include "plant.hpp"
#include "time/tai.hpp"

namespace meridian::sim {

class HardwareSim {
 public:
  /// period_s: tick spacing (the servo's period); t0: TAI of tick 0.
  HardwareSim(const meridian::config::Station& station, double period_s, meridian::time::TaiNs t0);

  void set_initial_angles(double axis1_rad, double axis2_rad);
  /// Moves the stamp of tick 0 (before the first advance only): a real-time sim started on command stamps
  /// its frames from when it started, not from when the process did.
  void set_epoch(meridian::time::TaiNs t0) {
    if (tick_ == 0) t0_ = t0;
  }
  /// Frame for the present tick k, stamped t_k.
  meridian::hw::Frame frame(bool lockstep);
  /// Takes a drive command. Invalid ones (non-finite, wrong axis count, answering a future tick) are
  /// refused with the reason and do not feed the watchdog. Returns "" when taken.
  std::string apply(const meridian::hw::DriveCommand& command);
  /// Integrates the plant over [t_k, t_k+1] and moves to tick k+1.
  void advance();
  /// Raw samples of one channel at the requested rate. The supplies and the mains (ac_mains, dc_28v,
  /// dc_p15v, dc_n15v) are answered at once. The plant's channels (tachN, encoderN, dp_motorN, N the
  /// axis) are recorded as the plant moves, from the request's start_tai_ns (0: now; up to kHistoryS
  /// back: a pre-trigger), at a rate up to
  /// the plant's integration rate: nothing is returned then, and the burst comes from take_recorded()
  /// once its last sample is in. A refused request is answered at once with the reason.
  std::optional<meridian::hw::RawBurst> burst(const meridian::hw::BurstRequest& request);
  /// Recordings whose last sample is in, oldest first.
  std::vector<meridian::hw::RawBurst> take_recorded();
  /// Forgets the recordings under way (the link that asked for them is gone).
  void drop_recordings() { recordings_.clear(); }
  static constexpr std::size_t kMaxRecordings = 16;
  static constexpr double kMaxRecordingLeadS = 60.0;
  /// How far back a recording may start (the plant's channels are kept this long), s.
  static constexpr double kHistoryS = 10.0;
  static constexpr double kPressureNoisePa = 2e4;  // the pressure transducers' noise, rms

  std::uint64_t tick() const { return tick_; }
  meridian::time::TaiNs tai() const { return t0_ + static_cast<meridian::time::TaiNs>(tick_) * period_ns_; }
  double period_s() const { return period_s_; }
  bool watchdog_tripped() const { return watchdog_tripped_; }
  const PlantAxisModel& axis(int i) const { return axes_[static_cast<std::size_t>(i)]; }
  /// Seconds of sim time since the last valid drive.
  double since_valid_drive_s() const;

  static constexpr double kWatchdogS = 0.2;

  /// A fault on axis 1 or 2 (PlantAxisModel::inject), or on the plant (axis 0): "mains_v_rms" and
  /// "mains_hz" (the station file's plant fields), "dc_ripple" (factor on the DC supplies' ripple) and
  /// "oil_cooling" (factor on the oil cooler's heat removal; 0: the cooler has failed). Factor 1 undoes it.
  /// Returns what changed; throws std::invalid_argument naming what is wrong.
  std::string inject(int axis, const std::string& parameter, std::optional<double> factor,
                     std::optional<double> value);

 private:
  double sample_channel(const std::string& channel, double t_s, bool& known);
  /// Keeps the plant's channels at stamp t (after an integration step).
  void remember(meridian::time::TaiNs t);
  /// Moves the samples the plant has reached into the recordings; moves finished ones to recorded_.
  void fill_recordings();

  struct PlantSample {
    meridian::time::TaiNs t = 0;
    double v[2][3] = {};  // per axis: tach volts (noise-free), encoder rad, motor differential pressure Pa
  };
  std::deque<PlantSample> history_;
  struct Recording {
    meridian::hw::RawBurst burst;  // the answer being filled
    int axis = 0, kind = 0;        // kind: 0 tach, 1 encoder, 2 motor differential pressure
    std::uint32_t count = 0;
    meridian::time::TaiNs start = 0;
    std::mt19937_64 rng;
    std::normal_distribution<double> noise{0.0, 1.0};
  };
  std::vector<Recording> recordings_;
  std::vector<meridian::hw::RawBurst> recorded_;

  double period_s_;
  meridian::time::TaiNs period_ns_;
  meridian::time::TaiNs t0_;
  std::uint64_t tick_ = 0;
  int substeps_;
  std::array<PlantAxisModel, 2> axes_;
  std::array<double, 2> valve_ma_{0, 0};
  std::array<bool, 2> brake_release_{false, false};
  std::uint64_t last_valid_tick_ = 0;
  bool ever_valid_ = false;
  bool watchdog_tripped_ = true;
  double mains_v_rms_, mains_hz_;
  double nominal_v_rms_, nominal_hz_;
  double dc_ripple_factor_ = 1.0;
  double oil_cooling_factor_ = 1.0;
  double mains_phase_ = 0.0;
  double oil_temp_c_;
  double ambient_c_;             // the air the cooler rejects heat to
  double cooler_effectiveness_;  // nominal; the true one is this times oil_cooling_factor_ (at most 1)
  std::mt19937_64 rng_;
  // The temperature sensors draw from a stream of their own, so that the frames' other noise (and every
  // lockstep run's figures) stays as it was before they were added.
  std::mt19937_64 thermal_rng_;
  std::normal_distribution<double> thermal_noise_{0.0, 1.0};
  // Bursts draw from a stream of their own: one answered at any tick leaves the frames' noise, and with it
  // a lockstep run, unchanged.
  std::mt19937_64 burst_rng_;
  std::uint64_t burst_seed_;
  std::normal_distribution<double> burst_noise_{0.0, 1.0};  // its own: a distribution caches draws
  std::normal_distribution<double> noise_{0.0, 1.0};
};

}  // namespace meridian::sim
