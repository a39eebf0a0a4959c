// TLE and OMM parsing: fields, checksums, and refusals that name file, line, column and field.
#include "astro/elements.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

namespace ma = meridian::astro;

namespace {
// The ISS element set that the format's documentation walks through (valid checksums 7 and 7).
const std::string kL1 = "1 25544U 98067A   08264.51782528 -.00002182  00000-0 -11606-4 0  2927";
const std::string kL2 = "2 25544  51.6416 247.4627 0006703 130.5360 325.0288 15.72125391563537";

std::string refusal(const std::string& text, const ma::TleOptions& o = {}) {
  try {
    ma::parse_tle("t.tle", text, o);
  } catch (const ma::ElementsError& e) {
    return e.what();
  }
  return "";
}
std::string with(std::string line, std::size_t col, const std::string& s) {
  return line.replace(col - 1, s.size(), s);
}
}  // namespace

TEST(Tle, FieldsOfTheDocumentedExample) {
  const auto v = ma::parse_tle("iss.tle", "ISS (ZARYA)\n" + kL1 + "\n" + kL2 + "\n");
  ASSERT_EQ(v.size(), 1u);
  const auto& e = v[0];
  EXPECT_EQ(e.name, "ISS (ZARYA)");
  EXPECT_EQ(e.norad, 25544);
  EXPECT_EQ(e.classification, 'U');
  EXPECT_EQ(e.intl_designator, "98067A");
  EXPECT_EQ(e.epoch_year, 2008);
  EXPECT_DOUBLE_EQ(e.epoch_day, 264.51782528);
  EXPECT_NEAR(e.epoch_jd_utc, 2454730.01782528, 1e-8);  // Jan 0.0 2008 = JD 2454465.5
  EXPECT_DOUBLE_EQ(e.ndot_rev_day2, -0.00002182);
  EXPECT_DOUBLE_EQ(e.nddot_rev_day3, 0.0);
  EXPECT_NEAR(e.bstar, -0.11606e-4, 1e-15);
  EXPECT_EQ(e.element_number, 292);
  EXPECT_DOUBLE_EQ(e.inclination_deg, 51.6416);
  EXPECT_DOUBLE_EQ(e.raan_deg, 247.4627);
  EXPECT_DOUBLE_EQ(e.eccentricity, 0.0006703);
  EXPECT_DOUBLE_EQ(e.arg_perigee_deg, 130.5360);
  EXPECT_DOUBLE_EQ(e.mean_anomaly_deg, 325.0288);
  EXPECT_DOUBLE_EQ(e.mean_motion_rev_day, 15.72125391);
  EXPECT_EQ(e.rev_number, 56353);
  EXPECT_EQ(ma::tle_checksum(kL1), 7);
  EXPECT_EQ(ma::tle_checksum(kL2), 7);
}

TEST(Tle, TwoLineFormAndAlpha5) {
  EXPECT_EQ(ma::parse_tle("t", kL1 + "\n" + kL2)[0].name, "");
  // Alpha-5: A0001 = 100001 (A = 10).
  std::string l1 = with(kL1, 3, "A0001"), l2 = with(kL2, 3, "A0001");
  l1[68] = static_cast<char>('0' + ma::tle_checksum(l1));
  l2[68] = static_cast<char>('0' + ma::tle_checksum(l2));
  EXPECT_EQ(ma::parse_tle("t", l1 + "\n" + l2)[0].norad, 100001);
  // A letter without its four digits is refused naming the field (tle_fuzz found a lone "M" escaping the
  // parser as std::invalid_argument).
  for (const char* bad : {"    M", "  M12", "M12X4"}) {
    std::string b1 = with(kL1, 3, bad), b2 = with(kL2, 3, bad);
    b1[68] = static_cast<char>('0' + ma::tle_checksum(b1));
    b2[68] = static_cast<char>('0' + ma::tle_checksum(b2));
    EXPECT_NE(refusal(b1 + "\n" + b2).find("t.tle:1:3: satnum: Alpha-5 is a letter and four digits"),
              std::string::npos)
        << bad << ": " << refusal(b1 + "\n" + b2);
  }
}

TEST(Tle, TheVerificationSetParses) {
  // Vallado et al.'s SGP4-VER.TLE (Debian python3-sgp4): 33 element sets, some with deliberately wrong
  // checksums and the start/stop/step columns after column 69 of line 2.
  const std::string path = "/usr/lib/python3/dist-packages/sgp4/SGP4-VER.TLE";
  std::ifstream in(path);
  if (!in) GTEST_SKIP() << path << " not installed";
  const auto v = ma::load_tle(path, ma::TleOptions{false, true});
  EXPECT_EQ(v.size(), 33u);
  EXPECT_EQ(v[0].norad, 5);
  EXPECT_EQ(v[0].trailing, "0.00      4320.0        360.00");
  std::stringstream all;
  all << std::ifstream(path).rdbuf();
  EXPECT_NE(refusal(all.str(), ma::TleOptions{true, true}).find(": checksum: is "), std::string::npos);
}

TEST(Tle, MalformedInputNamesTheField) {
  EXPECT_NE(refusal(with(kL1, 69, "8") + "\n" + kL2).find("t.tle:1:69: checksum: is 8, the line sums to 7"),
            std::string::npos);
  EXPECT_NE(refusal(kL1.substr(0, 60) + "\n" + kL2).find("t.tle:1:61: line: truncated"), std::string::npos);
  EXPECT_NE(refusal(kL1 + "\n" + kL2 + " extra").find("t.tle:2:70: line: longer than 69 columns"),
            std::string::npos);
  EXPECT_NE(refusal(kL1 + "\n").find("has no line 2"), std::string::npos);
  EXPECT_NE(refusal(kL2 + "\n").find("t.tle:1:1: line_number: line 2 without a line 1"), std::string::npos);
  // Fields out of range or not numbers; the checksum is fixed up so the field check is what refuses.
  auto fixed = [](std::string l) {
    l[68] = static_cast<char>('0' + ma::tle_checksum(l));
    return l;
  };
  EXPECT_NE(
      refusal(kL1 + "\n" + fixed(with(kL2, 9, "181.0000"))).find("t.tle:2:9: inclination: outside [0, 180]"),
      std::string::npos);
  EXPECT_NE(
      refusal(kL1 + "\n" + fixed(with(kL2, 9, "  nan   "))).find("t.tle:2:9: inclination: not a number"),
      std::string::npos);
  EXPECT_NE(refusal(kL1 + "\n" + fixed(with(kL2, 53, "00.00000000"))).find("t.tle:2:53: mean_motion"),
            std::string::npos);
  EXPECT_NE(refusal(fixed(with(kL1, 54, "-11606x4")) + "\n" + kL2).find("t.tle:1:54: bstar"),
            std::string::npos);
  EXPECT_NE(refusal(fixed(with(kL1, 21, "367.00000000")) + "\n" + kL2).find("t.tle:1:21: epoch_day"),
            std::string::npos);
  EXPECT_NE(refusal(kL1 + "\n" + fixed(with(kL2, 3, "25545"))).find("t.tle:2:3: satnum: differs"),
            std::string::npos);
  EXPECT_NE(refusal(fixed(with(kL1, 9, "X")) + "\n" + kL2).find("t.tle:1:9: line: column 9 must be blank"),
            std::string::npos);
  EXPECT_NE(refusal("").find("no element set"), std::string::npos);
}

TEST(Omm, CsvAndXmlGiveTheSameElements) {
  const std::string csv =
      "OBJECT_NAME,OBJECT_ID,EPOCH,MEAN_MOTION,ECCENTRICITY,INCLINATION,RA_OF_ASC_NODE,ARG_OF_PERICENTER,"
      "MEAN_ANOMALY,"
      "EPHEMERIS_TYPE,CLASSIFICATION_TYPE,NORAD_CAT_ID,ELEMENT_SET_NO,REV_AT_EPOCH,BSTAR,MEAN_MOTION_DOT,"
      "MEAN_MOTION_DDOT\n"
      "ISS "
      "(ZARYA),1998-067A,2008-09-20T12:25:40.104192,15.72125391,.0006703,51.6416,247.4627,130.5360,325.0288,"
      "0,U,25544,292,56353,"
      "-.11606E-4,-.00002182,0\n";
  const std::string xml =
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<ndm><omm id=\"CCSDS_OMM_VERS\" "
      "version=\"2.0\"><header><CREATION_DATE/></header>\n"
      "<body><segment><metadata><OBJECT_NAME>ISS "
      "(ZARYA)</OBJECT_NAME><OBJECT_ID>1998-067A</OBJECT_ID></metadata><data>\n"
      "<meanElements><EPOCH>2008-09-20T12:25:40.104192</EPOCH><MEAN_MOTION>15.72125391</"
      "MEAN_MOTION><ECCENTRICITY>.0006703</ECCENTRICITY>\n"
      "<INCLINATION>51.6416</INCLINATION><RA_OF_ASC_NODE>247.4627</"
      "RA_OF_ASC_NODE><ARG_OF_PERICENTER>130.5360</ARG_OF_PERICENTER>\n"
      "<MEAN_ANOMALY>325.0288</MEAN_ANOMALY></meanElements><tleParameters><EPHEMERIS_TYPE>0</"
      "EPHEMERIS_TYPE>\n"
      "<CLASSIFICATION_TYPE>U</CLASSIFICATION_TYPE><NORAD_CAT_ID>25544</NORAD_CAT_ID><ELEMENT_SET_NO>292</"
      "ELEMENT_SET_NO>\n"
      "<REV_AT_EPOCH>56353</REV_AT_EPOCH><BSTAR>-.11606E-4</BSTAR><MEAN_MOTION_DOT>-.00002182</"
      "MEAN_MOTION_DOT>\n"
      "<MEAN_MOTION_DDOT>0</MEAN_MOTION_DDOT></tleParameters></data></segment></body></omm></ndm>\n";
  const auto tle = ma::parse_tle("t", kL1 + "\n" + kL2)[0];
  for (const auto& e : {ma::parse_omm("iss.csv", csv)[0], ma::parse_omm("iss.xml", xml)[0]}) {
    EXPECT_EQ(e.name, "ISS (ZARYA)");
    EXPECT_EQ(e.norad, 25544);
    EXPECT_NEAR(e.epoch_jd_utc, tle.epoch_jd_utc, 1e-8);  // 264.51782528 d = Sep 20 12:25:40.104192
    EXPECT_DOUBLE_EQ(e.mean_motion_rev_day, tle.mean_motion_rev_day);
    EXPECT_DOUBLE_EQ(e.eccentricity, tle.eccentricity);
    EXPECT_DOUBLE_EQ(e.bstar, tle.bstar);
    EXPECT_DOUBLE_EQ(e.ndot_rev_day2, tle.ndot_rev_day2);
    EXPECT_EQ(e.rev_number, tle.rev_number);
  }
  auto refused = [](const std::string& name, const std::string& text) {
    try {
      ma::parse_omm(name, text);
    } catch (const ma::ElementsError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  std::string bad = csv;
  bad.replace(bad.find("51.6416"), 7, "nan");
  EXPECT_NE(refused("b.csv", bad).find("b.csv:2:1: INCLINATION: not a number"), std::string::npos);
  std::string ecc = csv;
  ecc.replace(ecc.find(".0006703"), 8, "1.500000");
  EXPECT_NE(refused("e.csv", ecc).find("e.csv:2:1: ECCENTRICITY: outside [0, 1)"), std::string::npos);
  EXPECT_NE(refused("b.csv", csv.substr(0, csv.find('\n') + 1) + "ISS,1998-067A\n")
                .find("b.csv:2:1: row: has 2 fields"),
            std::string::npos);
  // Whole-number fields are checked before conversion: a catalogue number of 2e125 (a fuzzer's) has no
  // `long`, and a fraction is not a number of a set or a revolution.
  std::string huge = csv;
  huge.replace(huge.find(",25544,"), 7, ",2.1e125,");
  EXPECT_NE(
      refused("h.csv", huge).find("h.csv:2:1: NORAD_CAT_ID: must be a whole number from 1 to 999999999"),
      std::string::npos)
      << refused("h.csv", huge);
  std::string part = csv;
  part.replace(part.find(",56353,"), 7, ",56353.5,");
  EXPECT_NE(refused("r.csv", part).find("r.csv:2:1: REV_AT_EPOCH: must be a whole number"),
            std::string::npos);
  std::string eph = csv;
  eph.replace(eph.find(",0,U,"), 5, ",-1e300,U,");
  EXPECT_NE(refused("t.csv", eph).find("t.csv:2:1: EPHEMERIS_TYPE: must be a whole number from 0 to 9"),
            std::string::npos);
  std::string noepoch = xml;
  noepoch.erase(noepoch.find("<EPOCH>"), std::string("<EPOCH>2008-09-20T12:25:40.104192</EPOCH>").size());
  EXPECT_NE(refused("b.xml", noepoch).find("b.xml:3:1: EPOCH: missing"), std::string::npos);
}
