// Integration: the receiver tracking modes of the 1972 report (section 4), every process real and in
// lockstep: sim (receiver), gateway, servo, predict, pointing, autotrack, augment, each run on a DDS domain
// of its own from the allocator.
// (DDS allows 0-232; the scenario runner picks 100-199 by default).
#include <map>

#include "harness.hpp"

namespace {

/// X of an az/el direction (the 1972 report's X = atan(E/V)).
double x_of(double az, double el) { return std::atan2(std::cos(el) * std::sin(az), std::sin(el)); }

/// Signed X offset target - RF axis (rad) per truth row, averaged over [t0, t1).
double mean_x_offset(const Csv& t, double t0, double t1) {
  double s = 0;
  int n = 0;
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    const double ts = t.num(r, "t_s");
    if (ts < t0 || ts >= t1) continue;
    s += x_of(t.num(r, "target_az_rad"), t.num(r, "target_el_rad")) -
         x_of(t.num(r, "rf_az_rad"), t.num(r, "rf_el_rad"));
    ++n;
  }
  return n ? s / n : NAN;
}

/// The servo command never steps by more than one period at the axis's maximum rate across a mode change
/// into a shaped mode (PROGRAM, AUGMENT).
void expect_bumpless(const fs::path& out, double max_rate_rad_s) {
  const Csv s = read_csv(out / "servo_status.csv");
  int switches = 0;
  for (std::size_t r = 1; r < s.rows.size(); ++r) {
    const std::string a = s.str(r - 1, "mode"), b = s.str(r, "mode");
    if (a == b || (b != "PROGRAM" && b != "AUGMENT") || a == "STANDBY") continue;
    ++switches;
    for (const char* c : {"cmd1_rad", "cmd2_rad"})
      EXPECT_LE(std::abs(s.num(r, c) - s.num(r - 1, c)), max_rate_rad_s * 0.05 * (1 + 1e-6))
          << a << " -> " << b << " at t " << s.num(r, "t_s");
  }
  EXPECT_GT(switches, 0);
}

}  // namespace

TEST(Receiver, ErrorBudgetAugmentationBeatsAutotrackAndProgram) {
  // Section 4.5's comparison, measured. The analysis (per axis, continuous): autotrack noise response
  // 0.995 sqrt(K_R w_c), augmentation 0.707 sqrt(K_R K_f), with K_R = 2 sigma^2 / (pi w_R). Two slips in
  // the 1972 report make its figures small: K_R = 2 x 4 / (62.8 pi) is 0.0405, not 0.00404 (sqrt 10), and the
  // response integral (1/2 pi j) int |G|^2 phi ds with phi defined one-sided (sigma^2 = int_0^inf phi)
  // is pi times too small (sqrt pi). Corrected: 0.889 and 0.200 mrad per axis. Sampling the error channel
  // at 20 Hz folds its spectrum into 0..10 Hz, raising the density the loop sees by T w_R / 2 = 1.57
  // (x 1.25 in rms); the tracking error is an angle on the sky, both axes (x sqrt 2).
  const double kr = 2 * 4.0 / (M_PI * 62.8);
  const double fold = std::sqrt(0.05 * 62.8 / 2), axes = std::sqrt(2.0);
  const double auto_noise = std::sqrt(M_PI) * 0.995 * std::sqrt(kr * 6.28) * fold * axes;
  const double aug_noise = std::sqrt(M_PI) * 0.707 * std::sqrt(kr * 0.628) * fold * axes;
  const fs::path dir = out_dir("budget");
  const json s = scenario(kSrc + "/deploy/scenarios/error_budget_1972.pbtxt", dir);
  ASSERT_TRUE(s.contains("modes")) << s.dump();
  const json& m = s["modes"];
  const double at = m["AUTOTRACK"]["tracking_error_rms_mrad"], pr = m["PROGRAM"]["tracking_error_rms_mrad"],
               ag = m["AUGMENT"]["tracking_error_rms_mrad"];
  std::printf(
      "error budget (rms mrad): AUTOTRACK %.3f PROGRAM %.3f AUGMENT %.3f; noise parts %.3f / %.3f "
      "(predicted %.3f / %.3f)\n",
      at, pr, ag, m["AUTOTRACK"]["parts"]["receiver_noise_response_rms_mrad"].get<double>(),
      m["AUGMENT"]["parts"]["receiver_noise_response_rms_mrad"].get<double>(), auto_noise, aug_noise);
  // The claim: augmentation about three times better than either (at least: below half of both).
  EXPECT_LT(ag, 0.5 * at);
  EXPECT_LT(ag, 0.5 * pr);
  // Calibrated as the 1972 report assumes: the program error equals the autotrack error.
  EXPECT_NEAR(pr / at, 1.0, 0.3);
  // The noise responses against the corrected analysis.
  const double an = m["AUTOTRACK"]["parts"]["receiver_noise_response_rms_mrad"];
  const double gn = m["AUGMENT"]["parts"]["receiver_noise_response_rms_mrad"];
  EXPECT_GT(an, 0.7 * auto_noise);
  EXPECT_LT(an, 1.5 * auto_noise);
  EXPECT_GT(gn, 0.7 * aug_noise);
  EXPECT_LT(gn, 1.4 * aug_noise);
  // PROGRAM has no receiver in its loop.
  EXPECT_LT(m["PROGRAM"]["parts"]["receiver_noise_response_rms_mrad"].get<double>(), 0.05);

  // Beyond the report: the predict-error estimator's correction in AUGMENT. At most a third of the filter's
  // tracking error, and the injected errors found (20 ms; -0.0688 deg = -1.2008 mrad across axis 2, 0 along).
  const json& es = m["AUGMENT_ESTIMATOR"];
  const double ae = es["tracking_error_rms_mrad"];
  ASSERT_TRUE(es.contains("estimate")) << es.dump();
  const json& est = es["estimate"];
  const double tau = est["time_bias_s"], tau_s = est["time_bias_sigma_s"];
  const double mu1 = est["misalignment_mrad"][0], mu2 = est["misalignment_mrad"][1];
  const double mu1_s = est["misalignment_sigma_mrad"][0], mu2_s = est["misalignment_sigma_mrad"][1];
  const double mu1_true = -0.0688 * M_PI / 180 * 1e3;
  std::printf(
      "estimator: rms %.4f mrad (filter %.4f, x%.1f); time bias %.3f +- %.3f ms (%.2f sigma off), "
      "misalignment "
      "%.4f +- %.4f (%.2f sigma), %.4f +- %.4f mrad (%.2f sigma)\n",
      ae, ag, ag / ae, tau * 1e3, tau_s * 1e3, (tau - 0.02) / tau_s, mu1, mu1_s, (mu1 - mu1_true) / mu1_s,
      mu2, mu2_s, mu2 / mu2_s);
  EXPECT_LE(ae, 0.12);
  EXPECT_LE(ae, ag / 3);
  EXPECT_NEAR(tau, 0.02, 0.002);
  EXPECT_NEAR(mu1, mu1_true, 0.1);
  EXPECT_NEAR(mu2, 0.0, 0.1);
  // Honest uncertainties: each error within three of its sigmas, and the sigmas small enough to say so.
  EXPECT_LT(std::abs(tau - 0.02), 3 * tau_s);
  EXPECT_LT(std::abs(mu1 - mu1_true), 3 * mu1_s);
  EXPECT_LT(std::abs(mu2), 3 * mu2_s);
  EXPECT_LT(tau_s, 0.003);  // the pass allows 2.3 ms (tests/unit/augment: the bound)
  EXPECT_LT(std::max(mu1_s, mu2_s), 0.1);
  EXPECT_EQ(est["refits"].get<int>(), 0);
  // It estimates in every mode (z does not depend on the correction): in PROGRAM it finds the same errors.
  const json& ep = m["PROGRAM"]["estimate"];
  EXPECT_FALSE(ep["in_use"].get<bool>());
  EXPECT_NEAR(ep["time_bias_s"].get<double>(), 0.02, 0.002);
  EXPECT_NEAR(ep["misalignment_mrad"][0].get<double>(), mu1_true, 0.1);
}

TEST(Receiver, TheEstimatorRunsTheFigure43Sequence) {
  // Figure 4.3 with the estimator's correction in AUGMENT: it has estimated since the signal came (in
  // AUTOTRACK and PROGRAM too), so on entry the offset goes at once, blended in over a second, with no
  // overshoot; bumpless across every switch.
  const fs::path dir = out_dir("fig43-est");
  const fs::path sc = variant("fig43_sequence.pbtxt", "", dir / "cfg",
                              {{"mode: \"AUGMENT\"", "mode: \"AUGMENT_ESTIMATOR\""}});
  const json s = scenario(sc.string(), dir / "run");
  const Csv t = read_csv(dir / "run" / "truth.csv");
  const double in_prog = mean_x_offset(t, 120, 135);
  const double settled = mean_x_offset(t, 140, 215);
  double worst = 0;
  for (double a = 137; a < 215; a += 2) worst = std::max(worst, std::abs(mean_x_offset(t, a, a + 2)));
  std::printf(
      "figure 4.3 with the estimator: program %.3f, augment (5-80 s in) %.3f, worst 2 s mean %.3f mrad\n",
      in_prog * 1e3, settled * 1e3, worst * 1e3);
  EXPECT_GT(std::abs(in_prog), 1.0e-3);
  EXPECT_LT(std::abs(settled), 0.1 * std::abs(in_prog));
  EXPECT_LT(worst, 0.2 * std::abs(in_prog));
  ASSERT_TRUE(s.contains("estimate"));
  EXPECT_TRUE(s["estimate"]["in_use"].get<bool>());
  expect_bumpless(dir / "run", 5 * kDeg);
}

TEST(Receiver, ALossOfSignalMidPassKeepsTheEstimatorOnTheModel) {
  // The error-budget pass in AUGMENT with a 10 s fade after culmination (160-170 s), where the rate, and
  // with it the time error's share of the predict error, falls fastest. The report's filter freezes its
  // last output, which was right for the rate before the fade; the estimator holds its model and keeps
  // evaluating it along the pass. (A fade across culmination, before the pass has shown the rate's change,
  // finds the time bias poorly known: there the estimator is only somewhat better, 0.36 against 0.48 mrad.)
  const fs::path dir = out_dir("los-est");
  std::map<std::string, double> fade_max, fade_rms;
  for (const std::string mode : {"AUGMENT", "AUGMENT_ESTIMATOR"}) {
    const fs::path sc =
        variant("error_budget_1972.pbtxt",
                "timeline { at_s: 160 label: \"fade\" }\ntimeline { at_s: 170 label: \"back\" }\n",
                dir / ("cfg-" + mode),
                {{"compare_modes: \"AUTOTRACK\"\n", ""},
                 {"compare_modes: \"PROGRAM\"\n", ""},
                 {"compare_modes: \"AUGMENT\"\n", ""},
                 {"compare_modes: \"AUGMENT_ESTIMATOR\"\n", ""},
                 {"mode: \"TRACK\"", "mode: \"" + mode + "\""},
                 {"truth { ", "truth { signal_loss { from_s: 160 to_s: 170 } "}});
    const json s = scenario(sc.string(), dir / mode);
    const json* fade = segment(s, "fade");
    ASSERT_TRUE(fade) << s.dump();
    fade_max[mode] = (*fade)["tracking_error_max_mrad"];
    fade_rms[mode] = (*fade)["tracking_error_rms_mrad"];
    // The servo stayed in AUGMENT through the fade (the correction stayed valid), and the estimate was held.
    const Csv st = read_csv(dir / mode / "servo_status.csv");
    for (std::size_t r = 0; r < st.rows.size(); ++r) {
      if (st.num(r, "t_s") > 161 && st.num(r, "t_s") < 169) {
        EXPECT_EQ(st.str(r, "mode"), "AUGMENT") << mode;
      }
    }
  }
  std::printf(
      "fade after culmination, tracking error rms / max (mrad): filter %.3f / %.3f, estimator %.3f / %.3f\n",
      fade_rms["AUGMENT"], fade_max["AUGMENT"], fade_rms["AUGMENT_ESTIMATOR"], fade_max["AUGMENT_ESTIMATOR"]);
  EXPECT_LT(fade_max["AUGMENT_ESTIMATOR"], 0.3);
  EXPECT_LT(fade_rms["AUGMENT_ESTIMATOR"], 0.5 * fade_rms["AUGMENT"]);
}

TEST(Receiver, AFadeInAutotrackFallsToThePredictsAndAutotrackComesBackWithTheSignal) {
  // Figure 4.3's AUTOTRACK segment (80-110 s; the RF axis 1 mrad out, which AUTOTRACK takes out and
  // PROGRAM shows) with a 3 s fade at 90 s. The servo coasts 0.25 s, falls to PROGRAM on the predicts,
  // and enters AUTOTRACK again by itself on the third valid track error after the fade
  // (autotrack.resume_within_s, which this station sets to 30 s: it is off by default), taking the offset
  // out again.
  const fs::path dir = out_dir("fade-autotrack");
  std::string station_text = read_text(kSrc + "/deploy/stations/sim40.pbtxt");
  const std::string profiles = "profiles: \"../";
  station_text.replace(station_text.find(profiles), profiles.size(), "profiles: \"" + kSrc + "/deploy/");
  fs::create_directories(dir / "cfg");
  const fs::path station = dir / "cfg" / "resume.pbtxt";
  std::ofstream(station) << station_text << "\nautotrack { resume_within_s: 30 }\n";
  const fs::path sc = variant("fig43_sequence.pbtxt", "", dir / "cfg",
                              {{"duration_s: 230", "duration_s: 112"},
                               {"timeline { at_s: 135 label: \"augment\" mode: \"AUGMENT\" }\n", ""},
                               {"timeline { at_s: 215 label: \"after\" }\n", ""},
                               {"truth { ", "truth { signal_loss { from_s: 90 to_s: 93 } "}});
  std::string text = read_text(sc);
  const std::string key = "station: \"" + kSrc + "/deploy/stations/sim40.pbtxt\"";
  text.replace(text.find(key), key.size(), "station: \"" + station.string() + "\"");
  std::ofstream(sc) << text;
  scenario(sc.string(), dir / "run");
  const Csv st = read_csv(dir / "run" / "servo_status.csv");
  double resumed_at = NAN;
  for (std::size_t r = 0; r < st.rows.size(); ++r) {
    const double ts = st.num(r, "t_s");
    if (ts > 85 && ts < 90) {
      EXPECT_EQ(st.str(r, "mode"), "AUTOTRACK") << ts;
    }
    if (ts > 90.4 && ts < 93) {
      EXPECT_EQ(st.str(r, "mode"), "PROGRAM") << ts;
      EXPECT_EQ(st.str(r, "cause"), "CAUSE_SIGNAL_LOST_PROGRAM") << ts;
    }
    if (ts >= 93 && std::isnan(resumed_at) && st.str(r, "mode") == "AUTOTRACK") {
      resumed_at = ts;
      EXPECT_EQ(st.str(r, "cause"), "CAUSE_AUTOTRACK_RESUMED");
    }
    if (ts > 94 && ts < 110) {
      EXPECT_EQ(st.str(r, "mode"), "AUTOTRACK") << ts;
    }
  }
  // Three frames at 20 Hz after the signal returns, plus the receiver-to-servo chain of a tick.
  EXPECT_GE(resumed_at, 93.0);
  EXPECT_LE(resumed_at, 93.3);
  const Csv t = read_csv(dir / "run" / "truth.csv");
  const double before = mean_x_offset(t, 85, 90), fade = mean_x_offset(t, 91.5, 93),
               after = mean_x_offset(t, 97, 110);
  std::printf(
      "fade in AUTOTRACK: mean X offset before %.3f, in PROGRAM %.3f, after %.3f mrad; AUTOTRACK again at "
      "%.2f s\n",
      before * 1e3, fade * 1e3, after * 1e3, resumed_at);
  EXPECT_GT(std::abs(fade), 0.5e-3) << "PROGRAM shows the RF axis's misalignment";
  EXPECT_LT(std::abs(after), 0.3e-3) << "AUTOTRACK takes it out again";
  expect_bumpless(dir / "run", 5 * kDeg);
}

TEST(Receiver, TheEstimatedTimeBiasHandedToThePointingServiceMovesTheEstimate) {
  // The error-budget pass in AUGMENT_ESTIMATOR; at 175 s the operator hands the estimate's time bias
  // (about 20 ms) to the pointing service. The demand now runs that much ahead, the estimate moves by as
  // much at once (it is of the error of the demand), and the antenna does not notice: no refused samples,
  // no restart, the tracking error after the change as before it.
  const fs::path dir = out_dir("bias-handover");
  const fs::path sc = variant(
      "error_budget_1972.pbtxt",
      "timeline { at_s: 175 label: \"handed\" pointing: \"TIME_BIAS\" pointing_value: 0.02 }\n", dir / "cfg",
      {{"compare_modes: \"AUTOTRACK\"\n", ""},
       {"compare_modes: \"PROGRAM\"\n", ""},
       {"compare_modes: \"AUGMENT\"\n", ""},
       {"compare_modes: \"AUGMENT_ESTIMATOR\"\n", ""},
       {"mode: \"TRACK\"", "mode: \"AUGMENT_ESTIMATOR\""},
       {"timeline { at_s: 200 label: \"after\" }\n", ""}});
  const json s = scenario(sc.string(), dir / "run");
  ASSERT_TRUE(s.contains("estimate")) << s.dump();
  const json& est = s["estimate"];
  const double left = est["time_bias_s"];
  std::printf(
      "after a 20 ms time bias handed over: the estimate is %.3f +- %.3f ms; refused %d, restarts %d\n",
      left * 1e3, est["time_bias_sigma_s"].get<double>() * 1e3, est["refused"].get<int>(),
      est["refits"].get<int>());
  EXPECT_NEAR(left, 0.0, 0.003);  // 20 ms injected, 20 ms handed: what the demand leaves
  EXPECT_EQ(est["refits"].get<int>(), 0);
  EXPECT_LT(est["refused"].get<int>(), 5);
  const json* track = segment(s, "track");
  const json* handed = segment(s, "handed");
  ASSERT_TRUE(track && handed);
  EXPECT_LT((*handed)["tracking_error_max_mrad"].get<double>(), 0.35);
  EXPECT_LT((*handed)["tracking_error_rms_mrad"].get<double>(),
            1.5 * (*track)["tracking_error_rms_mrad"].get<double>());
  // The pointing service took it.
  bool done = false;
  for (const auto& a : s["acks"])
    if (a["command_topic"] == "meridian/pointing/request" && a["status"] == "ACK_DONE" &&
        a["reason"].get<std::string>().find("time bias 0.02") != std::string::npos)
      done = true;
  EXPECT_TRUE(done) << s["acks"].dump(1);
}

TEST(Receiver, AcquisitionByScanThenTheEstimatorInAugment) {
  // The acquisition scenario with a predict error the correction can take (0.3 deg, within the 0.5 deg
  // limit and the beam): the scan acquires, the servo goes to AUGMENT on the estimator, which learns the
  // offset from the receiver and puts the RF axis on the star; the report's filter alike.
  const fs::path dir = out_dir("acq-est");
  std::map<std::string, double> rms;
  for (const std::string mode : {"AUGMENT", "AUGMENT_ESTIMATOR"}) {
    const fs::path sc = variant("acquisition_xy.pbtxt", "", dir / ("cfg-" + mode),
                                {{"pointing: \"POSITION_BIAS\" pointing_value: 1.0",
                                  "pointing: \"POSITION_BIAS\" pointing_value: 0.3"},
                                 {"acquire: \"AUTOTRACK\"", "acquire: \"" + mode + "\""}});
    const json s = scenario(sc.string(), dir / mode);
    const json* trk = segment(s, "tracking");
    ASSERT_TRUE(trk);
    rms[mode] = (*trk)["tracking_error_rms_mrad"];
    const Csv st = read_csv(dir / mode / "servo_status.csv");
    EXPECT_EQ(st.str(st.rows.size() - 1, "mode"), "AUGMENT") << mode;
    std::vector<std::string> phases;
    for (const auto& a : s["autotrack"]) phases.push_back(a["phase"]);
    ASSERT_FALSE(phases.empty());
    EXPECT_EQ(phases.back(), "PHASE_ACQUIRED") << mode;
  }
  std::printf(
      "acquired, then AUGMENT on a 0.3 deg predict error: tracking rms filter %.3f, estimator %.3f mrad\n",
      rms["AUGMENT"], rms["AUGMENT_ESTIMATOR"]);
  EXPECT_LT(rms["AUGMENT_ESTIMATOR"], 0.5);
  EXPECT_LT(rms["AUGMENT_ESTIMATOR"], rms["AUGMENT"]);
}

TEST(Receiver, Figure43SequenceAutotrackProgramAugment) {
  const fs::path dir = out_dir("fig43");
  const json s = scenario(kSrc + "/deploy/scenarios/fig43_sequence.pbtxt", dir);
  const Csv t = read_csv(dir / "truth.csv");
  // AUTOTRACK tracks the RF axis onto the target: no mean offset beyond the noise's average.
  const double in_auto = mean_x_offset(t, 95, 110);
  // PROGRAM: the misalignment (1 mrad) and the late predicts (10 ms x the X rate) appear as an offset.
  const double in_prog = mean_x_offset(t, 120, 135);
  // AUGMENT: the filter takes it out, after one overshoot (K_f = 0.628 rad/s: a second-order response with
  // damping 0.5, 16 % overshoot, settled within ~15 s).
  const double settled = mean_x_offset(t, 170, 215);
  std::printf("figure 4.3: mean X offset autotrack %.3f, program %.3f, augment (35-80 s in) %.3f mrad\n",
              in_auto * 1e3, in_prog * 1e3, settled * 1e3);
  EXPECT_LT(std::abs(in_auto), 0.3e-3);
  EXPECT_GT(std::abs(in_prog), 1.0e-3);
  EXPECT_LT(std::abs(settled), 0.15 * std::abs(in_prog));
  // One overshoot: the 2 s means cross zero, and the far side peaks at a fraction of the offset.
  double extreme = 0;
  for (double a = 136; a < 170; a += 2) {
    const double v = mean_x_offset(t, a, a + 2);
    if (v * in_prog < 0) extreme = std::max(extreme, std::abs(v));
  }
  EXPECT_GT(extreme, 0.02 * std::abs(in_prog));
  EXPECT_LT(extreme, 0.6 * std::abs(in_prog));
  expect_bumpless(dir, 5 * kDeg);
}

TEST(Receiver, AcquisitionFromAOneDegreeOffsetByScan) {
  const fs::path dir = out_dir("acq");
  const json s = scenario(kSrc + "/deploy/scenarios/acquisition_xy.pbtxt", dir);
  std::vector<std::string> phases;
  for (const auto& a : s["autotrack"]) phases.push_back(a["phase"]);
  ASSERT_GE(phases.size(), 3u);
  EXPECT_EQ(phases[phases.size() - 2], "PHASE_SCANNING");
  EXPECT_EQ(phases.back(), "PHASE_ACQUIRED");
  // Before the scan the 1 deg offset is beyond the beam; after acquisition AUTOTRACK holds the star within
  // the noise response (~1.6 mrad rms on the sky).
  const json* pre = segment(s, "preposition");
  const json* trk = segment(s, "tracking");
  ASSERT_TRUE(pre && trk);
  const Csv st = read_csv(dir / "servo_status.csv");
  EXPECT_EQ(st.str(st.rows.size() - 1, "mode"), "AUTOTRACK");
  EXPECT_LT((*trk)["tracking_error_rms_mrad"].get<double>(), 2.5);
  EXPECT_LT((*trk)["tracking_error_max_mrad"].get<double>(), 8.0);
  const Csv t = read_csv(dir / "truth.csv");
  double before = 0;
  for (std::size_t r = 0; r < t.rows.size(); ++r)
    if (t.num(r, "t_s") > 15 && t.num(r, "t_s") < 20)
      before = std::max(before, t.num(r, "pointing_error_rad"));
  EXPECT_GT(before, 0.9 * kDeg);
}

TEST(Receiver, LossOfSignalMidPassIsSafeAndAnnounced) {
  // AUTOTRACK on the reference pass; the signal fades for 10 s at 130 s. After the 0.25 s coast the servo
  // goes to PROGRAM on the predicts (announced in its reason; the autotrack service raises its alarm) and the
  // antenna stays on the target (no predict error injected): nothing runs away.
  const fs::path dir = out_dir("los");
  const fs::path sc =
      variant("reference_pass_1972.pbtxt",
              "truth { signal_loss { from_s: 130 to_s: 140 } }\ntimeline { at_s: 90 label: \"autotrack\" "
              "mode: \"AUTOTRACK\" }\n"
              "timeline { at_s: 130 label: \"fade\" }\ntimeline { at_s: 141 label: \"back\" }\n",
              dir / "cfg");
  const json s = scenario(sc.string(), dir / "run");
  const Csv st = read_csv(dir / "run" / "servo_status.csv");
  double switched = -1;
  for (std::size_t r = 1; r < st.rows.size(); ++r) {
    if (st.num(r, "t_s") < 130) continue;
    if (st.str(r, "mode") == "PROGRAM" && st.str(r - 1, "mode") == "AUTOTRACK") {
      switched = st.num(r, "t_s");
      break;
    }
  }
  EXPECT_NEAR(switched, 130.25, 0.11);
  bool reason = false;
  const auto log = run("grep -c 'loss of signal: PROGRAM' " + (dir / "run" / "meridian-servo.log").string());
  reason = std::atoi(log.out.c_str()) > 0;
  EXPECT_TRUE(reason) << log.out;
  bool alarm = false;
  for (const auto& a : s["conditions"])
    if (a["code"] == "autotrack.signal" && a["active"].get<bool>()) alarm = true;
  EXPECT_TRUE(alarm);
  // The monitor's record of it, in scenario time.
  bool recorded = false;
  for (const auto& a : s["alarms"]) {
    if (a["code"] != "autotrack.signal") continue;
    recorded = true;
    EXPECT_EQ(a["component"], "receiver");
    EXPECT_EQ(a["severity"], "WARNING");
    EXPECT_GT(a["raised_s"].get<double>(), 100.0) << a.dump();
  }
  EXPECT_TRUE(recorded) << s["alarms"].dump(1);
  const json* fade = segment(s, "fade");
  ASSERT_TRUE(fade);
  EXPECT_LT((*fade)["tracking_error_max_mrad"].get<double>(), 8.0);  // the autotrack noise it had, decaying
  const json* back = segment(s, "back");
  EXPECT_LT((*back)["tracking_error_max_mrad"].get<double>(), 0.5);  // PROGRAM: on the predicts
  expect_bumpless(dir / "run", 5 * kDeg);
}

TEST(Receiver, LockstepRunWithEveryServiceRepeatsExactly) {
  // The figure 4.3 sequence runs all seven processes, the receiver noise included: twice, tick by tick
  // identical (the noise is seeded; every service answers tick k and the servo waits for all of them).
  const auto d1 = out_dir("det-all-1"), d2 = out_dir("det-all-2");
  scenario(kSrc + "/deploy/scenarios/fig43_sequence.pbtxt", d1);
  scenario(kSrc + "/deploy/scenarios/fig43_sequence.pbtxt", d2);
  // 230 s at 20 Hz: 4600 ticks.
  for (const char* file : {"servo_status.csv", "truth.csv", "pointing.csv"})
    expect_same_ticks(d1, d2, file, 4500);
}
