// The predict service's core: tables, the next pass, refusals, weather.
#include "predict_core.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace mp = meridian::predict;
namespace mt = meridian::time;

namespace {
const meridian::astro::GeodeticSite kSite{39 * M_PI / 180, -76.8 * M_PI / 180, 50};
mp::Request iss() {
  mp::Request r;
  r.kind = mp::TargetKind::kTle;
  r.text =
      "ISS (ZARYA)\n1 25544U 98067A   08264.51782528 -.00002182  00000-0 -11606-4 0  2927\n"
      "2 25544  51.6416 247.4627 0006703 130.5360 325.0288 15.72125391563537\n";
  r.from = mt::parse_iso_utc("2008-09-21T00:00:00Z");
  return r;
}
}  // namespace

TEST(PredictCore, NextPassRunsFromAosToLosAboveTheMask) {
  for (double mask_deg : {0.0, 10.0}) {
    mp::Table t;
    ASSERT_EQ(mp::build_table(iss(), kSite, t, {}, mask_deg * M_PI / 180), "");
    ASSERT_GT(t.rows.size(), 60u);
    EXPECT_NEAR(t.rows.front().el_rad * 180 / M_PI, mask_deg, 0.1);  // AOS within one second of the crossing
    EXPECT_NEAR(t.rows.back().el_rad * 180 / M_PI, mask_deg, 0.1);
    for (const auto& r : t.rows) EXPECT_GE(r.el_rad * 180 / M_PI, mask_deg - 0.1);
    EXPECT_EQ(t.target, "ISS (ZARYA)");
  }
}

TEST(PredictCore, ATableKeptFromOneRequestToTheNextKeepsItsBufferAndHoldsOnlyTheNewRows) {
  // The service keeps one Table at the largest a table can be: a request empties it, never replaces it.
  mp::Table t;
  t.rows.reserve(static_cast<std::size_t>(mp::kMaxRows));
  const auto* buffer = t.rows.data();
  ASSERT_EQ(mp::build_table(iss(), kSite, t), "");  // the next pass
  const std::size_t pass_rows = t.rows.size();
  EXPECT_EQ(t.rows.data(), buffer);
  mp::Request star;
  star.kind = mp::TargetKind::kStar;
  star.name = "Polaris";
  star.ra_rad = 37.95456 * M_PI / 180;
  star.dec_rad = 89.26411 * M_PI / 180;
  star.from = mt::parse_iso_utc("2008-09-21T01:00:00Z");
  star.to = star.from + 19999 * mt::kNsPerSecond;
  ASSERT_EQ(mp::build_table(star, kSite, t), "");
  EXPECT_EQ(t.rows.size(), 20000u);
  EXPECT_EQ(t.rows.data(), buffer);
  EXPECT_EQ(t.target, "Polaris");
  EXPECT_EQ(t.rows.front().tai, star.from);
  ASSERT_EQ(mp::build_table(iss(), kSite, t), "");
  EXPECT_EQ(t.rows.size(), pass_rows);
  EXPECT_EQ(t.rows.data(), buffer);
  EXPECT_EQ(t.target, "ISS (ZARYA)");
}

TEST(PredictCore, RefusalsSayWhy) {
  mp::Table t;
  auto r = iss();
  r.text[70] = '9';  // line 1's checksum
  EXPECT_NE(mp::build_table(r, kSite, t).find("request:2:69: checksum"), std::string::npos);
  r = iss();
  r.to = r.from + 30000 * mt::kNsPerSecond;
  EXPECT_NE(mp::build_table(r, kSite, t).find("longer than 20000 s"), std::string::npos);
  r.to = r.from - mt::kNsPerSecond;
  EXPECT_EQ(mp::build_table(r, kSite, t), "to_tai_ns is before from_tai_ns");
  r = iss();
  r.norad = 99999;
  EXPECT_NE(mp::build_table(r, kSite, t).find("no element set for NORAD 99999"), std::string::npos);
}

TEST(PredictCore, WeatherRefractsTheSun) {
  mp::Request r;
  r.kind = mp::TargetKind::kSun;
  r.from = mt::parse_iso_utc("2026-12-21T13:00:00Z");  // shortly after sunrise at 39 N, 76.8 W
  r.to = r.from;
  mp::Table dry, air;
  ASSERT_EQ(mp::build_table(r, kSite, dry), "");
  ASSERT_EQ(mp::build_table(r, kSite, air, meridian::astro::Weather{1013.25, 5.0, 0.5, 0.55}), "");
  ASSERT_EQ(dry.rows.size(), 1u);
  EXPECT_GT(air.rows[0].el_rad, dry.rows[0].el_rad);  // refraction lifts it
  EXPECT_LT((air.rows[0].el_rad - dry.rows[0].el_rad) * 180 / M_PI, 0.6);
}

TEST(PredictCore, FixedPositions) {
  mp::Request r;
  r.kind = mp::TargetKind::kFixedAzEl;
  r.fixed1_rad = 90 * M_PI / 180;
  r.fixed2_rad = 45 * M_PI / 180;
  r.from = mt::parse_iso_utc("2026-12-13T00:00:00Z");
  r.to = r.from + 10 * mt::kNsPerSecond;
  mp::Table t;
  ASSERT_EQ(mp::build_table(r, kSite, t), "");
  ASSERT_EQ(t.rows.size(), 11u);
  EXPECT_NEAR(t.rows[5].x_rad, 45 * M_PI / 180, 1e-12);  // due east at 45 deg: X = atan(E/V) = 45 deg
  EXPECT_NEAR(t.rows[5].y_rad, 0, 1e-12);
  r.kind = mp::TargetKind::kFixedXy;
  r.fixed1_rad = 0;
  r.fixed2_rad = 30 * M_PI / 180;
  ASSERT_EQ(mp::build_table(r, kSite, t), "");
  EXPECT_NEAR(t.rows[0].az_rad, 0, 1e-12);  // north
  EXPECT_NEAR(t.rows[0].el_rad, 60 * M_PI / 180, 1e-12);
  r.fixed2_rad = 2.0;
  EXPECT_EQ(mp::build_table(r, kSite, t),
            "fixed position: fixed2_rad = 2 rad is outside [-1.5708, 1.5708] rad");
}

TEST(PredictCore, ATableWhollyBeforeNowOrShortOfItsSpanIsRefused) {
  // 2008 elements, a 2008 span, asked in 2026: nothing ahead to fly.
  mp::Request r = iss();
  r.to = r.from + 600 * mt::kNsPerSecond;
  mp::Table t;
  const std::string why = mp::build_table(r, kSite, t, {}, 0.0, mt::parse_iso_utc("2026-12-15T00:00:00Z"));
  EXPECT_NE(why.find("wholly before now"), std::string::npos) << why;
  EXPECT_EQ(mp::build_table(r, kSite, t, {}, 0.0, r.from + 300 * mt::kNsPerSecond), "");  // still running
  EXPECT_EQ(mp::build_table(r, kSite, t, {}, 0.0, 0), "");                                // now unknown
}

TEST(PredictCore, AnEnvSpacingTooCoarseForTheBeamIsWarnedOf) {
  // ENV vectors of the ISS pass (from its SGP4 table) at 1 and 2 min spacing, asked for with the 40-ft
  // dish's S-band beam (0.74 deg): the vector interpolation at 1 min is far within a tenth of the beam, so
  // no warning; the angle interpolation of the same file and the 2 min file are judged by their own
  // estimated error, and a warning names the file, the spacing and the beam.
  mp::Table pass;
  ASSERT_EQ(mp::build_table(iss(), kSite, pass), "");
  const double beam = 1.2 * 299792458.0 / 2.2875e9 / 12.2;
  for (int spacing : {1, 2}) {
    std::string text = "satellite ISS\nspacing_min " + std::to_string(spacing) + "\n";
    for (std::size_t k = 0; k < pass.rows.size(); k += 60 * static_cast<std::size_t>(spacing)) {
      const auto& p = pass.rows[k];
      char line[200];
      std::snprintf(line, sizeof line, "%s %.6f %.6f %.6f\n", mt::iso_utc(p.tai).c_str(),
                    p.range_km * std::cos(p.el_rad) * std::sin(p.az_rad),
                    p.range_km * std::cos(p.el_rad) * std::cos(p.az_rad), p.range_km * std::sin(p.el_rad));
      text += line;
    }
    for (const auto how :
         {meridian::astro::EnvInterpolation::kVector, meridian::astro::EnvInterpolation::kAngles}) {
      mp::Request r;
      r.kind = mp::TargetKind::kEnv;
      r.source = "iss.env";
      r.text = text;
      r.env_interpolation = how;
      r.beamwidth_rad = beam;
      mp::Table t;
      ASSERT_EQ(mp::build_table(r, kSite, t), "") << spacing;
      mp::Target target;
      ASSERT_EQ(mp::Target::resolve(r, kSite, {}, target), "");
      const double err = target.interpolation_error_rad();
      const bool angles = how == meridian::astro::EnvInterpolation::kAngles;
      std::printf("ISS ENV at %d min, %s: estimated error %.4f deg (beam %.3f): %s\n", spacing,
                  angles ? "angles" : "vector", err * 180 / M_PI, beam * 180 / M_PI,
                  t.warning.empty() ? "no warning" : t.warning.c_str());
      EXPECT_EQ(t.warning.empty(), err <= 0.1 * beam);
      if (!t.warning.empty()) {
        EXPECT_NE(t.warning.find("iss.env"), std::string::npos);
        EXPECT_NE(t.warning.find(std::to_string(spacing) + " min spacing"), std::string::npos);
      }
      if (spacing == 1 && !angles) {
        EXPECT_TRUE(t.warning.empty()) << t.warning;
      }
    }
  }
}

TEST(PredictCore, AnXyAcquisitionMessageIsFlownByItsAnglesAndACoarseOneIsWarnedOf) {
  // The ISS pass as the 1972 report's X/Y acquisition message (angles only) at 1 min spacing: the
  // service interpolates its angles (the message allows nothing else), gives no range, and judges the
  // spacing by the estimated error against the beam. The estimate is held against the error measured
  // on the pass itself, every second above 10 deg, within a factor of ten either way.
  mp::Table pass;
  ASSERT_EQ(mp::build_table(iss(), kSite, pass), "");
  const double beam = 1.2 * 299792458.0 / 2.2875e9 / 12.2;
  const auto message = [&](int spacing, std::size_t count) {
    std::string text = "satellite ISS\nspacing_min " + std::to_string(spacing) + "\nutc x_deg y_deg\n";
    std::size_t n = 0;
    for (std::size_t k = 0; k < pass.rows.size() && n < count;
         k += 60 * static_cast<std::size_t>(spacing), ++n) {
      char line[160];
      std::snprintf(line, sizeof line, "%s %.6f %.6f\n", mt::iso_utc(pass.rows[k].tai).c_str(),
                    pass.rows[k].x_rad * 180 / M_PI, pass.rows[k].y_rad * 180 / M_PI);
      text += line;
    }
    return text;
  };
  {
    const int spacing = 1;  // the pass is 9 minutes: at 2 min it would hold five points, too few to tell
    mp::Request r;
    r.kind = mp::TargetKind::kXy;
    r.source = "iss.xy";
    r.text = message(spacing, 1000);
    r.beamwidth_rad = beam;
    r.env_interpolation = meridian::astro::EnvInterpolation::kVector;  // not for X/Y: angles only
    mp::Table t;
    ASSERT_EQ(mp::build_table(r, kSite, t), "") << spacing;
    mp::Target target;
    ASSERT_EQ(mp::Target::resolve(r, kSite, {}, target), "");
    EXPECT_FALSE(target.has_range());
    EXPECT_EQ(target.name(), "ISS");
    double worst = 0;
    std::size_t compared = 0;
    for (const auto& row : t.rows) {
      EXPECT_EQ(row.range_km, 0.0);
      // The message's times are written to the millisecond: the pass's row within one.
      const auto it = std::find_if(pass.rows.begin(), pass.rows.end(),
                                   [&](const auto& p) { return std::abs(p.tai - row.tai) < 1'000'000; });
      if (it == pass.rows.end() || it->el_rad < 10 * M_PI / 180) continue;
      ++compared;
      const double c = std::sin(row.el_rad) * std::sin(it->el_rad) +
                       std::cos(row.el_rad) * std::cos(it->el_rad) * std::cos(row.az_rad - it->az_rad);
      worst = std::max(worst, std::acos(std::min(1.0, c)));
    }
    const double est = target.interpolation_error_rad();
    std::printf("ISS X/Y at %d min: measured %.4f deg, estimated %.4f deg (beam %.3f): %s\n", spacing,
                worst * 180 / M_PI, est * 180 / M_PI, beam * 180 / M_PI,
                t.warning.empty() ? "no warning" : t.warning.c_str());
    EXPECT_GT(compared, 200u);
    EXPECT_GT(worst, 0.0);
    EXPECT_LT(est, 10 * worst);
    EXPECT_GT(est, 0.1 * worst);
    EXPECT_EQ(t.warning.empty(), est <= 0.1 * beam);
    if (!t.warning.empty()) {
      EXPECT_NE(t.warning.find("iss.xy"), std::string::npos);
      EXPECT_NE(t.warning.find(std::to_string(spacing) + " min spacing, the angle interpolation"),
                std::string::npos)
          << t.warning;
    }
    // Without a beam to judge by, the same message is not warned of.
    r.beamwidth_rad = 0;
    ASSERT_EQ(mp::build_table(r, kSite, t), "");
    EXPECT_TRUE(t.warning.empty()) << t.warning;
  }
  // Five points are enough to fly but not to tell the error: that is said.
  mp::Request r;
  r.kind = mp::TargetKind::kXy;
  r.source = "short.xy";
  r.text = message(1, 5);
  r.beamwidth_rad = beam;
  mp::Table t;
  ASSERT_EQ(mp::build_table(r, kSite, t), "");
  EXPECT_NE(t.warning.find("short.xy: 1 min spacing, only 5 points"), std::string::npos) << t.warning;
  // A malformed message names the file, the line and the field.
  r.text = "spacing_min 1\n";
  for (int k = 0; k < 5; ++k)
    r.text += "2026-12-13T19:0" + std::to_string(k) + ":00Z " + (k == 2 ? "95" : "10") + " 0\n";
  const std::string why = mp::build_table(r, kSite, t);
  EXPECT_NE(why.find("short.xy:4: x_deg"), std::string::npos) << why;
}
