// The simulated antenna measured the way the 1972 report measures a real one.
#include "plant.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "config/station.hpp"
#include "diag/burst_analysis.hpp"
#include "hardware_sim.hpp"

namespace ms = meridian::sim;

namespace {
const meridian::config::Station& station() {
  static const auto s =
      meridian::config::load_station(std::string(MERIDIAN_SOURCE_DIR) + "/deploy/stations/sim40.pbtxt");
  return s.station;
}
ms::PlantAxisModel axis_model() {
  return ms::PlantAxisModel(meridian::config::plant_axis(station(), 0), ms::AxisLimitsDeg{-85, 85, 1, 2}, 3);
}
constexpr double kDt = 1.0 / 2000;
constexpr double kDeg = M_PI / 180;

// Runs the axis open loop at a fixed valve current until it reaches steady speed.
void run_steady(ms::PlantAxisModel& m, double valve_ma, double seconds) {
  for (int k = 0; k < static_cast<int>(seconds / kDt); ++k) m.step(valve_ma, true, kDt);
}
}  // namespace

TEST(Plant, LockedRotorResonanceIsNearFiveHertz) {
  // Motor held by its brake, structure displaced 0.01 deg: the structure rings at the locked-rotor
  // frequency f = sqrt(k/J_L)/(2 pi) (damped by sqrt(1 - zeta^2)), here 5 Hz from the station file.
  auto m = axis_model();
  ms::AxisState s;
  s.load_angle_rad = 0.01 * kDeg;
  s.brake_level = 1.0;
  s.stuck = true;
  m.set_state(s);
  std::vector<double> crossings;
  double prev = s.load_angle_rad;
  for (int k = 1; k < 4000; ++k) {
    m.step(0.0, false, kDt);
    const double x = m.state().load_angle_rad - m.state().motor_angle_rad;
    if (prev > 0 && x <= 0) crossings.push_back(k * kDt);
    prev = x;
  }
  ASSERT_GE(crossings.size(), 5u);
  const double f = (crossings.size() - 1) / (crossings.back() - crossings.front());
  const double zeta = meridian::config::plant_axis(station(), 0).structure_damping();
  EXPECT_NEAR(f, 5.0 * std::sqrt(1 - zeta * zeta), 0.05);
  EXPECT_EQ(m.state().motor_angle_rad, 0.0);  // the brake held the motor throughout
}

TEST(Plant, BrakesStopTheAxisWithAFiniteDeceleration) {
  // Section 2.5: at constant speed the valve is centred and the brakes applied; the tachometer is sampled
  // at 800 Hz, K_a is the first sample at or below 0.9 V_ave and K_b the first at or below 0.1 V_ave, and
  // the deceleration is the 0.8 v0 lost over (K_b - K_a)/800 s (the 1972 report's expression does the same
  // with a sum over the samples; its OCR is unreadable). The brake and friction torque alone would stop
  // the whole axis at (T_brake + T_coulomb) / (J_motor + J_load); the centred valve adds hydraulic braking
  // through the damping valve, at most up to the crossport relief pressure, and the motor's own inertia is
  // the least it can act on: the measured deceleration lies between those two.
  auto m = axis_model();
  const auto& p = meridian::config::plant_axis(station(), 0);
  m.reset(0.0);
  run_steady(m, 3.0, 3.0);
  const double v_ave = m.tach_clean_v();
  const double w0 = m.state().motor_rate_rad_s;
  ASSERT_GT(w0, 1.0 * kDeg);
  int ka = -1, kb = -1;
  double moving_until = 0;
  for (int k = 0; k < 8000; ++k) {  // 4 s at 2 kHz, sampled every other step: 800 Hz
    m.step(0.0, false, kDt);
    if (m.state().motor_rate_rad_s != 0.0) moving_until = k * kDt;
    if (k % 2 == 1) {
      const double v = m.tach_clean_v();
      if (ka < 0 && v <= 0.9 * v_ave) ka = k / 2;
      if (kb < 0 && v <= 0.1 * v_ave) kb = k / 2;
    }
  }
  ASSERT_GT(kb, ka);
  ASSERT_GE(ka, 0);
  const double decel = 0.8 * w0 / ((kb - ka) / 800.0);
  const double brake = p.brake_torque_nm() + p.coulomb_friction_nm();
  const double most = brake + p.motor_displacement_m3_rad() * p.relief_pressure_pa();
  EXPECT_GT(decel, 0.95 * brake / (p.motor_inertia_kg_m2() + p.load_inertia_kg_m2()));
  EXPECT_LT(decel, 1.05 * most / p.motor_inertia_kg_m2());
  EXPECT_GT(kb - ka, 2);         // a finite deceleration, not an instant stop
  EXPECT_LT(moving_until, 4.0);  // and it does stop
}

TEST(Plant, BreakawayTorqueMeasuredAsInSection2_6) {
  // A small drive builds differential pressure across the stuck motor until its torque D_m dP reaches the
  // static friction; the motor then breaks away. The pressure at breakaway gives the friction back.
  auto m = axis_model();
  const auto& p = meridian::config::plant_axis(station(), 0);
  m.reset(0.0);
  run_steady(m, 0.0, 0.5);  // brake released first: its torque would add to the breakaway
  ASSERT_EQ(m.state().motor_angle_rad, 0.0);
  // 0.1 mA: the pressure it holds against the leakage (about 0.5 MPa) exceeds breakaway; stepped at
  // 10 us so that the pressure is read within 0.1 % of where it broke away.
  double dp_at_break = -1;
  for (int k = 0; k < 100000 && dp_at_break < 0; ++k) {
    m.step(0.1, true, 1e-5);
    if (m.state().motor_angle_rad != 0.0) dp_at_break = m.hydraulics().motor_dp;
  }
  ASSERT_GT(dp_at_break, 0);
  EXPECT_NEAR(p.motor_displacement_m3_rad() * dp_at_break, p.static_friction_nm(),
              0.05 * p.static_friction_nm());
}

TEST(Plant, HydraulicConstantsOfSection2_9AreMeasurable) {
  // Run at 4 deg/s and 1 deg/s, read the pressures and flows, and recover the constants the 1972 report's
  // section 2.9 computes: filter constants, line drops, leakages (two equations, two unknowns), valve gain.
  const auto& p = meridian::config::plant_axis(station(), 0);
  struct Point {
    ms::HydraulicReadings h;
    double w;
  };
  auto measure = [&](double target_rad_s) {
    auto m = axis_model();
    m.reset(0.0);
    // Find the valve current for the target speed (the 1972 report runs the rate loop; bisection here).
    double lo = 0.0, hi = 10.0;
    for (int i = 0; i < 30; ++i) {
      auto t = axis_model();
      t.reset(0.0);
      const double mid = 0.5 * (lo + hi);
      run_steady(t, mid, 2.0);
      (t.state().motor_rate_rad_s < target_rad_s ? lo : hi) = mid;
    }
    run_steady(m, 0.5 * (lo + hi), 3.0);
    return Point{m.hydraulics(), m.state().motor_rate_rad_s};
  };
  const Point a = measure(4 * kDeg), b = measure(1 * kDeg);
  EXPECT_NEAR(a.w, 4 * kDeg, 0.01 * kDeg);
  EXPECT_NEAR(a.h.dp1 / (a.h.q1 * a.h.q1), p.filter1_k(), 1e-6 * p.filter1_k());
  EXPECT_NEAR((a.h.p1 - a.h.p2) / (a.h.q1 * a.h.q1), p.line1_k(), 1e-6 * p.line1_k());
  EXPECT_NEAR((a.h.p5 - a.h.dp2) / (a.h.q2 * a.h.q2), p.line2_k(), 1e-6 * p.line2_k());
  // Q1 - D_m w = L_m P3 + L_d (P3 - P4), at two speeds.
  const double ra = a.h.q1 - p.motor_displacement_m3_rad() * a.w,
               rb = b.h.q1 - p.motor_displacement_m3_rad() * b.w;
  const double a11 = a.h.p3, a12 = a.h.p3 - a.h.p4, a21 = b.h.p3, a22 = b.h.p3 - b.h.p4;
  const double det = a11 * a22 - a12 * a21;
  const double lm = (ra * a22 - a12 * rb) / det, ld = (a11 * rb - a21 * ra) / det;
  EXPECT_NEAR(lm, p.motor_leakage_m3_s_pa(), 0.1 * p.motor_leakage_m3_s_pa());
  EXPECT_NEAR(ld, p.damping_leakage_m3_s_pa(), 0.1 * p.damping_leakage_m3_s_pa());
  const double ks = a.h.q1 / (a.h.valve_current_ma * std::sqrt(a.h.p2 - a.h.p3));
  EXPECT_NEAR(ks, p.valve_gain(), 0.03 * p.valve_gain());
  // K_h = w_m / I_v, the velocity gain the servo's feed-forward assumes nominally.
  EXPECT_NEAR(b.w / b.h.valve_current_ma, station().servo().velocity_gain_rad_s_ma(),
              0.2 * station().servo().velocity_gain_rad_s_ma());
}

TEST(Plant, TachometerGainMeasuredAsInSection2_3) {
  // Constant speed; 500 tach and encoder samples at 100 Hz; gain = mean volts over mean rate.
  auto m = axis_model();
  m.reset(0.0);
  run_steady(m, 2.0, 3.0);
  double v_sum = 0, v2_sum = 0;
  const double th0 = m.encoder_rad();
  for (int k = 0; k < 500; ++k) {
    for (int j = 0; j < 20; ++j) m.step(2.0, true, kDt);
    const double v = m.tach_v();
    v_sum += v;
    v2_sum += v * v;
  }
  const double rate = (m.encoder_rad() - th0) / 5.0;
  const double v_ave = v_sum / 500;
  const double gain = v_ave / rate;
  EXPECT_NEAR(gain, meridian::config::plant_axis(station(), 0).tach_gain_v_rad_s(), 0.01 * gain);
  const double ripple_rms = std::sqrt(std::max(0.0, v2_sum / 500 - v_ave * v_ave));
  EXPECT_NEAR(ripple_rms / v_ave, meridian::config::plant_axis(station(), 0).tach_ripple_frac(), 0.005);
}

TEST(Plant, EncoderIsQuantised) {
  auto m = axis_model();
  m.reset(0.123456789);
  const double lsb = 2 * M_PI / std::ldexp(1.0, 20);
  EXPECT_NEAR(std::remainder(m.encoder_rad(), lsb), 0.0, 1e-12);
  EXPECT_LE(std::abs(m.encoder_rad() - 0.123456789), lsb / 2 + 1e-15);
}

TEST(HardwareSim, WatchdogSetsBrakesWithin200Ms) {
  ms::HardwareSim hw(station(), 0.05, 1'767'225'637'000'000'000LL);
  meridian::hw::DriveCommand c;
  c.set_answers_tick(0);
  for (int i = 0; i < 2; ++i) {
    auto* a = c.add_axis();
    a->set_valve_ma(2.0);
    a->set_brake_release(true);
    a->set_enable(true);
  }
  EXPECT_EQ(hw.apply(c), "");
  hw.advance();
  EXPECT_FALSE(hw.frame(true).watchdog_tripped());
  for (int k = 0; k < 3; ++k) hw.advance();  // 200 ms after the last valid drive
  hw.advance();
  EXPECT_TRUE(hw.frame(true).watchdog_tripped());
  for (int k = 0; k < 20; ++k) hw.advance();
  EXPECT_TRUE(hw.frame(true).axis(0).brake_engaged());
}

TEST(HardwareSim, RefusesNonFiniteAndStaleDrives) {
  ms::HardwareSim hw(station(), 0.05, 1'767'225'637'000'000'000LL);
  meridian::hw::DriveCommand c;
  c.set_answers_tick(0);
  c.add_axis()->set_valve_ma(NAN);
  c.add_axis()->set_valve_ma(0.0);
  EXPECT_NE(hw.apply(c).find("non-finite"), std::string::npos);
  for (int k = 0; k < 5; ++k) hw.advance();
  c.mutable_axis(0)->set_valve_ma(1.0);
  EXPECT_NE(hw.apply(c).find("stale"), std::string::npos);
  c.set_answers_tick(99);
  EXPECT_NE(hw.apply(c).find("future"), std::string::npos);
}

TEST(HardwareSim, AcMainsBurstMeasuredAsInSection2_1) {
  // 300 samples at 12 kHz of the simulated mains, measured by the 1972 report's section 2.1 method
  // (libs/diag, itself tested on exact sines): 120 V within 0.2 % (noise included), 60 Hz within one sample.
  ms::HardwareSim hw(station(), 0.05, 1'767'225'637'000'000'000LL);
  meridian::hw::BurstRequest r;
  r.set_channel("ac_mains");
  r.set_rate_hz(12000);
  r.set_count(300);
  const auto b = *hw.burst(r);
  ASSERT_EQ(b.samples_size(), 300);
  const auto f = meridian::diag::ac_figures({b.samples().begin(), b.samples().end()}, 12000);
  ASSERT_TRUE(f.valid) << f.why;
  EXPECT_NEAR(f.v_rms, station().plant().mains_v_rms(), 0.002 * station().plant().mains_v_rms());
  // f = 12000 / N with N a whole number of samples: one sample either way is the method's 0.5 %.
  EXPECT_NEAR(f.frequency_hz, station().plant().mains_hz(), 12000.0 / 199 - 60.0 + 1e-9);
  r.set_channel("dc_28v");
  const auto d = *hw.burst(r);
  const auto dc = meridian::diag::dc_figures({d.samples().begin(), d.samples().end()});
  EXPECT_NEAR(dc.mean, 28.0, 0.01);
  EXPECT_NEAR(dc.ripple_rms, 0.05, 0.005);
  r.set_channel("nonsense");
  EXPECT_NE(hw.burst(r)->error().find("unknown channel"), std::string::npos);
  r.set_channel("ac_mains");
  r.set_rate_hz(50000);
  EXPECT_FALSE(hw.burst(r)->error().empty());
}

TEST(HardwareSim, PlantChannelsAreRecordedAsThePlantMovesFromTheAskedStamp) {
  // The encoder and the motor pressure at 100 Hz from two ticks ahead while the axis is driven: the
  // burst comes when its last sample is in, stamped from its start, and where a sample falls on a tick
  // the encoder's reads what that tick's frame does.
  ms::HardwareSim hw(station(), 0.05, 1'767'225'637'000'000'000LL);
  const auto t0 = hw.tai();
  meridian::hw::BurstRequest r;
  r.set_request_id(7);
  r.set_channel("encoder1");
  r.set_rate_hz(100);
  r.set_count(40);
  r.set_start_tai_ns(t0 + 100'000'000);
  EXPECT_FALSE(hw.burst(r).has_value());
  r.set_channel("dp_motor1");
  r.set_request_id(8);
  EXPECT_FALSE(hw.burst(r).has_value());
  std::vector<double> frame_encoder;
  std::vector<meridian::hw::RawBurst> got;
  for (std::uint64_t k = 0; k < 14 && got.size() < 2; ++k) {
    meridian::hw::DriveCommand c;
    c.set_answers_tick(hw.tick());
    for (int i = 0; i < 2; ++i) {
      auto* a = c.add_axis();
      a->set_valve_ma(3.0);
      a->set_brake_release(true);
      a->set_enable(true);
    }
    ASSERT_EQ(hw.apply(c), "");
    hw.advance();
    frame_encoder.push_back(hw.frame(true).axis(0).encoder_rad());  // the frame of tick k + 1
    for (auto& b : hw.take_recorded()) got.push_back(b);
  }
  ASSERT_EQ(got.size(), 2u);
  const auto& enc = got[0].request_id() == 7 ? got[0] : got[1];
  const auto& dp = got[0].request_id() == 7 ? got[1] : got[0];
  EXPECT_EQ(enc.first_tai_ns(), t0 + 100'000'000);
  ASSERT_EQ(enc.samples_size(), 40);
  ASSERT_EQ(dp.samples_size(), 40);
  for (int k = 1; k < 40; ++k) EXPECT_GE(enc.samples(k), enc.samples(k - 1));
  EXPECT_GT(enc.samples(39), enc.samples(0));  // it moved while recorded
  // Sample 5 j is at tick 2 + j, whose frame is frame_encoder[1 + j].
  for (int j = 0; j < 8; ++j) EXPECT_EQ(enc.samples(5 * j), frame_encoder[static_cast<std::size_t>(1 + j)]);
  EXPECT_GT(dp.samples(39), 1e5);  // the valve pushes: a pressure builds across the motor

  // A pre-trigger: asked now from 0.4 s ago, the same stamps hold the same encoder counts.
  r.set_request_id(9);
  r.set_channel("encoder1");
  r.set_count(10);
  r.set_start_tai_ns(enc.first_tai_ns() + 100'000'000);
  ASSERT_GE(hw.tai() - r.start_tai_ns(), 100'000'000);
  EXPECT_FALSE(hw.burst(r).has_value());
  const auto again = hw.take_recorded();
  ASSERT_EQ(again.size(), 1u);
  EXPECT_EQ(again[0].first_tai_ns(), r.start_tai_ns());
  for (int k = 0; k < 10; ++k) EXPECT_EQ(again[0].samples(k), enc.samples(10 + k));

  // Refusals say why, at once.
  r.set_channel("encoder3");
  EXPECT_NE(hw.burst(r)->error().find("axis is 1 or 2"), std::string::npos);
  r.set_channel("tach2");
  r.set_rate_hz(5000);
  EXPECT_NE(hw.burst(r)->error().find("above the plant"), std::string::npos);
  r.set_rate_hz(100);
  r.set_start_tai_ns(hw.tai() + 3'600'000'000'000LL);
  EXPECT_NE(hw.burst(r)->error().find("ahead"), std::string::npos);
  r.set_start_tai_ns(0);
  r.set_count(4000);
  for (std::size_t i = 0; i < ms::HardwareSim::kMaxRecordings; ++i) EXPECT_FALSE(hw.burst(r).has_value());
  EXPECT_NE(hw.burst(r)->error().find("under way"), std::string::npos);
  hw.drop_recordings();
  EXPECT_FALSE(hw.burst(r).has_value());
}

TEST(Faults, AFaultChangesTheTruePlantWithinItsRangeAndFactorOneUndoesIt) {
  auto m = axis_model();
  const double nominal = m.params().supply_pressure_pa();
  const std::string said = m.inject("supply_pressure_pa", 0.5, std::nullopt);
  EXPECT_DOUBLE_EQ(m.params().supply_pressure_pa(), 0.5 * nominal);
  EXPECT_NE(said.find("supply_pressure_pa 1.38e+07 -> 6.9e+06 (nominal 1.38e+07)"), std::string::npos)
      << said;
  // A factor is of the nominal value, not of the faulted one: twice 0.5 is 0.5.
  m.inject("supply_pressure_pa", 0.5, std::nullopt);
  EXPECT_DOUBLE_EQ(m.params().supply_pressure_pa(), 0.5 * nominal);
  m.inject("supply_pressure_pa", 1.0, std::nullopt);
  EXPECT_DOUBLE_EQ(m.params().supply_pressure_pa(), nominal);
  m.inject("filter1_k", std::nullopt, 3e12);
  EXPECT_DOUBLE_EQ(m.params().filter1_k(), 3e12);
  auto refused = [&](const std::string& p, std::optional<double> f, std::optional<double> v) {
    try {
      m.inject(p, f, v);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(refused("no_such", 2.0, std::nullopt).find("'no_such' is not a fault"), std::string::npos);
  EXPECT_NE(refused("encoder_bits", 2.0, std::nullopt).find("is not a fault"),
            std::string::npos);  // not a double
  EXPECT_NE(refused("supply_pressure_pa", 1e9, std::nullopt).find("must be > 0 and <= 1e+08"),
            std::string::npos)
      << refused("supply_pressure_pa", 1e9, std::nullopt);
  EXPECT_NE(refused("supply_pressure_pa", std::nan(""), std::nullopt).find("factor"), std::string::npos);
  EXPECT_NE(refused("supply_pressure_pa", 2.0, 3.0).find("not both"), std::string::npos);
  EXPECT_DOUBLE_EQ(m.params().supply_pressure_pa(), nominal);  // nothing changed by a refusal
}

TEST(Faults, AStuckEncoderBitIsSeenInTheEncoderAndFreedAgain) {
  auto m = axis_model();
  m.reset(0.0);
  const double lsb = 2.0 * M_PI / std::ldexp(1.0, static_cast<int>(m.params().encoder_bits()));
  EXPECT_EQ(m.encoder_rad(), 0.0);
  m.inject("encoder_stuck_bit", std::nullopt, 4);
  EXPECT_DOUBLE_EQ(m.encoder_rad(), 16 * lsb);
  m.inject("encoder_stuck_bit", 1.0, std::nullopt);
  EXPECT_EQ(m.encoder_rad(), 0.0);
  EXPECT_THROW(m.inject("encoder_stuck_bit", std::nullopt, 40), std::invalid_argument);
}

TEST(Faults, PlantWideFaultsOfTheHardware) {
  ms::HardwareSim hw(station(), 0.05, 1'767'225'637'000'000'000LL);
  auto channel = [&](const std::string& name) {
    const auto f = hw.frame(true);
    for (const auto& c : f.health().channels())
      if (c.name() == name) return std::pair{c.value(), c.ripple()};
    return std::pair{std::nan(""), std::nan("")};
  };
  EXPECT_NEAR(channel("ac_mains").first, 120.0, 2.0);
  hw.inject(0, "mains_v_rms", 0.8, std::nullopt);
  EXPECT_NEAR(channel("ac_mains").first, 96.0, 2.0);
  hw.inject(0, "dc_ripple", 10.0, std::nullopt);
  EXPECT_NEAR(channel("dc_28v").second, 0.5, 1e-9);
  EXPECT_NE(hw.inject(1, "valve_gain", 0.5, std::nullopt).find("axis 1 valve_gain"), std::string::npos);
  EXPECT_DOUBLE_EQ(hw.axis(0).params().valve_gain(),
                   0.5 * meridian::config::plant_axis(station(), 0).valve_gain());
  EXPECT_THROW(hw.inject(0, "valve_gain", 0.5, std::nullopt), std::invalid_argument);
  EXPECT_THROW(hw.inject(3, "valve_gain", 0.5, std::nullopt), std::invalid_argument);
  // The oil cooler failed: above ambient, the oil no longer cools.
  const double before = channel("oil_temp").first;
  hw.inject(0, "oil_cooling", 0.0, std::nullopt);
  for (int k = 0; k < 200; ++k) hw.advance();
  EXPECT_GE(channel("oil_temp").first, before);
}
