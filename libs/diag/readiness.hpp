// The readiness tests of the 1972 report, sections 2.3 to 2.11, as equations on sampled data. Pure:
// samples in, figures out; the procedure that drives the antenna and takes the samples is the
// monitor's. Every function takes the sample interval, so the same equations serve the report's 100 Hz
// and 800 Hz samplers and a station's own frame rate. Where the scanned text's equation is wrong or
// ambiguous, the function says so and what it computes instead (each is tested on synthetic samples in
// tests/unit/diag).
#pragma once
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace meridian::diag {

/// (2.3): the mean velocity from encoder readings theta[0] (theta_0) .. theta[N] taken every dt_s.
/// The report's 1/1250 for N = 500 at 100 Hz approximates N^2 dt / 2; the exact normaliser of
/// sum_{k=1..N} (theta_k - theta_0) for a constant rate is N (N + 1) dt / 2 (1252.5): used here.
double mean_velocity(const std::vector<double>& theta, double dt_s);
/// The same with each reading's own stamp (s): sum (theta_k - theta_0) / sum (t_k - t_0), which is the
/// above for uniform sampling and stays right when a frame is missing (for the leakages of 2.9 a 1 %
/// error in the rate is a 50 % error in L_m).
double mean_velocity(const std::vector<double>& theta, const std::vector<double>& t_s);

/// The velocity ripple seen by the encoder: the rms about the mean of (theta_k - theta_{k-1}) / dt.
/// The report's printed theta_rms (with k/250 and 1/1250 inside the root) is not dimensionally a
/// velocity; this is the quantity its text describes.
double velocity_ripple(const std::vector<double>& theta, double dt_s);
/// The same with each reading's own stamp (s): a frame missing from the samples leaves a longer step,
/// not a double velocity.
double velocity_ripple(const std::vector<double>& theta, const std::vector<double>& t_s);

/// 2.3: tachometer gain V_ave / theta_dot_ave (V/(rad/s)) and ripple (rad/s), (2.4):
/// [(V_rms / gain)^2 - theta_dot_rms^2]^(1/2), 0 when the encoder's own ripple is the larger.
struct TachFigures {
  double gain_v_per_rad_s = 0;
  double ripple_rad_s = 0;
  double velocity_rad_s = 0;
};
TachFigures tach_gain_and_ripple(const std::vector<double>& tach_v, const std::vector<double>& theta,
                                 double dt_s);

/// 2.5: deceleration after the brakes are applied, from the constant-speed mean velocity and tach volts
/// before and the tach volts after (every dt_after_s): K_a, K_b the first samples at or below 0.9 and
/// 0.1 V_ave; decel = 2 / (dt (K_b - K_a)^2) (theta_dot_ave / V_ave) sum_{K_a..K_b} (V_a - V_k), which is
/// the report's 1600 / (K_b - K_a)^2 at 800 Hz (its (V_k - V_a) gives the negative acceleration). Stop
/// time: from the first sample after the brakes to the first at or below 1 % of V_ave that stays there.
/// A fall from 90 % to 10 % within one sample interval gives the drop across that interval over it: a
/// lower bound (`resolved` false: sample faster to resolve it).
struct DecelerationFigures {
  bool valid = false;
  std::string why;  // when not valid
  double deceleration_rad_s2 = 0;
  double stop_time_s = 0;  // from the first sample
  bool resolved = true;
};
DecelerationFigures deceleration(double velocity_before_rad_s, double tach_before_v,
                                 const std::vector<double>& tach_after_v, double dt_after_s);

/// 2.6: breakaway torque from the motor's differential pressure P_k and the encoder, sampled together:
/// K_b the first sample at which the encoder changes; T = (2 k_m / K_b) sum_{k=0..K_b} P_k. The 2 turns
/// the mean of a pressure ramp rising linearly from 0 into its end value; k_m in N m per Pa (the motor
/// displacement D_m referred to the axis). Not valid when the encoder never moves.
/// The report's sum is the end value only for a ramp that is linear from zero; the drive a position
/// loop builds from rest is not (its integrator makes a parabola, where 2/K_b sum is 2/3 of the end).
/// `torque_at_break_nm` is k_m times the pressure at the break from a least-squares quadratic through
/// P_0 .. P_{K_b - 1}, evaluated half a sample before K_b (the break lies between K_b - 1 and K_b): the
/// figure judged.
struct BreakawayFigures {
  bool valid = false;
  double torque_nm = 0;           // the report's equation
  double torque_at_break_nm = 0;  // the fitted pressure at the break
  std::size_t k_b = 0;
  std::size_t k_onset = 0;  // breakaway_from_rest: the build-up's first sample (the report's k = 0)
  std::string why;          // when not valid
};
BreakawayFigures breakaway(const std::vector<double>& motor_dp_pa, const std::vector<double>& theta,
                           double k_m);

/// 2.6 on a recording that begins at rest (samples before `rest_end`) on a structure that may still ring
/// there: the axis has broken away once the encoder leaves its rest band (the largest excursion at rest
/// plus two counts, `lsb` a count) — "the encoder changes value" of the report, ringing allowed for. The
/// drive peaks where the motor breaks (static friction gives way to running friction, and the pressure
/// falls), which is before the load's encoder shows it: the break is the peak of the pressure's trailing
/// 5-sample mean between the build-up's start (step_onset) and the move. K_b counts the build-up's samples to
/// the break; the report's sum and the quadratic fit (as breakaway) run over them, above the rest's
/// pressure.
BreakawayFigures breakaway_from_rest(const std::vector<double>& motor_dp_pa, const std::vector<double>& theta,
                                     double k_m, std::size_t rest_end, double lsb);

/// 2.6 on a fast recording (hundreds of Hz) of the motor's pressure, the load's encoder and the motor's
/// tach from a rest (the samples before `rest_end`): the breakaway torque is the highest drive the stuck
/// motor held. The motor breaks where the tach (on the motor) first leaves three times its rest noise on
/// three samples in a row, or, without that, where the encoder leaves its rest band (as
/// breakaway_from_rest); `torque_at_break_nm` is k_m times the highest mean of the pressure over
/// `window_s` (above the rest's) up to that sample. Neither the pressure's peak before the load moves nor a
/// fit through the whole build-up: after the break the rate loop's drive keeps rising and the motor sticks
/// and slips, so the pressure overshoots the breakaway, and the 20 Hz drive builds a staircase no
/// quadratic follows. K_b and the report's sum run from the build-up's start to the break.
BreakawayFigures breakaway_held(const std::vector<double>& motor_dp_pa, const std::vector<double>& theta,
                                const std::vector<double>& tach_v, double k_m, std::size_t rest_end,
                                double lsb, double rate_hz, double window_s = 0.01);

/// The brake hold test (beyond the report): the drive rises against the set brakes from a rest (the
/// samples before `rest_end`); the motor's pressure, the tach and the load's encoder sampled together.
/// Slipped when the encoder leaves its rest band (the largest excursion at rest) by more than eight counts
/// (`lsb` a count): a structure settling by a count or two is not a slip. The break is where the motor
/// began to turn, the first sample after the build-up's start at which the tach leaves five times its rest
/// noise (the load's encoder shows it only through the structure's spring, and the ramp has gone on
/// meanwhile); `torque_nm` is the pressure there (a quadratic through the build-up, as breakaway) times
/// k_m above its rest: the static friction plus what the brakes held. With no tach, the break is the
/// pressure's peak before the encoder left its band (breakaway_from_rest). Held otherwise: `torque_nm` is
/// the highest trailing 5-sample mean of the pressure above its rest, the most the brakes were seen to
/// hold. Not judged when the recording has no rest or the pressure never left it.
struct BrakeHoldFigures {
  bool judged = false;
  bool slipped = false;
  double torque_nm = 0;
  std::size_t k_slip = 0;  // slipped: the sample of the break
  std::string why;         // when not judged
};
BrakeHoldFigures brake_hold(const std::vector<double>& motor_dp_pa, const std::vector<double>& theta,
                            const std::vector<double>& tach_v, double k_m, std::size_t rest_end, double lsb,
                            bool servo_saw_slip = false);

/// The encoder's bits over runs that sweep many counts (beyond the report; a stuck bit is the classic
/// encoder fault): a bit is stuck when every sample reads it the same although the counts covered make it
/// change (a range of at least four times its weight, or so many counts per sample that it falls at
/// random: at least 16 samples moving 16 weights or more between frames on average). `theta` in
/// radians, `lsb` one count. Returns the stuck bits (0 the least significant), lowest first, and which
/// value each reads.
struct StuckBit {
  int bit = 0;
  bool value = false;
};
std::vector<StuckBit> stuck_encoder_bits(const std::vector<double>& theta, double lsb, int bits);

/// Where a step starts in a record that is at rest until `rest_end`: the last sample before the first
/// one after rest_end that departs from the rest's mean by more than five times its standard deviation
/// (and by more than 1e-9 of the record's largest magnitude). rest_end < 2 takes the first two samples
/// as the rest. Returns the record's size when it never departs.
std::size_t step_onset(const std::vector<double>& x, std::size_t rest_end);

/// 2.7: error sensitivity S = (eps_f - eps_i) / (theta_f - theta_i) (V per rad) and noise. The printed
/// noise, 1/2 [eps_i_rms^2 + eps_f_rms^2]^(1/2), is a factor sqrt(2) below the rms of the two windows
/// taken together; [(eps_i_rms^2 + eps_f_rms^2) / 2]^(1/2) is used.
struct SensitivityFigures {
  bool valid = false;
  double sensitivity_v_per_rad = 0;
  double noise_v = 0;
};
SensitivityFigures error_sensitivity(const std::vector<double>& eps_i, const std::vector<double>& theta_i,
                                     const std::vector<double>& eps_f, const std::vector<double>& theta_f);

/// 2.8: synchro alignment theta_s = theta_ave + eps_ave / S. The printed theta_ave + S eps_ave is not an
/// angle (S is volts per radian); the error volts over the sensitivity are.
double synchro_alignment(const std::vector<double>& theta, const std::vector<double>& eps,
                         double s_v_per_rad);

/// 2.9: one constant-speed reading of the hydraulic drive (motor one driving, P3 > P4).
struct HydraulicPoint {
  double p1 = 0, p2 = 0, p3 = 0, p4 = 0, p5 = 0;  // Pa
  double dp1 = 0, dp2 = 0;                        // Pa
  double q1 = 0, q2 = 0;                          // m^3/s
  double valve_ma = 0;                            // I_v
  double motor_rate_rad_s = 0;                    // theta_dot_m
};
/// 2.9 from the 4 deg/s reading (fast) and the 1 deg/s one (slow): K_f1 = dP1/Q1^2, K_f2 = dP2/Q2^2,
/// K_e1 = (P1 - P2)/Q1^2, K_e2 = (P5 - dP2)/Q2^2; L_m and L_d from Q1 = L_m P3 + L_d (P3 - P4) + D_m w at
/// both speeds (two equations, two unknowns); K_s = Q1 / (I_v sqrt(P2 - P3)); K_h = w / I_v.
struct HydraulicFigures {
  bool valid = false;
  std::string why;
  double kf1 = 0, kf2 = 0, ke1 = 0, ke2 = 0, lm = 0, ld = 0, ks = 0, kh = 0;
  /// How much a relative error in the readings is magnified in L_m (the leakage equations' sensitivity:
  /// d(L_m)/L_m per d(Q1 - D_m w)/(Q1 - D_m w), both readings). Near-proportional readings (the motor's
  /// pressures scaling with speed alike) make it large: L_m is then not identified.
  double lm_sensitivity = 0;
  double ld_sensitivity = 0;  // the same for L_d
};
HydraulicFigures hydraulic(const HydraulicPoint& fast, const HydraulicPoint& slow, double d_m_m3_rad);

/// The running friction from the same two readings (not in the report): at constant speed the motors'
/// torque D_m (P3 - P4) is all friction, T = T_c + b w; the two speeds give the Coulomb part T_c and the
/// viscous b.
struct FrictionFigures {
  bool valid = false;
  double coulomb_nm = 0, viscous_nm_s = 0;
};
FrictionFigures running_friction(const HydraulicPoint& fast, const HydraulicPoint& slow, double d_m_m3_rad);

/// Rise time (10 % to 90 % of the final value), overshoot (percent over the final value) and settling
/// time (from the start to the last time outside 5 % of the final value) of a step response sampled
/// every dt_s; the final value is the mean of the last fifth of the samples.
struct StepFigures {
  bool valid = false;
  double rise_time_s = 0;
  double overshoot_pct = 0;
  double settling_time_s = 0;
  double final_value = 0;
};
StepFigures step_figures(const std::vector<double>& response, double dt_s);

/// 2.10: RPI = RT / 0.07 + 10 eps_v_rms / eps_v_ave (the ripple and mean of the velocity
/// error over the last 300 samples, or the last 60 % of fewer). `velocity` is the rate loop's response to
/// a step of `step_rad_s`. Not valid when the mean error is zero (the ratio has no value); `in_range`
/// when RT >= 0.07 s, where the empirical index holds.
/// The ratio term assumes a rate loop with a steady velocity error (the report's); a loop that leaves
/// none (a position loop with an integrator around it) has a mean error within a few times its own
/// ripple, and the ratio is then noise over noise: `ratio_meaningful` (|mean| at least 3 rms) is false
/// and only the rise-time term, RT / 0.07, says anything (`rise_term`).
struct RpiFigures {
  bool valid = false;
  std::string why;
  double rpi = 0;
  double rise_term = 0;  // RT / 0.07
  double rise_time_s = 0;
  double error_ave = 0, error_rms = 0;  // of the last 300 samples (or 60 %)
  bool in_range = false;
  bool ratio_meaningful = false;  // |error_ave| at least 3 error_rms
};
RpiFigures rate_loop_index(const std::vector<double>& velocity, double step_rad_s, double dt_s);

/// 2.11: PPI_1 = (OS / 8 + ST) / 0.75 (ST >= 0.75 s) for type I, PPI_2 = (3 OS / 40 + ST / 3) / 3.5
/// (OS >= 40 %, ST >= 1.5 s) for type II, from the position response to a step. The bounds are where
/// the empirical index holds; outside them the index is computed and `in_range` says so.
struct PpiFigures {
  bool valid = false;
  double ppi = 0;
  bool in_range = false;
  StepFigures step;
};
PpiFigures position_loop_index_type1(const std::vector<double>& position, double dt_s);
PpiFigures position_loop_index_type2(const std::vector<double>& position, double dt_s);

/// The oil cooler's thermal effectiveness (beyond the report): the share of the oil's excess over the air
/// that the cooler takes off the oil flowing through it, (T_oil - T_out) / (T_oil - T_air), in degC.
/// Nothing when a temperature is not finite or the oil is less than `min_excess_c` above the air (the
/// cooler then has too little to take off to be measured).
std::optional<double> cooler_effectiveness(double oil_c, double out_c, double air_c, double min_excess_c);

}  // namespace meridian::diag
