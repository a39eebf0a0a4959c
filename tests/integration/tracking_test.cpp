// Integration: PROGRAM track end to end, predict -> pointing -> servo -> gateway -> sim, every process real
// and in lockstep, each run on a DDS domain of its own from the allocator. Bounds are derived in each test.
#include <map>

#include "harness.hpp"

namespace {

struct Limits {
  double min_deg, max_deg, rate_deg_s, accel_deg_s2;
};
// deploy/stations/sim40.pbtxt and sim34_azel.pbtxt.
const std::array<Limits, 2> kXy = {Limits{-85, 85, 5, 10}, Limits{-85, 85, 5, 10}};
const std::array<Limits, 2> kAzEl = {Limits{-270, 270, 3, 6}, Limits{5, 88, 3, 6}};
constexpr double kPeriod = 0.05;

/// No command ever leaves the software limits: every pointing command and every servo command; and in
/// PROGRAM the servo's command never moves faster or accelerates harder than the axis allows.
void expect_commands_within_limits(const fs::path& out, const std::array<Limits, 2>& lim) {
  const Csv p = read_csv(out / "pointing.csv");
  ASSERT_GT(p.rows.size(), 100u);
  for (std::size_t r = 0; r < p.rows.size(); ++r) {
    for (int i = 0; i < 2; ++i) {
      const double v = p.num(r, "pos" + std::to_string(i + 1) + "_rad");
      const auto& l = lim[static_cast<std::size_t>(i)];
      ASSERT_GE(v, l.min_deg * kDeg - 1e-12) << "pointing row " << r;
      ASSERT_LE(v, l.max_deg * kDeg + 1e-12) << "pointing row " << r;
    }
  }
  const Csv s = read_csv(out / "servo_status.csv");
  std::size_t program = 0;
  for (std::size_t r = 0; r < s.rows.size(); ++r) {
    for (int i = 0; i < 2; ++i) {
      const std::string c = "cmd" + std::to_string(i + 1) + "_rad";
      const auto& l = lim[static_cast<std::size_t>(i)];
      ASSERT_GE(s.num(r, c), l.min_deg * kDeg - 1e-9) << "servo row " << r;
      ASSERT_LE(s.num(r, c), l.max_deg * kDeg + 1e-9) << "servo row " << r;
      if (r < 2 || s.str(r, "mode") != "PROGRAM" || s.str(r - 1, "mode") != "PROGRAM" ||
          s.str(r - 2, "mode") != "PROGRAM" || s.num(r, "tick") - s.num(r - 2, "tick") != 2)
        continue;
      const double v1 = (s.num(r, c) - s.num(r - 1, c)) / kPeriod,
                   v0 = (s.num(r - 1, c) - s.num(r - 2, c)) / kPeriod;
      EXPECT_LE(std::abs(v1), l.rate_deg_s * kDeg * (1 + 1e-6) + 1e-9)
          << "servo row " << r << " axis " << i + 1;
      EXPECT_LE(std::abs(v1 - v0) / kPeriod, l.accel_deg_s2 * kDeg * (1 + 1e-6) + 1e-6) << "servo row " << r;
      ++program;
    }
  }
  EXPECT_GT(program, 100u);
}

bool has_event(const json& summary, const std::string& code) {
  for (const auto& e : summary["plan"]["events"])
    if (e["code"] == "PLAN_" + code) return true;
  return false;
}

}  // namespace

TEST(Tracking, ReferencePass1972ServoErrorAgainstTheReportAndFeedForward) {
  // The 1972 report's section 4.2: a type II loop lags an accelerating command by theta''/K_a. Over a 160.9 km
  // overhead pass the X axis accelerates at most 0.65 a^2 (a = v/h, its section 4.1); K_a, the low-frequency
  // gain of the open loop, follows from the station's compensation: K_p C_gain A_gain times the rate loop's
  // DC gain K_h / (1 + K_h B_gain K_v K_t) (u = A[K_p C e] - B[K_v tach], tach = K_t rate).
  const double mu = 398600.4418, R = 6371.0, h = 160.9;
  const double a = std::sqrt(mu / (R + h)) / h;
  const double accel_max = 0.65 * a * a;
  const double kh = 0.0149, ka = 186 * 12.1 * 1.96 * kh / (1 + kh * 0.75 * 8 * 100);
  const double predicted_mrad = accel_max / ka * 1e3;
  const fs::path dir = out_dir("ref");
  const json off = scenario(
      variant("reference_pass_1972.pbtxt", "feed_forward: false\n", dir / "cfg").string(), dir / "off");
  const json on = scenario(kSrc + "/deploy/scenarios/reference_pass_1972.pbtxt", dir / "on");
  const json* p_off = segment(off, "pass");
  const json* p_on = segment(on, "pass");
  ASSERT_TRUE(p_off && p_on);
  const double off_max = (*p_off)["servo_error_max_mrad"], on_max = (*p_on)["servo_error_max_mrad"];
  const double off_rms = (*p_off)["servo_error_rms_mrad"], on_rms = (*p_on)["servo_error_rms_mrad"];
  std::printf(
      "reference pass: K_a %.2f 1/s^2, peak accel %.5f rad/s^2 -> predicted lag %.3f mrad; measured "
      "without feed-forward max %.3f rms %.3f, with max %.3f rms %.3f mrad; the 1972 report's 0.0419 mrad\n",
      ka, accel_max, predicted_mrad, off_max, off_rms, on_max, on_rms);
  // Without feed-forward the loop's lag is the type II prediction (tach ripple, friction and encoder
  // quantisation add a little).
  EXPECT_GT(off_max, 0.6 * predicted_mrad);
  EXPECT_LT(off_max, 1.6 * predicted_mrad);
  // The 1972 report's 0.0419 mrad is smaller than both: its equivalent sinusoid has an acceleration amplitude
  // A w^2 = 1.28 * 0.0254^2 = 0.00083 rad/s^2 (not the 0.00153 peak) and its loop K_a = w_c^2 / 2 = 19.7
  // (a plain lead-lag), where the 1972 compensation's C lead at 1/1.1 s leaves K_a near 6.6. Scaled by both
  // ratios it is 0.0419 * 1.85 * 3.0 = 0.23 mrad, the prediction above.
  EXPECT_GT(off_max, 0.0419);
  EXPECT_NEAR(0.0419 * (accel_max / (1.28 * 0.0254 * 0.0254)) * ((6.28 * 6.28 / 2) / ka), predicted_mrad,
              0.15 * predicted_mrad);
  // Feed-forward of the command's rate (and acceleration, through A's lag) supplies the drive the motion
  // needs, so the loop no longer needs an error to make it: what remains is friction, ripple and noise.
  EXPECT_LT(on_max, 0.5 * off_max);
  EXPECT_LT(on_rms, 0.4 * off_rms);
  // No predict error was injected: the tracking error is the servo error (plus encoder quantisation).
  EXPECT_LT((*p_on)["tracking_error_max_mrad"].get<double>(), on_max + 0.03);
  EXPECT_EQ(on["plan"]["strategy"], "STRATEGY_DIRECT");
  expect_commands_within_limits(dir / "on", kXy);
}

TEST(Tracking, LeoPassFromTleOnXy) {
  // The pass culminates at 87.7 deg from 400 km: peak X rate about 1.1 deg/s, peak acceleration about
  // 0.25 of the reference pass's, so the feed-forward loop's error stays below that pass's 0.11 mrad; the
  // predicts (SGP4 in the predict service) and the truth (SGP4 in the sim) agree to micro-radians.
  const fs::path dir = out_dir("leo-xy");
  const json s = scenario(kSrc + "/deploy/scenarios/leo_pass_xy.pbtxt", dir);
  const json* pass = segment(s, "pass");
  ASSERT_TRUE(pass);
  ASSERT_TRUE(pass->contains("tracking_error_rms_mrad"));
  EXPECT_LT((*pass)["tracking_error_rms_mrad"].get<double>(), 0.05);
  EXPECT_LT((*pass)["tracking_error_max_mrad"].get<double>(), 0.2);
  EXPECT_GT((*pass)["tracking_samples"].get<int>(), 7000);
  EXPECT_EQ(s["plan"]["strategy"], "STRATEGY_DIRECT");
  EXPECT_TRUE(s["plan"]["feasible"].get<bool>());
  expect_commands_within_limits(dir, kXy);
}

TEST(Tracking, LeoKeyholePassOnAzElIsPlannedAnnouncedAndFlownAsPlanned) {
  const fs::path dir = out_dir("leo-azel");
  const json s = scenario(kSrc + "/deploy/scenarios/leo_keyhole_azel.pbtxt", dir);
  const json& plan = s["plan"];
  ASSERT_TRUE(plan.contains("strategy"));
  // Chosen and announced before AOS: the plan exists when time starts, culmination is minutes later.
  EXPECT_EQ(plan["strategy"], "STRATEGY_PASS_THROUGH");
  EXPECT_TRUE(has_event(s, "KEYHOLE"));
  EXPECT_TRUE(has_event(s, "RATE"));
  EXPECT_TRUE(has_event(s, "WRAP"));
  const double epoch = s["epoch_tai_ns"].get<double>();
  EXPECT_GT((plan["culmination_tai_ns"].get<double>() - epoch) * 1e-9, 120.0);
  EXPECT_GT(plan["culmination_el_rad"].get<double>(), 85.0 * kDeg);
  // Flown as planned: the largest tracking error is the one the plan announced (the servo adds its own
  // fraction of a milliradian), and away from the announced stretch the track is as good as on XY.
  const json* pass = segment(s, "pass");
  ASSERT_TRUE(pass);
  const double planned = plan["planned_error_max_rad"].get<double>() * 1e3;
  EXPECT_LT((*pass)["tracking_error_max_mrad"].get<double>(), planned + 1.0);
  EXPECT_GT((*pass)["tracking_error_max_mrad"].get<double>(), 0.5 * planned);
  double lag_from = 1e30, lag_to = -1e30;
  for (const auto& e : plan["events"]) {
    if (e["code"] != "PLAN_LAG") continue;
    lag_from = std::min(lag_from, (e["from_tai_ns"].get<double>() - epoch) * 1e-9);
    lag_to = std::max(lag_to, (e["to_tai_ns"].get<double>() - epoch) * 1e-9);
  }
  ASSERT_LT(lag_from, lag_to);
  const Csv t = read_csv(dir / "truth.csv");
  double outside_max = 0;
  std::size_t outside = 0;
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    const double ts = t.num(r, "t_s");
    if (ts < 125 || ts > 515 || (ts > lag_from - 5 && ts < lag_to + 5) ||
        t.num(r, "target_el_rad") < 10 * kDeg)
      continue;
    outside_max = std::max(outside_max, t.num(r, "pointing_error_rad") * 1e3);
    ++outside;
  }
  EXPECT_GT(outside, 4000u);
  EXPECT_LT(outside_max, 0.5);
  expect_commands_within_limits(dir, kAzEl);
}

TEST(Tracking, StarCase2AcrossTheMeridian) {
  const fs::path dir = out_dir("star");
  const json s = scenario(kSrc + "/deploy/scenarios/star_case2.pbtxt", dir);
  const json* tr = segment(s, "transit");
  ASSERT_TRUE(tr);
  // A star moves at 1e-4 rad/s: the servo's lag is nil and refraction is modelled alike in predicts and sky.
  EXPECT_LT((*tr)["tracking_error_rms_mrad"].get<double>(), 0.05);
  EXPECT_LT((*tr)["tracking_error_max_mrad"].get<double>(), 0.15);
  // The azimuth rate at transit, omega cos(dec) / sin(lat - dec), with the star's apparent declination of
  // date: ICRS 29.0906 deg plus 26 years of precession, 20.04"/yr cos(RA) (the annual precession in
  // declination), 29.235 deg; sidereal rate: 3.753e-4 rad/s. The 1956 report's 3.663e-4 is dec 29.0 with
  // the solar rate; at transit the rate grows fast with declination (1/sin(lat - dec)), hence 2.5 %.
  const double lat = 39 * kDeg, dec = (29.09056 + 26.0 * 20.04 / 3600 * std::cos(2.09708 * kDeg)) * kDeg;
  const double expected = 7.2921159e-5 * std::cos(dec) / std::sin(lat - dec);
  const Csv p = read_csv(dir / "pointing.csv");
  double vmax = 0, cmin = 1e9, cmax = -1e9, jump = 0;
  for (std::size_t r = 0; r < p.rows.size(); ++r) {
    if (p.num(r, "t_s") < 60) continue;
    vmax = std::max(vmax, std::abs(p.num(r, "vel1_rad_s")));
    cmin = std::min(cmin, p.num(r, "pos1_rad"));
    cmax = std::max(cmax, p.num(r, "pos1_rad"));
    if (r > 0) jump = std::max(jump, std::abs(p.num(r, "pos1_rad") - p.num(r - 1, "pos1_rad")));
  }
  EXPECT_NEAR(vmax, expected, 0.01 * expected);
  EXPECT_NEAR(vmax, 3.663e-4, 0.03 * 3.663e-4);
  // Through due south without unwinding: the wrap sector holds 180 deg.
  EXPECT_LT(cmin, M_PI);
  EXPECT_GT(cmax, M_PI);
  EXPECT_LT(jump, 1e-4);
  expect_commands_within_limits(dir, kAzEl);
}

TEST(Tracking, LateJoiningPointingServicePicksUpThePredictTable) {
  LocalStation station("late");
  station.start("meridian-predict");
  const std::string ctl = station.ctl();
  // A real-time station: the table lies ahead of now.
  const CmdResult t = run(ctl + "target --star 279.2347,38.7837 --from " + utc_in(30) + " --to " + utc_in(900));
  EXPECT_EQ(t.rc, 0) << t.out;
  // Only now does the pointing service start: the table reaches it from the state class's history.
  station.start("meridian-pointing");
  bool planned = false;
  json st;
  for (int i = 0; i < 10 && !planned; ++i) {
    const CmdResult e = run(ctl + "echo meridian/pointing/state --json --count 1 --timeout 5");
    std::stringstream lines(e.out);
    std::string line;
    while (std::getline(lines, line)) {
      if (line.empty() || line[0] != '{') continue;
      st = json::parse(line);
      planned = !st["target"].get<std::string>().empty();
    }
  }
  EXPECT_TRUE(planned) << st.dump();
  EXPECT_EQ(st["strategy"], "STRATEGY_DIRECT");
  EXPECT_EQ(st["request"]["kind"], "TARGET_STAR");  // the request behind the plan, for a predict restart
}

TEST(Tracking, TargetChangeMidPassIsClean) {
  // Mid-pass the predict service is asked for another orbit (north to south); the pointing service
  // replans and the servo's shaper carries the axes over within the rate and acceleration limits.
  const fs::path dir = out_dir("retarget");
  const fs::path sc =
      variant("reference_pass_1972.pbtxt",
              "timeline { at_s: 130 label: \"retarget\" retarget { name: \"NS, \\\"160.9\\\" km\" circular { "
              "height_km: 160.9 track_az_deg: 180 tca_s: 170 } } }\n"
              "timeline { at_s: 160 label: \"new\" }\n",
              dir / "cfg");
  const json s = scenario(sc.string(), dir / "run");
  const Csv st = read_csv(dir / "run" / "servo_status.csv");
  std::size_t after = 0;
  for (std::size_t r = 0; r < st.rows.size(); ++r) {
    if (st.num(r, "t_s") < 2) continue;
    EXPECT_EQ(st.str(r, "mode"), "PROGRAM") << "row " << r;  // never braked, never faulted
    if (st.num(r, "t_s") >= 160 && st.num(r, "t_s") < 225) {
      EXPECT_LT(std::hypot(st.num(r, "err1_rad"), st.num(r, "err2_rad")), 0.5e-3) << "t " << st.num(r, "t_s");
      ++after;
    }
  }
  EXPECT_GT(after, 1000u);
  const Csv p = read_csv(dir / "run" / "pointing.csv");
  // A name with a comma and quotes stays one CSV field (RFC 4180).
  EXPECT_EQ(p.str(p.rows.size() - 1, "target"), "NS, \"160.9\" km");
  expect_commands_within_limits(dir / "run", kXy);
}

TEST(Tracking, SpiralScanAboutTheStar) {
  // The 3.4 scan, 0.05 deg/s out to 0.5 deg, superimposed on the program track: the antenna leaves the
  // star by the spiral's radius, reaches r_max at the end (z_max^2 = (5 pi / w)^2 = 78.6 s), then tracks.
  const fs::path dir = out_dir("scan");
  const fs::path sc =
      variant("star_case2.pbtxt",
              "timeline { at_s: 100 label: \"scan\" pointing: \"SCAN_START\" pointing_value: 0.05 "
              "pointing_value: 0.5 }\ntimeline { at_s: 200 label: \"after\" }\n",
              dir / "cfg");
  std::string text;
  {
    std::ifstream in(sc);
    std::stringstream ss;
    ss << in.rdbuf();
    text = ss.str();
  }
  text.replace(text.find("duration_s: 1000"), 16, "duration_s: 300");
  std::ofstream(sc) << text;
  const json s = scenario(sc.string(), dir / "run");
  const json* scan = segment(s, "scan");
  const json* after = segment(s, "after");
  ASSERT_TRUE(scan && after);
  EXPECT_NEAR((*scan)["tracking_error_max_mrad"].get<double>(), 0.5 * kDeg * 1e3, 0.1 * 0.5 * kDeg * 1e3);
  EXPECT_LT((*after)["tracking_error_rms_mrad"].get<double>(), 0.05);
}

namespace {
/// A copy of a shipped station file with its profiles made absolute, `plant_extra` put inside its plant
/// block and `extra` (top-level messages the file does not have) appended.
fs::path station_variant(const std::string& shipped, const std::string& plant_extra, const std::string& extra,
                         const fs::path& dir) {
  std::ifstream in(kSrc + "/deploy/stations/" + shipped);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  const std::string plant = "plant { ";
  text.replace(text.find(plant), plant.size(), plant + plant_extra + " ");
  const std::string dds = "dds { domain: 0 }";
  text.replace(text.find(dds), dds.size(), "dds { profiles: \"" + kSrc + "/deploy/profiles/meridian.xml\" }");
  fs::create_directories(dir);
  const fs::path p = dir / shipped;
  std::ofstream(p) << text << extra;
  return p;
}

fs::path scenario_on(const fs::path& station, const std::string& shipped, const std::string& extra,
                     const fs::path& dir) {
  const fs::path sc = variant(shipped, extra, dir);
  std::ifstream in(sc);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  const std::string key = "station: \"";
  const auto a = text.find(key) + key.size();
  text.replace(a, text.find('"', a) - a, station.string());
  std::ofstream(sc) << text;
  return sc;
}
}  // namespace

TEST(Tracking, PointingModelCorrectsTheMountsGeometricErrors) {
  // The simulated mount has TPOINT-style errors (plant.mount_errors); without a model the antenna misses
  // the star by about their size on the sky, with the same terms in pointing.model it does not, and an RF
  // axis misaligned by 0.01 deg across shows as a steady 0.175 mrad.
  const fs::path dir = out_dir("model");
  const std::string errors =
      "mount_errors { ia_arcsec: 60 ie_arcsec: -30 ca_arcsec: 20 npae_arcsec: 15 an_arcsec: 25 aw_arcsec: "
      "-20 "
      "tf_arcsec: 40 }";
  const fs::path bare = station_variant("sim34_azel.pbtxt", errors, "", dir / "bare");
  const fs::path modelled = station_variant("sim34_azel.pbtxt", errors,
                                            "pointing { model { ia_arcsec: 60 ie_arcsec: -30 ca_arcsec: 20 "
                                            "npae_arcsec: 15 an_arcsec: 25 aw_arcsec: -20 "
                                            "tf_arcsec: 40 } }\n",
                                            dir / "modelled");
  auto shorter = [](const fs::path& sc) {
    std::ifstream in(sc);
    std::stringstream ss;
    ss << in.rdbuf();
    std::string text = ss.str();
    text.replace(text.find("duration_s: 1000"), 16, "duration_s: 200");
    std::ofstream(sc) << text;
  };
  const fs::path sc_bare = scenario_on(bare, "star_case2.pbtxt", "", dir / "s1");
  const fs::path sc_model = scenario_on(modelled, "star_case2.pbtxt", "", dir / "s2");
  const fs::path sc_mis =
      scenario_on(modelled, "star_case2.pbtxt",
                  "truth { rf_misalignment_deg: 0.01 rf_misalignment_deg: 0 }\n", dir / "s3");
  for (const auto& p : {sc_bare, sc_model, sc_mis}) shorter(p);
  const json a = scenario(sc_bare.string(), dir / "r1");
  const json b = scenario(sc_model.string(), dir / "r2");
  const json c = scenario(sc_mis.string(), dir / "r3");
  const json *ta = segment(a, "transit"), *tb = segment(b, "transit"), *tc = segment(c, "transit");
  ASSERT_TRUE(ta && tb && tc);
  const double arcsec_mrad = M_PI / 180 / 3600 * 1e3;
  // Uncorrected: at 80 deg elevation the terms add up to tens of arcseconds on the sky (IA alone is
  // 60" cos(80 deg) = 10", CA 20", NPAE 15" sin(80 deg), the tilts about 30", IE and TF 30-40").
  EXPECT_GT((*ta)["tracking_error_rms_mrad"].get<double>(), 30 * arcsec_mrad);
  EXPECT_LT((*ta)["tracking_error_max_mrad"].get<double>(), 200 * arcsec_mrad);
  EXPECT_LT((*tb)["tracking_error_rms_mrad"].get<double>(), 0.05);
  EXPECT_NEAR((*tc)["tracking_error_rms_mrad"].get<double>(), 0.01 * M_PI / 180 * 1e3, 0.03);
}

TEST(Tracking, InjectedTimeErrorShowsAsTrackingNotServoError) {
  // The truth runs 0.05 s ahead of the predicts: the antenna trails the satellite by its angular rate
  // times 0.05 s, 2.4 mrad at culmination of the reference pass (v / h = 0.0485 rad/s), while the servo,
  // which follows its command, sees nothing.
  const fs::path dir = out_dir("timeerr");
  const fs::path sc = variant("reference_pass_1972.pbtxt", "truth { time_error_s: 0.05 }\n", dir / "cfg");
  const json s = scenario(sc.string(), dir / "run");
  const json* pass = segment(s, "pass");
  ASSERT_TRUE(pass);
  const double a = std::sqrt(398600.4418 / (6371.0 + 160.9)) / 160.9;
  EXPECT_NEAR((*pass)["tracking_error_max_mrad"].get<double>(), a * 0.05 * 1e3, 0.1 * a * 0.05 * 1e3);
  EXPECT_LT((*pass)["servo_error_max_mrad"].get<double>(), 0.2);
}

TEST(Tracking, ProgramTrackInRealTime) {
  // The same processes on the system clock: a star tracked in PROGRAM at 20 Hz. Kochab (beta UMi, dec 74.2
  // deg) never sets at 39 deg north (lowest 23 deg), so the test runs at any hour. Scenario time 0 is
  // the runner's epoch (15 s after it starts, whole seconds); the slew to the star takes at most 18 s at
  // 5 deg/s; then the track is as good as in lockstep (the servo answers each frame within ~1 ms).
  const fs::path dir = out_dir("rt-track");
  fs::create_directories(dir);
  std::ofstream(dir / "rt.pbtxt") << "name: \"rt_star\"\nstation: \"" << kSrc
                                  << "/deploy/stations/sim40.pbtxt\"\nclock: REALTIME\nduration_s: 28\n"
                                     "target { name: \"Kochab\" ra_deg: 222.67636 dec_deg: 74.15550 }\n"
                                     "predict_from_s: 0\npredict_to_s: 100\n"
                                     "timeline { at_s: 0 label: \"preposition\" mode: \"PROGRAM\" }\n"
                                     "timeline { at_s: 22 label: \"track\" }\n";
  const json s = scenario((dir / "rt.pbtxt").string(), dir / "run");
  EXPECT_EQ(s["clock"], "realtime");
  const json* t = segment(s, "track");
  ASSERT_TRUE(t);
  EXPECT_GT((*t)["tracking_samples"].get<int>(), 100);
  EXPECT_LT((*t)["tracking_error_rms_mrad"].get<double>(), 0.1);
  EXPECT_LT((*t)["tracking_error_max_mrad"].get<double>(), 0.5);
}
