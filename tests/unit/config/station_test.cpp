// Station files: good ones load, bad ones are refused with file:line:col: field: reason.
#include "config/station.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "config/text_proto.hpp"

namespace mcfg = meridian::config;

namespace {
std::string write(const std::string& name, const std::string& text) {
  const auto dir = std::filesystem::temp_directory_path() / "meridian_config_test";
  std::filesystem::create_directories(dir);
  const auto path = dir / name;
  std::ofstream(path) << text;
  return path.string();
}

const std::string kProfiles =
    std::string("dds { profiles: \"") + MERIDIAN_SOURCE_DIR + "/deploy/profiles/meridian.xml\" }\n";

std::string good_body() {
  return "name: \"t\"\n"
         "site { latitude_deg: 39 longitude_deg: -76.8 height_m: 50 }\n"
         "mount {\n"
         "  type: XY\n"
         "  axis { name: \"x\" min_deg: -85 max_deg: 85 max_rate_deg_s: 5 max_accel_deg_s2: 10 stow_deg: 0 "
         "}\n"
         "  axis { name: \"y\" min_deg: -85 max_deg: 85 max_rate_deg_s: 5 max_accel_deg_s2: 10 stow_deg: 0 "
         "}\n"
         "}\n" +
         kProfiles;
}

std::string refusal(const std::string& name, const std::string& text) {
  try {
    mcfg::load_station(write(name, text));
  } catch (const mcfg::ConfigError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(StationFile, ShippedStationsLoad) {
  for (const char* s : {"sim40.pbtxt", "sim34_azel.pbtxt"}) {
    const auto st = mcfg::load_station(std::string(MERIDIAN_SOURCE_DIR) + "/deploy/stations/" + s);
    EXPECT_FALSE(st.station.name().empty());
    EXPECT_TRUE(std::filesystem::exists(st.profiles_path)) << st.profiles_path;
  }
}

TEST(StationFile, GoodFileLoadsWithDefaults) {
  const auto st = mcfg::load_station(write("good.pbtxt", good_body()));
  EXPECT_EQ(st.station.servo().rate_hz(), 20.0);
  EXPECT_EQ(st.station.servo().c_gain(), 12.1);
  const auto lim = mcfg::axis_limits_rad(st.station, 1);
  EXPECT_NEAR(lim.max_rad, 85 * M_PI / 180, 1e-12);
}

TEST(StationFile, SyntaxErrorNamesLineAndColumn) {
  const std::string e = refusal("syntax.pbtxt", "name: \"t\"\nsite { latitude_deg: 39 longitude_deg -76 }\n");
  EXPECT_NE(e.find("syntax.pbtxt:2:"), std::string::npos) << e;
}

TEST(StationFile, UnknownFieldIsRefusedWhereItStands) {
  const std::string e = refusal("unknown.pbtxt", "name: \"t\"\n\n  servo { rate_hx: 20 }\n");
  EXPECT_NE(e.find("unknown.pbtxt:3:"), std::string::npos) << e;  // protobuf points just past the name
  EXPECT_NE(e.find("rate_hx"), std::string::npos) << e;
}

TEST(StationFile, OutOfRangeValueNamesTheFieldAndItsPlace) {
  std::string body = good_body();
  body.replace(body.find("latitude_deg: 39"), 16, "latitude_deg: 99");
  const std::string e = refusal("lat.pbtxt", body);
  EXPECT_NE(e.find("lat.pbtxt:2:8: site.latitude_deg: must be within [-90, 90]"), std::string::npos) << e;
}

TEST(StationFile, InvertedLimitsOnTheSecondAxis) {
  std::string body = good_body();
  const auto at = body.find("axis { name: \"y\" min_deg: -85 max_deg: 85");
  body.replace(body.find("max_deg: 85", at), 11, "max_deg: -90");
  const std::string e = refusal("limits.pbtxt", body);
  EXPECT_NE(e.find("limits.pbtxt:6:"), std::string::npos) << e;
  EXPECT_NE(e.find("mount.axis[1].max_deg"), std::string::npos) << e;
}

TEST(StationFile, ElevationMaskRange) {
  std::string body = good_body();
  body.replace(body.find("height_m: 50 }"), 14, "height_m: 50 elevation_mask_deg: 95 }");
  const std::string e = refusal("mask.pbtxt", body);
  EXPECT_NE(e.find("site.elevation_mask_deg: must be within [-5, 90)"), std::string::npos) << e;
}

TEST(StationFile, NanIsRefused) {
  std::string body = good_body() + "servo { rate_hz: nan }\n";
  const std::string e = refusal("nan.pbtxt", body);
  EXPECT_NE(e.find("servo.rate_hz"), std::string::npos) << e;
}

TEST(StationFile, CornerAboveNyquistIsRefused) {
  // A lag of 5 ms at 20 Hz puts the corner (200 rad/s) beyond Nyquist (62.8 rad/s).
  const std::string e = refusal("nyq.pbtxt", good_body() + "servo { a_lag_s: 0.005 }\n");
  EXPECT_NE(e.find("servo.a_lag_s: corner frequency"), std::string::npos) << e;
}

TEST(StationFile, MissingMountType) {
  std::string body = good_body();
  body.replace(body.find("  type: XY\n"), 11, "");
  const std::string e = refusal("mount.pbtxt", body);
  EXPECT_NE(e.find("mount.type: missing"), std::string::npos) << e;
}

TEST(StationFile, MissingProfilesFile) {
  std::string body = good_body();
  body.replace(body.find(kProfiles), kProfiles.size(), "dds { profiles: \"/nonexistent/p.xml\" }\n");
  const std::string e = refusal("prof.pbtxt", body);
  EXPECT_NE(e.find("dds.profiles: QoS profile file not found"), std::string::npos) << e;
}

TEST(StationFile, UnreadableFile) {
  try {
    mcfg::load_station("/nonexistent/station.pbtxt");
    FAIL();
  } catch (const mcfg::ConfigError& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/station.pbtxt:1:1: cannot open the file");
  }
}
