// Station files: good ones load, bad ones are refused with file:line:col: field: reason.
#include "config/station.hpp"

#include <gtest/gtest.h>

#include <algorithm>

#include <unistd.h>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>

#include <google/protobuf/text_format.h>

#include "config/text_proto.hpp"

namespace mcfg = meridian::config;

namespace {
std::string write(const std::string& name, const std::string& text) {
  // One folder per process: two test runs at once on one machine do not share files.
  const auto dir =
      std::filesystem::temp_directory_path() / ("meridian_config_test." + std::to_string(::getpid()));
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
  for (const char* s : {"sim40.pbtxt", "sim34_azel.pbtxt", "pair.pbtxt"}) {
    const std::string path = std::string(MERIDIAN_SOURCE_DIR) + "/deploy/stations/" + s;
    const auto st = mcfg::load_station(path);
    EXPECT_FALSE(st.station.name().empty());
    EXPECT_TRUE(std::filesystem::exists(st.profiles_path)) << st.profiles_path;
    for (const auto& a : mcfg::antenna_names(st.station))
      EXPECT_EQ(mcfg::load_station(path, a).station.name(), a);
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
  EXPECT_NE(e.find("lat.pbtxt:2:8: site.latitude_deg: is 99, must be >= -90 and <= 90"), std::string::npos)
      << e;
}

TEST(StationFile, AnAntennaNameThatCannotNameAPartitionIsRefused) {
  for (const std::string bad : {"a b", "sim*", "s?m", "[x]", "a\\\\b"}) {
    std::string body = good_body();
    body.replace(0, body.find('\n'), "name: \"" + bad + "\"");
    const std::string e = refusal("name.pbtxt", body);
    EXPECT_NE(e.find("an antenna's name is letters, digits"), std::string::npos) << bad << ": " << e;
  }
  std::string body = good_body();
  body.replace(0, body.find('\n'), "name: \"dss-43_b.1\"");
  EXPECT_EQ(mcfg::load_station(write("name_ok.pbtxt", body)).station.name(), "dss-43_b.1");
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
  EXPECT_NE(e.find("site.elevation_mask_deg: is 95, must be >= -5 and < 90"), std::string::npos) << e;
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
  // A name the system refuses (one component beyond NAME_MAX) and a folder are refused the same way.
  body = good_body();
  body.replace(body.find(kProfiles), kProfiles.size(),
               "dds { profiles: \"/tmp/" + std::string(300, 'p') + ".xml\" }\n");
  const std::string too_long = refusal("prof-long.pbtxt", body);
  EXPECT_NE(too_long.find("dds.profiles: QoS profile file not found"), std::string::npos) << too_long;
  body = good_body();
  body.replace(body.find(kProfiles), kProfiles.size(), "dds { profiles: \"/tmp\" }\n");
  const std::string folder = refusal("prof-dir.pbtxt", body);
  EXPECT_NE(folder.find("dds.profiles: /tmp is not a file"), std::string::npos) << folder;
}

TEST(StationFile, UnreadableFile) {
  try {
    mcfg::load_station("/nonexistent/station.pbtxt");
    FAIL();
  } catch (const mcfg::ConfigError& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/station.pbtxt:1:1: cannot open the file");
  }
}

namespace {
namespace pb = google::protobuf;

// A station with every message present, so that every numeric field of the schema can be reached.
std::string full_body() {
  std::string b = good_body();  // with two discovery servers, so that their numbers are checked too
  b.insert(b.find("dds { ") + 6, "discovery { server { host: \"a\" } server { host: \"b\" } } ");
  return b + "host { name: \"a\" address: \"10.9.0.1\" }\nhost { name: \"b\" address: \"10.9.0.2\" }\n" +
         "servo { rate_hz: 20 }\nplant { rate_hz: 2000 axis { } mount_errors { } }\nhardware { port: 47100 "
         "}\n"
         "weather { }\npointing { model { } encoder_correction_deg: 0 encoder_correction_deg: 0 }\n"
         "receiver { }\nautotrack { }\naugment { }\n"
         "monitor { limit { code: \"oil.warm\" channel: \"oil_temp\" max: 45 } }\n";
}

struct FieldRef {
  std::string path;  // e.g. "mount.axis[0].max_rate_deg_s"
  std::vector<const pb::FieldDescriptor*> chain;
};

void collect(const pb::Descriptor* d, const std::string& prefix,
             std::vector<const pb::FieldDescriptor*> chain, std::vector<FieldRef>& out) {
  for (int f = 0; f < d->field_count(); ++f) {
    const auto* fd = d->field(f);
    auto c = chain;
    c.push_back(fd);
    if (fd->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE) {
      collect(fd->message_type(), prefix + fd->name() + (fd->is_repeated() ? "[0]." : "."), c, out);
    } else if (mcfg::is_numeric_field(fd)) {
      out.push_back({prefix + fd->name() + (fd->is_repeated() ? "[0]" : ""), c});
    }
  }
}

/// Sets the field the chain names (element 0 of repeated fields) to v, through reflection.
void set_number(pb::Message& root, const std::vector<const pb::FieldDescriptor*>& chain, double v) {
  pb::Message* m = &root;
  for (std::size_t i = 0; i + 1 < chain.size(); ++i) {
    const auto* r = m->GetReflection();
    m = chain[i]->is_repeated() ? r->MutableRepeatedMessage(m, chain[i], 0) : r->MutableMessage(m, chain[i]);
  }
  const auto* fd = chain.back();
  const auto* r = m->GetReflection();
  using F = pb::FieldDescriptor;
  const bool rep = fd->is_repeated();
  switch (fd->cpp_type()) {
    case F::CPPTYPE_DOUBLE:
      rep ? r->SetRepeatedDouble(m, fd, 0, v) : r->SetDouble(m, fd, v);
      break;
    case F::CPPTYPE_FLOAT:
      rep ? r->SetRepeatedFloat(m, fd, 0, static_cast<float>(v)) : r->SetFloat(m, fd, static_cast<float>(v));
      break;
    case F::CPPTYPE_UINT32:
      rep ? r->SetRepeatedUInt32(m, fd, 0, static_cast<std::uint32_t>(v))
          : r->SetUInt32(m, fd, static_cast<std::uint32_t>(v));
      break;
    case F::CPPTYPE_INT32:
      rep ? r->SetRepeatedInt32(m, fd, 0, static_cast<std::int32_t>(v))
          : r->SetInt32(m, fd, static_cast<std::int32_t>(v));
      break;
    case F::CPPTYPE_UINT64:
      rep ? r->SetRepeatedUInt64(m, fd, 0, static_cast<std::uint64_t>(v))
          : r->SetUInt64(m, fd, static_cast<std::uint64_t>(v));
      break;
    case F::CPPTYPE_INT64:
      rep ? r->SetRepeatedInt64(m, fd, 0, static_cast<std::int64_t>(v))
          : r->SetInt64(m, fd, static_cast<std::int64_t>(v));
      break;
    default:
      break;
  }
}

/// Values just outside the field's declared range that its type can hold (and NaN, infinity for floats).
std::vector<double> violations(const pb::FieldDescriptor* fd) {
  const auto& o = fd->options();
  using F = pb::FieldDescriptor;
  const bool floating = fd->cpp_type() == F::CPPTYPE_DOUBLE || fd->cpp_type() == F::CPPTYPE_FLOAT;
  const bool is_unsigned = fd->cpp_type() == F::CPPTYPE_UINT32 || fd->cpp_type() == F::CPPTYPE_UINT64;
  const double type_max = fd->cpp_type() == F::CPPTYPE_UINT32 ? 4294967295.0 : 1.8e19;
  std::vector<double> out;
  auto below = [&](double lo, bool inclusive) {
    const double v =
        floating ? (inclusive ? lo - std::max(1e-3, std::abs(lo) * 0.5) : lo) : (inclusive ? lo - 1 : lo);
    if (!is_unsigned || v >= 0) out.push_back(v);
  };
  auto above = [&](double hi, bool inclusive) {
    const double v =
        floating ? (inclusive ? hi + std::max(1e-3, std::abs(hi) * 0.5) : hi) : (inclusive ? hi + 1 : hi);
    if (floating || v <= type_max) out.push_back(v);
  };
  if (o.HasExtension(mcfg::ge)) below(o.GetExtension(mcfg::ge), true);
  if (o.HasExtension(mcfg::gt)) below(o.GetExtension(mcfg::gt), false);
  if (o.HasExtension(mcfg::le)) above(o.GetExtension(mcfg::le), true);
  if (o.HasExtension(mcfg::lt)) above(o.GetExtension(mcfg::lt), false);
  if (floating) {
    out.push_back(std::nan(""));
    out.push_back(HUGE_VAL);
  }
  return out;
}
}  // namespace

/// An antenna entry that writes every section an antenna may, each repeated message once at least.
std::string full_antenna() {
  const std::string b = good_body();
  const std::string mount = b.substr(b.find("mount {"), b.find(kProfiles) - b.find("mount {"));
  return "antenna {\n  name: \"a1\"\n  site { latitude_deg: 39 longitude_deg: -76.8 height_m: 50 }\n  " +
         mount +
         "  servo { rate_hz: 20 }\n  plant { rate_hz: 2000 axis { } mount_errors { } }\n"
         "  hardware { port: 47101 }\n  weather { }\n"
         "  pointing { model { } encoder_correction_deg: 0 encoder_correction_deg: 0 }\n"
         "  receiver { }\n  autotrack { }\n  augment { }\n"
         "  monitor { limit { code: \"oil.warm\" channel: \"oil_temp\" max: 45 } }\n  web { }\n}\n";
}

TEST(StationFile, EveryNumericFieldHasARangeAndAViolationIsRefusedWhereItStands) {
  // The antennas' fields (antenna[0]....) on a station that has one antenna writing every section.
  const auto base = mcfg::parse_station_text("base.pbtxt", full_body());
  const auto base_antenna = mcfg::parse_station_text("base.pbtxt", full_body() + full_antenna());
  std::vector<FieldRef> fields;
  collect(mcfg::Station::descriptor(), "", {}, fields);
  ASSERT_GT(fields.size(), 100u);
  const std::regex where(R"(^t\.pbtxt:[0-9]+:[0-9]+: )");
  std::size_t refused = 0;
  for (const auto& f : fields) {
    const auto& o = f.chain.back()->options();
    EXPECT_TRUE(o.HasExtension(mcfg::ge) || o.HasExtension(mcfg::gt) || o.HasExtension(mcfg::le) ||
                o.HasExtension(mcfg::lt))
        << f.path << " has no range in idl/config.proto";
    for (const double v : violations(f.chain.back())) {
      mcfg::Station s = f.path.rfind("antenna[", 0) == 0 ? base_antenna : base;
      set_number(s, f.chain, v);
      std::string text;
      ASSERT_TRUE(pb::TextFormat::PrintToString(s, &text));
      std::string e;
      try {
        mcfg::parse_station_text("t.pbtxt", text);
      } catch (const mcfg::ConfigError& err) {
        e = err.what();
      }
      EXPECT_NE(e.find(f.path + ": "), std::string::npos)
          << f.path << " = " << v << " was not refused: " << e;
      EXPECT_TRUE(std::regex_search(e, where)) << e;
      ++refused;
    }
  }
  EXPECT_GT(refused, 2 * fields.size());
}

TEST(StationFile, EmptyOrMalformedProfilesAreRefusedAtTheLineThatNamesThem) {
  for (const auto& [name, xml] : {std::pair{"empty.xml", std::string()},
                                  std::pair{"broken.xml", std::string("<dds><profiles><participant")},
                                  std::pair{"other.xml", std::string("<dds><profiles/></dds>")}}) {
    const std::string xml_path = write(name, xml);
    std::string body = good_body();
    body.replace(body.find(kProfiles), kProfiles.size(), "dds { profiles: \"" + xml_path + "\" }\n");
    const std::string e = refusal("p.pbtxt", body);
    EXPECT_NE(e.find("p.pbtxt:8:7: dds.profiles: "), std::string::npos) << name << ": " << e;
  }
}

TEST(StationFile, MonitorLimitsAreCheckedWhereTheyStand) {
  struct Case {
    const char* text;
    const char* want;
  };
  for (const Case c :
       {Case{"monitor { oil_warning_c: 70 oil_critical_c: 60 }", "monitor.oil_critical_c: must be above"},
        Case{"monitor { limit { channel: \"oil_temp\" max: 45 } }", "monitor.limit[0].code: missing"},
        Case{"monitor { limit { code: \"oil.warm\" max: 45 } }", "monitor.limit[0].channel: missing"},
        Case{"monitor { limit { code: \"oil.warm\" channel: \"oil_temp\" } }",
             "monitor.limit[0].min: a limit needs min, max or ripple_max"},
        Case{"monitor { limit { code: \"oil.warm\" channel: \"oil_temp\" min: 50 max: 40 } }",
             "monitor.limit[0].max: must be above min"},
        Case{"monitor { database: \"\" }", "monitor.database: must name a file"}}) {
    const std::string e = refusal("m.pbtxt", good_body() + c.text + "\n");
    EXPECT_NE(e.find(c.want), std::string::npos) << c.text << ": " << e;
    EXPECT_NE(e.find("m.pbtxt:"), std::string::npos) << e;
  }
}

TEST(StationFile, PlacementsNameDeclaredHostsAndStationProcessesWhereTheyStand) {
  const std::string hosts =
      "hardware { host: \"10.9.0.1\" }\n"
      "host { name: \"antenna\" address: \"10.9.0.1\" }\n"
      "host { name: \"ops\" address: \"10.9.0.2\" }\n";
  const std::string ok = good_body() + hosts +
                         "placement { process: \"meridian-sim\" host: \"antenna\" }\n"
                         "placement { process: \"meridian-servo\" host: \"antenna\" }\n"
                         "placement { process: \"meridian-servo\" host: \"ops\" }\n";  // a standby elsewhere
  EXPECT_EQ(refusal("ok.pbtxt", ok), "");
  // Line 12 is the first placement (good_body is 8 lines, the hosts 3).
  std::string e =
      refusal("h.pbtxt", good_body() + hosts + "placement { process: \"meridian-servo\" host: \"opz\" }\n");
  EXPECT_NE(e.find("h.pbtxt:12:"), std::string::npos) << e;
  EXPECT_NE(e.find("placement[0].host: 'opz' is not a declared host"), std::string::npos) << e;
  e = refusal("p.pbtxt", good_body() + hosts + "placement { process: \"meridian-servx\" host: \"ops\" }\n");
  EXPECT_NE(e.find("placement[0].process: 'meridian-servx' is not a station process (meridian-sim,"),
            std::string::npos)
      << e;
  e = refusal("d.pbtxt", good_body() + hosts +
                             "placement { process: \"meridian-monitor\" host: \"ops\" }\n"
                             "placement { process: \"meridian-monitor\" host: \"ops\" }\n");
  EXPECT_NE(e.find("placement[1].process: meridian-monitor is placed on host 'ops' twice"), std::string::npos)
      << e;
  e = refusal("s.pbtxt", good_body() + hosts + "placement { process: \"meridian-sim\" host: \"ops\" }\n");
  EXPECT_NE(e.find("hardware.host: '10.9.0.1': the sim is placed on host 'ops' (10.9.0.2)"),
            std::string::npos)
      << e;
  e = refusal("a.pbtxt", good_body() + "host { name: \"x\" address: \"ten.nine\" }\n");
  EXPECT_NE(e.find("host[0].address: 'ten.nine' is not an IPv4 address"), std::string::npos) << e;
  e = refusal("t.pbtxt", good_body() + hosts + "host { name: \"ops\" address: \"10.9.0.3\" }\n");
  EXPECT_NE(e.find("host[2].name: host 'ops' is declared twice"), std::string::npos) << e;
}

TEST(StationFile, DiscoveryServersRunOnDeclaredHostsWithABackupAndInterfacesHoldTheHostsAddress) {
  const std::string hosts =
      "hardware { host: \"10.9.0.1\" }\n"
      "host { name: \"antenna\" address: \"10.9.0.1\" interface: \"10.9.0.1\" }\n"
      "host { name: \"ops\" address: \"10.9.0.2\" }\n";
  // good_body's dds entry with the servers in it (the line of dds in good_body: errors name it).
  const auto servers = [](const std::string& more, const std::string& list) {
    std::string b = good_body();
    b.insert(b.find("dds { ") + 6, "discovery { " + list + " } ");
    return b + more;
  };
  const std::string body = good_body();
  const auto dds_line =
      std::to_string(1 + std::count(body.begin(), body.begin() + body.find("dds { "), '\n'));
  EXPECT_EQ(refusal("ok.pbtxt",
                    servers(hosts, "server { host: \"ops\" port: 11811 } server { host: \"antenna\" }")),
            "");
  std::string e = refusal("u.pbtxt", servers(hosts, "server { host: \"ops\" } server { host: \"opz\" }"));
  EXPECT_NE(e.find("u.pbtxt:" + dds_line + ":"), std::string::npos) << e;
  EXPECT_NE(
      e.find(
          "dds.discovery.server[1].host: 'opz' is not a declared host: no host runs this discovery server"),
      std::string::npos)
      << e;
  e = refusal("o.pbtxt", servers(hosts, "server { host: \"ops\" }"));
  EXPECT_NE(e.find("dds.discovery.server: one discovery server is a single point of failure"),
            std::string::npos)
      << e;
  e = refusal("s.pbtxt", servers(hosts, "server { host: \"ops\" } server { host: \"ops\" port: 11812 }"));
  EXPECT_NE(e.find("dds.discovery.server[1].host: the backup runs on the primary's host 'ops'"),
            std::string::npos)
      << e;
  e = refusal("p.pbtxt", servers(hosts, "server { host: \"antenna\" port: 47100 } server { host: \"ops\" }"));
  EXPECT_NE(e.find("dds.discovery.server[0].port: port 47100 of host 'antenna' is the hardware link's"),
            std::string::npos)
      << e;
  e = refusal("r.pbtxt", servers(hosts, "server { host: \"ops\" port: 80 } server { host: \"antenna\" }"));
  EXPECT_NE(e.find("dds.discovery.server[0].port"), std::string::npos) << e;
  // Peers: the other way across machines; never with servers, never without hosts. DDS Security through
  // servers is refused: Debian's Fast DDS 2.9.1 cannot serve secure endpoint discovery.
  EXPECT_EQ(refusal("pk.pbtxt", servers(hosts, "peers: true participants_per_host: 16")), "");
  e = refusal("pp.pbtxt",
              servers(hosts, "peers: true server { host: \"ops\" } server { host: \"antenna\" }"));
  EXPECT_NE(e.find("dds.discovery.peers: peers and discovery servers are two ways to discover"),
            std::string::npos)
      << e;
  e = refusal("ph.pbtxt", servers("", "peers: true"));
  EXPECT_NE(e.find("dds.discovery.peers: peers announce to the station file's hosts"), std::string::npos)
      << e;
  e = refusal("pn.pbtxt", servers(hosts, "peers: true participants_per_host: 2"));
  EXPECT_NE(e.find("participants_per_host"), std::string::npos) << e;
  e = refusal("ss.pbtxt", servers(hosts, "server { host: \"ops\" } server { host: \"antenna\" }") +
                              "security { dir: \"sec\" }\n");
  EXPECT_NE(e.find("dds.discovery.server: DDS Security through discovery servers needs Fast DDS 2.10"),
            std::string::npos)
      << e;
  e = refusal("i.pbtxt",
              good_body() + "host { name: \"a\" address: \"10.9.0.1\" interface: \"10.9.0.5\" }\n");
  EXPECT_NE(e.find("host[0].interface: the allow-list of host 'a' must hold its address 10.9.0.1"),
            std::string::npos)
      << e;
  e = refusal("n.pbtxt", good_body() + "host { name: \"a b\" address: \"10.9.0.1\" }\n");
  EXPECT_NE(e.find("host[0].name: 'a b': a host's name is letters, digits"), std::string::npos) << e;
}

namespace {
/// good_body with two antennas: east writes its own hardware port, servo rate and mount; west its port.
std::string two_antennas(const std::string& more = "") {
  return good_body() +
         "servo { stale_hold_s: 0.3 }\n"
         "antenna {\n"
         "  name: \"east\"\n"
         "  hardware { port: 47101 }\n"
         "  servo { rate_hz: 10 }\n"
         "  mount { axis { name: \"x\" min_deg: -80 max_deg: 80 max_rate_deg_s: 3 max_accel_deg_s2: 6 } "
         "axis { name: \"y\" min_deg: -80 max_deg: 80 max_rate_deg_s: 3 max_accel_deg_s2: 6 } }\n"
         "}\n"
         "antenna {\n"
         "  name: \"west\"\n"
         "  hardware { port: 47102 }\n"
         "}\n" +
         more;
}
}  // namespace

TEST(StationFile, EachAntennaOfAStationSeesItsOwnSectionsOverTheStations) {
  const std::string path = write("two.pbtxt", two_antennas());
  const auto whole = mcfg::load_station(path);
  EXPECT_EQ(mcfg::antenna_names(whole.station), (std::vector<std::string>{"east", "west"}));
  EXPECT_EQ(whole.antenna, "");
  const auto east = mcfg::load_station(path, "east");
  EXPECT_EQ(east.antenna, "east");
  EXPECT_EQ(east.station.name(), "east");
  EXPECT_EQ(east.station.antenna_size(), 0);
  EXPECT_EQ(east.station.hardware().port(), 47101u);
  EXPECT_EQ(east.station.servo().rate_hz(), 10.0);
  EXPECT_EQ(east.station.servo().stale_hold_s(), 0.3) << "a field the antenna leaves out is the station's";
  ASSERT_EQ(east.station.mount().axis_size(), 2) << "a repeated field the antenna writes replaces the list";
  EXPECT_EQ(east.station.mount().axis(1).max_deg(), 80.0);
  EXPECT_EQ(east.station.mount().type(), mcfg::XY);
  EXPECT_EQ(east.station.site().latitude_deg(), 39.0);
  const auto west = mcfg::load_station(path, "west");
  EXPECT_EQ(west.station.mount().axis(1).max_deg(), 85.0);
  EXPECT_EQ(west.station.servo().rate_hz(), mcfg::Servo().rate_hz());
  // A station of one antenna is its own view; any other name is refused, naming the antennas there are.
  EXPECT_EQ(mcfg::antenna_view(mcfg::parse_station_text("g", good_body()), "t").name(), "t");
  try {
    mcfg::load_station(path, "north");
    FAIL();
  } catch (const mcfg::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("no antenna 'north' in this station (its antennas: 'east', 'west')"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(mcfg::load_station(write("one.pbtxt", good_body()), "east"), mcfg::ConfigError);
}

TEST(StationFile, AntennasAndTheirPlacementsAreRefusedWhereTheyStand) {
  const std::string hosts =
      "host { name: \"a\" address: \"127.0.0.1\" }\nhost { name: \"b\" address: \"10.9.0.2\" }\n";
  struct Case {
    std::string text;
    const char* want;
  };
  const std::vector<Case> cases = {
      {good_body() + "antenna { name: \"t\" }\n", "antenna[0].name: 't' is the station's name"},
      {good_body() + "antenna { name: \"a b\" }\n", "antenna[0].name: 'a b': an antenna's name is"},
      {good_body() + "antenna { name: \"e\" hardware { port: 47101 } }\nantenna { name: \"e\" }\n",
       "antenna[1].name: antenna 'e' is declared twice"},
      // Neither writes its hardware: the second is refused at the station's, which it takes.
      {good_body() + "antenna { name: \"e\" }\nantenna { name: \"w\" }\n",
       "hardware.port: 127.0.0.1:47100 is antenna 'e''s hardware link too"},
      {two_antennas("antenna { name: \"n\" hardware { port: 47101 } }\n"),
       "antenna[2].hardware.port: 127.0.0.1:47101 is antenna 'east''s hardware link too"},
      // A view that breaks a rule: refused at the antenna's own field where it wrote it ...
      {two_antennas(
           "antenna { name: \"n\" hardware { port: 47103 } mount { axis { min_deg: 10 max_deg: 5 "
           "max_rate_deg_s: 3 max_accel_deg_s2: 6 } axis { max_rate_deg_s: 3 max_accel_deg_s2: 6 } } }\n"),
       "antenna[2].mount.axis[0].max_deg: software limits need min_deg < max_deg"},
      // ... and at the station's, naming the antenna, where the antenna takes the station's.
      {two_antennas("antenna { name: \"n\" hardware { port: 47103 } servo { stale_brake_s: 0.2 } }\n"),
       "antenna[2].servo.stale_brake_s: needs stale_hold_s < stale_brake_s"},
      {good_body() + "servo { stale_hold_s: 0.3 stale_brake_s: 0.2 }\nantenna { name: \"e\" }\n",
       "servo.stale_brake_s: needs stale_hold_s < stale_brake_s (antenna 'e', which takes it from the "
       "station)"},
      {two_antennas(hosts + "placement { process: \"meridian-servo\" host: \"a\" }\n"),
       "placement[0].antenna: missing: this station has the antennas 'east', 'west'"},
      {two_antennas(hosts + "placement { process: \"meridian-servo\" host: \"a\" antenna: \"north\" }\n"),
       "placement[0].antenna: 'north' is not an antenna of this station ('east', 'west')"},
      {two_antennas(hosts + "placement { process: \"meridian-recorder\" host: \"a\" antenna: \"east\" }\n"),
       "placement[0].antenna: meridian-recorder serves the whole station"},
      {good_body() + hosts + "placement { process: \"meridian-servo\" host: \"a\" antenna: \"east\" }\n",
       "placement[0].antenna: 'east': this station declares no antennas"},
      {two_antennas(hosts + "placement { process: \"meridian-servo\" host: \"a\" antenna: \"east\" }\n"
                            "placement { process: \"meridian-servo\" host: \"a\" antenna: \"east\" }\n"),
       "placement[1].process: meridian-servo of antenna 'east' is placed on host 'a' twice"},
      {two_antennas(hosts + "placement { process: \"meridian-sim\" host: \"b\" antenna: \"west\" }\n"),
       // west writes a hardware section, without its host: refused there, where the host belongs
       "antenna[1].hardware.host: '127.0.0.1': the sim is placed on host 'b' (10.9.0.2)"},
      {two_antennas(hosts + "placement { process: \"meridian-sim\" host: \"a\" antenna: \"west\" }\n"
                            "placement { process: \"meridian-web\" host: \"a\" antenna: \"east\" }\n"
                            "antenna { name: \"n\" hardware { port: 8765 } }\n"
                            "placement { process: \"meridian-sim\" host: \"a\" antenna: \"n\" }\n"),
       "web.port: port 8765 of host 'a' is where the sim of antenna 'n' listens for its gateway"},
      {good_body() + hosts +
           "hardware { port: 8765 }\nplacement { process: \"meridian-sim\" host: \"a\" }\n"
           "placement { process: \"meridian-web\" host: \"a\" }\n",
       "web.port: port 8765 of host 'a' is where the sim listens for its gateway (hardware.port)"},
      {two_antennas(hosts + "placement { process: \"meridian-web\" host: \"a\" antenna: \"east\" }\n"
                            "placement { process: \"meridian-web\" host: \"a\" antenna: \"west\" }\n"),
       "web.port: port 8765 is the console of antenna 'east' too, on host 'a'"},
      {two_antennas(hosts + "placement { process: \"meridian-monitor\" host: \"a\" antenna: \"east\" }\n"
                            "placement { process: \"meridian-monitor\" host: \"a\" antenna: \"west\" }\n"),
       "is the database of antenna 'east''s monitor too, on host 'a'"},
  };
  for (const auto& c : cases) {
    const std::string e = refusal("a.pbtxt", c.text);
    EXPECT_NE(e.find(c.want), std::string::npos) << c.text << "\n=> " << e;
    EXPECT_NE(e.find("/a.pbtxt:"), std::string::npos) << e;
  }
  // Two antennas side by side on one host, each with its own console port and database, and the
  // recorder of both: accepted.
  EXPECT_EQ(refusal("a.pbtxt",
                    two_antennas(hosts +
                                 "antenna { name: \"n\" hardware { port: 47103 } web { port: 8766 } "
                                 "monitor { database: \"n.db\" } }\n"
                                 "placement { process: \"meridian-web\" host: \"a\" antenna: \"east\" }\n"
                                 "placement { process: \"meridian-web\" host: \"a\" antenna: \"n\" }\n"
                                 "placement { process: \"meridian-monitor\" host: \"a\" antenna: \"east\" }\n"
                                 "placement { process: \"meridian-monitor\" host: \"a\" antenna: \"n\" }\n"
                                 "placement { process: \"meridian-recorder\" host: \"a\" }\n")),
            "");
}
