// The 1972 report's readiness equations (sections 2.3 to 2.11) on synthetic samples whose answers are
// known in closed form.
#include "diag/readiness.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace md = meridian::diag;

namespace {

std::vector<double> line(double theta0, double w, double dt, std::size_t n) {
  std::vector<double> t;
  for (std::size_t k = 0; k <= n; ++k) t.push_back(theta0 + w * static_cast<double>(k) * dt);
  return t;
}

TEST(Readiness, MeanVelocityOfEquation2_3AndTheReportsApproximateNormaliser) {
  const auto theta = line(0.3, 0.07, 0.01, 500);  // 500 readings after theta_0 at 100 Hz
  EXPECT_NEAR(md::mean_velocity(theta, 0.01), 0.07, 1e-12);
  // The printed 1/1250 is N^2 dt / 2; the sum is N (N + 1) dt / 2 = 1252.5 times the rate: 0.2 % high.
  double sum = 0;
  for (std::size_t k = 1; k < theta.size(); ++k) sum += theta[k] - theta[0];
  EXPECT_NEAR(sum / 1250.0 / 0.07, 1.002, 1e-9);
  EXPECT_NEAR(md::velocity_ripple(theta, 0.01), 0.0, 1e-12);
}

TEST(Readiness, VelocityRippleByStampsIgnoresAMissingFrame) {
  // A constant rate sampled at 20 Hz with frame 10 missing: by the mean interval a double step (ripple),
  // by the stamps none.
  std::vector<double> theta, t;
  for (int k = 0; k < 100; ++k) {
    if (k == 10) continue;
    t.push_back(0.05 * k);
    theta.push_back(0.01 * 0.05 * k);
  }
  EXPECT_NEAR(md::velocity_ripple(theta, t), 0.0, 1e-12);
  EXPECT_NEAR(md::mean_velocity(theta, t), 0.01, 1e-12);
  EXPECT_GT(std::abs(md::mean_velocity(theta, 0.05) / 0.01 - 1.0), 0.005);  // by the index: biased
  EXPECT_GT(md::velocity_ripple(theta, 0.05), 1e-3);
}

TEST(Readiness, TachGainAndRippleOfSection2_3) {
  const double dt = 0.01, w = 0.07, gain = 100.0, r = 0.02;
  const auto theta = line(0.0, w, dt, 500);
  std::vector<double> v;
  for (std::size_t k = 1; k <= 500; ++k)
    v.push_back(gain * w * (1.0 + r * std::sin(2 * M_PI * 7.0 * k * dt)));
  const auto f = md::tach_gain_and_ripple(v, theta, dt);
  EXPECT_NEAR(f.gain_v_per_rad_s, gain, 1e-6 * gain);
  EXPECT_NEAR(f.velocity_rad_s, w, 1e-12);
  EXPECT_NEAR(f.ripple_rad_s, w * r / std::sqrt(2.0), 1e-3 * w * r);  // the rms of the sine
}

TEST(Readiness, DecelerationAndStopTimeOfSection2_5) {
  // Constant deceleration a from w: the tach falls linearly to zero; sampled at 800 Hz.
  const double w = 0.07, a = 0.5, gain = 100.0, dt = 1.0 / 800;
  std::vector<double> after;
  for (int k = 0; k < 1000; ++k) after.push_back(gain * std::max(0.0, w - a * k * dt));
  const auto f = md::deceleration(w, gain * w, after, dt);
  ASSERT_TRUE(f.valid) << f.why;
  // The sum over K_a..K_b of a sampled ramp is (n + 1) / n of the integral: 1.1 % high at n = 90.
  EXPECT_NEAR(f.deceleration_rad_s2, a, 0.015 * a);
  EXPECT_NEAR(f.stop_time_s, w / a, 2 * dt);
  // Backwards motion gives the same magnitudes; a tach that never falls is refused with the reason.
  std::vector<double> neg;
  for (double v : after) neg.push_back(-v);
  EXPECT_NEAR(md::deceleration(-w, -gain * w, neg, dt).deceleration_rad_s2, f.deceleration_rad_s2, 1e-12);
  const auto flat = md::deceleration(w, gain * w, std::vector<double>(1000, gain * w), dt);
  EXPECT_FALSE(flat.valid);
  EXPECT_NE(flat.why.find("90 % to 10 %"), std::string::npos);
  EXPECT_TRUE(f.resolved);
  // Stopped within one sample (a 20 Hz frame): the drop over the interval, a lower bound, said so.
  const double frame = 0.05;
  const std::vector<double> abrupt = {gain * w, gain * w, 0.0, 0.0, 0.0, 0.0};
  const auto g = md::deceleration(w, gain * w, abrupt, frame);
  ASSERT_TRUE(g.valid) << g.why;
  EXPECT_FALSE(g.resolved);
  EXPECT_NEAR(g.deceleration_rad_s2, w / frame, 1e-12);
  EXPECT_NEAR(g.stop_time_s, 2 * frame, 1e-12);
}

TEST(Readiness, BreakawayTorqueOfSection2_6) {
  // The motor pressure ramps linearly; the encoder first changes at sample 40, at 4 MPa.
  const double k_m = 1.5e-2, slope = 1e5;
  std::vector<double> p, theta;
  for (int k = 0; k < 500; ++k) {
    p.push_back(slope * std::min(k, 40));
    theta.push_back(k < 40 ? 0.1 : 0.1 + 1e-5 * (k - 39));
  }
  const auto f = md::breakaway(p, theta, k_m);
  ASSERT_TRUE(f.valid);
  EXPECT_EQ(f.k_b, 40u);
  // (2 k_m / K_b) sum_0^K_b P_k = k_m P_b (K_b + 1) / K_b: the ramp's end value, 2.5 % high at K_b = 40.
  EXPECT_NEAR(f.torque_nm, k_m * 4e6 * 41.0 / 40.0, 1e-6);
  // The fit's pressure at the break, half a sample before K_b on the ramp: 3.95 MPa.
  EXPECT_NEAR(f.torque_at_break_nm, k_m * slope * 39.5, 1e-6 * k_m * 4e6);
  EXPECT_FALSE(md::breakaway(p, std::vector<double>(500, 0.1), k_m).valid);
  // A loop's parabolic build-up from an offset: the report's sum is far off, the fit is not.
  std::vector<double> q;
  for (int k = 0; k < 500; ++k) q.push_back(k < 40 ? 2e5 + 2.5e3 * k * k : 1e6);
  const auto g = md::breakaway(q, theta, k_m);
  ASSERT_TRUE(g.valid);
  const double at_break = 2e5 + 2.5e3 * 39.5 * 39.5;
  EXPECT_NEAR(g.torque_at_break_nm, k_m * at_break, 1e-6 * k_m * at_break);
  EXPECT_GT(std::abs(g.torque_nm / (k_m * at_break) - 1.0), 0.2);
}

TEST(Readiness, BreakawayFromARecordedRestOnARingingStructure) {
  // 50 samples of rest: the pressure at 1 kPa, the load ringing +-3 counts. From sample 60 the pressure
  // ramps 20 kPa a sample to the break at sample 80 (400 kPa + 1 kPa), then falls to the running 280 kPa;
  // the load's encoder leaves the band five samples after the break.
  const double k_m = 1.5e-2, lsb = 1e-6;
  std::vector<double> p, theta;
  for (int k = 0; k < 200; ++k) {
    double pk = 1e3;
    if (k > 60 && k <= 80) pk = 1e3 + 2e4 * (k - 60);
    if (k > 80) pk = 2.8e5;
    p.push_back(pk);
    double th = 0.2 + 3 * lsb * std::sin(0.7 * k) * (k < 80 ? 1.0 : 0.0);
    if (k >= 80) th = 0.2 + (k - 80) * 1.2 * lsb;
    theta.push_back(std::round(th / lsb) * lsb);
  }
  const auto f = md::breakaway_from_rest(p, theta, k_m, 50, lsb);
  ASSERT_TRUE(f.valid) << f.why;
  EXPECT_EQ(f.k_onset, 60u);
  EXPECT_EQ(f.k_b, 20u);
  // Above the rest's 1 kPa: the ramp's end value by the fit, and the report's sum (K_b + 1) / K_b high.
  EXPECT_NEAR(f.torque_at_break_nm, k_m * 4e5, 1e-3 * k_m * 4e5);
  EXPECT_NEAR(f.torque_nm, k_m * 4e5 * 21.0 / 20.0, 1e-6 * k_m * 4e5);
  // The encoder's ringing alone is not a break; a drive that never builds, or no rest, is not judged.
  EXPECT_FALSE(
      md::breakaway_from_rest(p, std::vector<double>(theta.begin(), theta.begin() + 80), k_m, 50, lsb).valid);
  EXPECT_FALSE(md::breakaway_from_rest(std::vector<double>(200, 1e3), theta, k_m, 50, lsb).valid);
  EXPECT_FALSE(md::breakaway_from_rest(p, theta, k_m, 0, lsb).valid);
}

TEST(Readiness, TheBreakawayIsTheHighestDriveTheStuckMotorHeldBeforeItsTachShowedItTurn) {
  // 800 Hz, the transducer's noise 2e4 Pa rms. Rest 400 samples; from sample 420 the 20 Hz drive builds a
  // staircase: a step every 40 samples to 5e4 Pa more, each approached with a 5-sample time constant. The
  // motor breaks where the pressure crosses 4e5 Pa (6000 N m); the pressure overshoots by 5e4 Pa over 12
  // samples after that, then falls; the tach rises from the break, the load's encoder shows the move 60
  // samples later.
  const double k_m = 1.5e-2, lsb = 2 * M_PI / std::ldexp(1.0, 20), hz = 800, breaks = 4e5;
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<double> p, theta, tach;
  double clean = 0, level = 0;
  std::size_t k_break = 0;
  for (std::size_t k = 0; k < 1400; ++k) {
    if (k >= 420 && (k - 420) % 40 == 0) level += 5e4;
    if (k_break == 0) {
      clean += (level - clean) / 5.0;
      if (clean > breaks) clean = breaks, k_break = k;
    } else {
      const double after = static_cast<double>(k - k_break);
      clean = after <= 12 ? breaks + 5e4 * after / 12.0 : std::max(2.7e5, breaks + 5e4 - 1e4 * (after - 12));
    }
    p.push_back(clean + 2e4 * noise(rng));
    const double turning = k_break && k > k_break ? 6e-3 * static_cast<double>(k - k_break) : 0.0;
    tach.push_back(0.005 * noise(rng) + turning);
    theta.push_back(0.3 + (k_break && k >= k_break + 60 ? static_cast<double>(k - k_break - 59) * lsb : 0.0));
  }
  ASSERT_GT(k_break, 600u);
  const auto f = md::breakaway_held(p, theta, tach, k_m, 400, lsb, hz);
  ASSERT_TRUE(f.valid) << f.why;
  EXPECT_NEAR(f.torque_at_break_nm, k_m * breaks, 0.03 * k_m * breaks);
  EXPECT_NEAR(static_cast<double>(f.k_onset + f.k_b), static_cast<double>(k_break), 8.0);
  // The overshoot after the break is not taken: placed by the encoder alone (no tach), the break is late
  // and the figure high.
  const auto late = md::breakaway_held(p, theta, {}, k_m, 400, lsb, hz);
  ASSERT_TRUE(late.valid) << late.why;
  EXPECT_GT(late.torque_at_break_nm, k_m * (breaks + 3e4));
  EXPECT_GE(late.k_onset + late.k_b, k_break + 60);
  // A motor that never turns (and a load that never moves) is not judged; nor is a record without rest.
  EXPECT_FALSE(
      md::breakaway_held(p, std::vector<double>(1400, 0.3), std::vector<double>(1400, 0.0), k_m, 400, lsb, hz)
          .valid);
  EXPECT_FALSE(md::breakaway_held(p, theta, tach, k_m, 0, lsb, hz).valid);
}

TEST(Readiness, TheBrakeHoldTestFindsWhereTheMotorBeganToTurnOrWhatTheBrakesHeld) {
  // 100 Hz: rest 50 samples (1 kPa, the encoder wobbling a count), a pressure ramp from sample 60 of
  // 2e4 Pa a sample. Held: the encoder wobbles by up to three counts (a structure settling) and the most
  // held is the ramp's top. Slipped: the tach leaves its noise at sample 120, the encoder shows the
  // move from sample 126; the break is the pressure at 120, not the higher one the encoder saw.
  const double lsb = 2 * M_PI / std::ldexp(1.0, 20), k_m = 1.5e-2;
  std::vector<double> p, theta, tach, wobble;
  for (std::size_t k = 0; k < 200; ++k) {
    p.push_back(1e3 + (k > 60 ? 2e4 * static_cast<double>(std::min<std::size_t>(k, 150) - 60) : 0.0));
    const double rest = 0.2 + (k % 7 == 0 ? lsb : 0.0);
    wobble.push_back(rest + (k > 90 && k % 3 == 0 ? 3 * lsb : 0.0));
    theta.push_back(rest + (k >= 126 ? (static_cast<double>(k) - 125) * 3 * lsb : 0.0));
    tach.push_back((k % 2 ? 1e-3 : -1e-3) + (k >= 120 ? 0.05 * static_cast<double>(k - 119) : 0.0));
  }
  std::vector<double> quiet;  // a motor that never turns
  for (std::size_t k = 0; k < 200; ++k) quiet.push_back(k % 2 ? 1e-3 : -1e-3);
  const auto held = md::brake_hold(p, wobble, quiet, k_m, 50, lsb);
  ASSERT_TRUE(held.judged) << held.why;
  EXPECT_FALSE(held.slipped);
  EXPECT_NEAR(held.torque_nm, k_m * 2e4 * 90, 1e-6 * k_m * 2e4 * 90);
  const auto slip = md::brake_hold(p, theta, tach, k_m, 50, lsb);
  ASSERT_TRUE(slip.judged) << slip.why;
  EXPECT_TRUE(slip.slipped);
  EXPECT_EQ(slip.k_slip, 120u);
  EXPECT_NEAR(slip.torque_nm, k_m * 2e4 * 60, 1e-3 * k_m * 2e4 * 60);
  // Without the tach the break is the pressure's peak before the encoder left its band: later, higher.
  // On the axis the servo saw slip, a motor that turns while the encoder moves less than eight counts past
  // its band is a slip too; where the servo saw the brakes hold, the same few counts with the tach out of
  // its noise are not (a settling structure and the tach's noise).
  std::vector<double> small = theta;
  for (std::size_t k = 126; k < 200; ++k) small[k] = 0.2 + 4 * lsb;
  EXPECT_TRUE(md::brake_hold(p, small, tach, k_m, 50, lsb, true).slipped);
  EXPECT_FALSE(md::brake_hold(p, small, tach, k_m, 50, lsb, false).slipped);
  EXPECT_FALSE(md::brake_hold(p, small, quiet, k_m, 50, lsb, true).slipped);
  EXPECT_TRUE(md::brake_hold(p, theta, tach, k_m, 50, lsb, false).slipped) << "eight counts and more";
  const auto untimed = md::brake_hold(p, theta, {}, k_m, 50, lsb);
  EXPECT_TRUE(untimed.slipped);
  EXPECT_GT(untimed.torque_nm, slip.torque_nm);
  // No rest, or a drive that never builds: not judged.
  EXPECT_FALSE(md::brake_hold(p, theta, tach, k_m, 0, lsb).judged);
  EXPECT_FALSE(md::brake_hold(std::vector<double>(200, 1e3), theta, tach, k_m, 50, lsb).judged);
}

TEST(Readiness, StepOnsetIsTheLastSampleAtRest) {
  std::vector<double> x(100, 5.0);
  for (std::size_t k = 0; k < 100; ++k) x[k] += (k % 2 ? 0.1 : -0.1);
  for (std::size_t k = 70; k < 100; ++k) x[k] += 3.0 * static_cast<double>(k - 69);
  EXPECT_EQ(md::step_onset(x, 40), 69u);
  EXPECT_EQ(md::step_onset(std::vector<double>(30, 1.0), 10), 30u);  // never departs
}

TEST(Readiness, AStuckEncoderBitReadsTheSameOnEveryFrame) {
  // A run sweeping 2000 counts at 37 counts a frame: with bit 3 forced to one it reads one throughout;
  // no bit of the healthy encoder does; bits the run does not exercise are not judged.
  const double lsb = 2 * M_PI / std::ldexp(1.0, 20);
  std::vector<double> healthy, stuck;
  for (int k = 0; k < 60; ++k) {
    const long long c = 1000 + 37LL * k;
    healthy.push_back(static_cast<double>(c) * lsb);
    stuck.push_back(static_cast<double>(c | 8LL) * lsb);
  }
  EXPECT_TRUE(md::stuck_encoder_bits(healthy, lsb, 20).empty());
  const auto s = md::stuck_encoder_bits(stuck, lsb, 20);
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s[0].bit, 3);
  EXPECT_TRUE(s[0].value);
  EXPECT_TRUE(md::stuck_encoder_bits(std::vector<double>(10, 0.0), lsb, 20).empty());  // too few frames
}

TEST(Readiness, ErrorSensitivityNoiseAndSynchroAlignmentOfSections2_7And2_8) {
  const double s = 500.0;  // V per rad (0.5 V per mrad)
  std::vector<double> ei, ti, ef, tf;
  for (int k = 0; k < 200; ++k) {
    const double n = 0.01 * std::sin(2 * M_PI * 0.13 * k);  // rms 0.01 / sqrt 2 each window
    ti.push_back(0.2);
    ei.push_back(s * 0.0 + n);
    tf.push_back(0.2 + 0.0175);  // about 1 degree offset
    ef.push_back(s * 0.0175 + n);
  }
  const auto f = md::error_sensitivity(ei, ti, ef, tf);
  ASSERT_TRUE(f.valid);
  EXPECT_NEAR(f.sensitivity_v_per_rad, s, 1e-3 * s);
  EXPECT_NEAR(f.noise_v, 0.01 / std::sqrt(2.0), 2e-4);
  // The antenna nulled on a synchro misaligned by theta_s: eps = S (theta_s - theta).
  const double theta_s = 0.00087;
  std::vector<double> theta, eps;
  for (int k = 0; k < 200; ++k) {
    theta.push_back(0.5 + 1e-5 * std::sin(0.3 * k));
    eps.push_back(s * (0.5 + theta_s - theta.back()));
  }
  EXPECT_NEAR(md::synchro_alignment(theta, eps, s) - 0.5, theta_s, 1e-9);
}

TEST(Readiness, HydraulicConstantsOfSection2_9) {
  const double kf1 = 1e12, kf2 = 0.8e12, ke1 = 2e12, ke2 = 1.5e12, lm = 1e-12, ld = 4e-11, dm = 1.5e-2,
               ks = 6e-8;
  auto point = [&](double w, double p3, double p4) {
    md::HydraulicPoint p;
    p.motor_rate_rad_s = w;
    p.p3 = p3;
    p.p4 = p4;
    p.q1 = lm * p3 + ld * (p3 - p4) + dm * w;
    p.q2 = 0.97 * p.q1;
    p.dp1 = kf1 * p.q1 * p.q1;
    p.dp2 = kf2 * p.q2 * p.q2;
    p.p1 = 13.8e6;
    p.p2 = p.p1 - ke1 * p.q1 * p.q1;
    p.p5 = p.dp2 + ke2 * p.q2 * p.q2;
    p.valve_ma = p.q1 / (ks * std::sqrt(p.p2 - p.p3));
    return p;
  };
  const auto fast = point(4 * M_PI / 180, 5e6, 1e6), slow = point(1 * M_PI / 180, 3e6, 0.5e6);
  const auto f = md::hydraulic(fast, slow, dm);
  ASSERT_TRUE(f.valid) << f.why;
  EXPECT_NEAR(f.kf1, kf1, 1e-9 * kf1);
  EXPECT_NEAR(f.kf2, kf2, 1e-9 * kf2);
  EXPECT_NEAR(f.ke1, ke1, 1e-6 * ke1);
  EXPECT_NEAR(f.ke2, ke2, 1e-6 * ke2);
  EXPECT_NEAR(f.lm, lm, 1e-6 * lm);
  EXPECT_NEAR(f.ld, ld, 1e-6 * ld);
  EXPECT_NEAR(f.ks, ks, 1e-9 * ks);
  EXPECT_NEAR(f.kh, fast.motor_rate_rad_s / fast.valve_ma, 1e-15);
  // Here L_m P3 is 1 % of Q1: a 1 % error of the flows is magnified about a hundredfold in L_m.
  EXPECT_GT(f.lm_sensitivity, 10.0);
  EXPECT_LT(f.lm_sensitivity, 1e4);
  // The same two speeds with P3 <= P4 (motor two driving) are refused with the reason.
  auto back = fast;
  std::swap(back.p3, back.p4);
  EXPECT_NE(md::hydraulic(back, slow, dm).why.find("P3 <= P4"), std::string::npos);
  EXPECT_NE(md::hydraulic(fast, fast, dm).why.find("do not separate"), std::string::npos);
}

/// A second-order step response: wn, zeta, sampled every dt for n samples.
std::vector<double> second_order(double wn, double zeta, double dt, std::size_t n) {
  std::vector<double> r;
  const double wd = wn * std::sqrt(1 - zeta * zeta);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * dt;
    r.push_back(1.0 - std::exp(-zeta * wn * t) * (std::cos(wd * t) + zeta * wn / wd * std::sin(wd * t)));
  }
  return r;
}

TEST(Readiness, RunningFrictionFromTheTwoHydraulicReadings) {
  // T = D_m (P3 - P4) = T_c + b w at 4 and 1 deg/s.
  const double d_m = 1.5e-2, tc = 4e3, b = 2e4;
  md::HydraulicPoint fast, slow;
  fast.motor_rate_rad_s = 4 * M_PI / 180;
  slow.motor_rate_rad_s = M_PI / 180;
  for (auto* p : {&fast, &slow}) {
    p->p4 = 1e6;
    p->p3 = p->p4 + (tc + b * p->motor_rate_rad_s) / d_m;
  }
  const auto f = md::running_friction(fast, slow, d_m);
  ASSERT_TRUE(f.valid);
  EXPECT_NEAR(f.coulomb_nm, tc, 1e-6 * tc);
  EXPECT_NEAR(f.viscous_nm_s, b, 1e-6 * b);
  // Running the other way: the same friction.
  for (auto* p : {&fast, &slow}) {
    p->motor_rate_rad_s = -p->motor_rate_rad_s;
    std::swap(p->p3, p->p4);
  }
  const auto g = md::running_friction(fast, slow, d_m);
  ASSERT_TRUE(g.valid);
  EXPECT_NEAR(g.coulomb_nm, tc, 1e-6 * tc);
  // One speed twice: nothing to separate.
  EXPECT_FALSE(md::running_friction(fast, fast, d_m).valid);
}

TEST(Readiness, StepFiguresAndThePositionLoopIndicesOfSection2_11) {
  const double zeta = 0.5, wn = 2 * M_PI, dt = 0.01;
  const auto r = second_order(wn, zeta, dt, 1000);
  const auto f = md::step_figures(r, dt);
  ASSERT_TRUE(f.valid);
  EXPECT_NEAR(f.final_value, 1.0, 1e-3);
  EXPECT_NEAR(f.overshoot_pct, 100 * std::exp(-M_PI * zeta / std::sqrt(1 - zeta * zeta)), 0.2);  // 16.3 %
  EXPECT_NEAR(f.rise_time_s, 0.26, 0.02);     // 10-90 %, 1.64 / wn for zeta 0.5
  EXPECT_NEAR(f.settling_time_s, 0.80, 0.1);  // into 5 % for good
  const auto p1 = md::position_loop_index_type1(r, dt);
  EXPECT_NEAR(p1.ppi, (f.overshoot_pct / 8 + f.settling_time_s) / 0.75, 1e-12);
  EXPECT_TRUE(p1.in_range);
  const auto p2 = md::position_loop_index_type2(r, dt);
  EXPECT_NEAR(p2.ppi, (3 * f.overshoot_pct / 40 + f.settling_time_s / 3) / 3.5, 1e-12);
  EXPECT_FALSE(p2.in_range);  // a type II loop overshoots 40 % or more: this response is not one
}

TEST(Readiness, RateLoopIndexOfSection2_10) {
  // A first-order rate loop (tau 50 ms) settling 5 % short of the step, with a small ripple.
  const double step = 0.05, tau = 0.05, dt = 0.01;
  std::vector<double> v;
  for (int k = 0; k < 500; ++k) {
    const double t = k * dt;
    v.push_back(0.95 * step * (1 - std::exp(-t / tau)) + 1e-4 * std::sin(2 * M_PI * 3.3 * t));
  }
  const auto f = md::rate_loop_index(v, step, dt);
  ASSERT_TRUE(f.valid) << f.why;
  EXPECT_NEAR(f.rise_time_s, tau * std::log(9.0), 0.02);
  const double expect = f.rise_time_s / 0.07 + 10 * (1e-4 / std::sqrt(2.0)) / (0.05 * step);
  EXPECT_NEAR(f.rpi, expect, 0.02 * expect);
  EXPECT_TRUE(f.in_range);
  EXPECT_TRUE(f.ratio_meaningful);
  EXPECT_NEAR(f.rise_term, f.rise_time_s / 0.07, 1e-12);
  // A loop that leaves no steady error but noise: the ratio is noise over noise, said so.
  std::vector<double> noisy = v;
  for (std::size_t k = 0; k < noisy.size(); ++k)
    noisy[k] =
        step * (1 - std::exp(-static_cast<double>(k) * dt / tau)) + 1e-4 * std::sin(2 * M_PI * 3.3 * k * dt);
  const auto g = md::rate_loop_index(noisy, step, dt);
  ASSERT_TRUE(g.valid) << g.why;
  EXPECT_FALSE(g.ratio_meaningful);
  EXPECT_LT(std::abs(g.error_ave), g.error_rms);
  // A loop with no steady error has no index (the ratio is undefined): said, not a division by zero.
  std::vector<double> exact(500, step);
  for (int k = 0; k < 20; ++k) exact[static_cast<std::size_t>(k)] = step * k / 20.0;
  EXPECT_FALSE(md::rate_loop_index(exact, step, dt).valid);
}

}  // namespace

TEST(Readiness, TheCoolerEffectivenessIsItsShareOfTheOilsExcessOverTheAir) {
  // Oil 40 degC, air 20 degC, outlet 34 degC: 6 of the 20 degC excess taken off, 0.3.
  EXPECT_NEAR(*meridian::diag::cooler_effectiveness(40.0, 34.0, 20.0, 2.0), 0.3, 1e-12);
  // Within the excess it needs, or a temperature not finite: not measured.
  EXPECT_FALSE(meridian::diag::cooler_effectiveness(21.5, 21.0, 20.0, 2.0).has_value());
  EXPECT_FALSE(meridian::diag::cooler_effectiveness(NAN, 21.0, 20.0, 2.0).has_value());
  EXPECT_FALSE(meridian::diag::cooler_effectiveness(40.0, INFINITY, 20.0, 2.0).has_value());
}
