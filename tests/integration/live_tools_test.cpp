// meridianctl topics, hz and info against a running real-time station, with an outside reader whose QoS
// cannot match (a reliable reader on best-effort telemetry: it silently gets nothing, and topics says why).
#include <fastdds/dds/subscriber/DataReader.hpp>

#include "dds/participant.hpp"
#include "harness.hpp"

TEST(LiveTools, TopicsHzAndInfoDescribeARunningStationAndFlagAMismatchedReader) {
  LocalStation station("live-tools");
  const std::string port = std::to_string(meridian::launch::free_tcp_port());
  station.start("meridian-sim", {"--clock", "real", "--port", port});
  station.start("meridian-gateway", {"--port", port});
  station.start("meridian-servo", {"--clock", "real"});
  // The outside tool of the issue: a reliable reader on meridian/servo/status (telemetry is best-effort).
  meridian::dds::Participant outsider(kSrc + "/deploy/profiles/meridian.xml", station.lease.domain(),
                                      "outsider");
  namespace fdds = eprosima::fastdds::dds;
  fdds::TypeSupport type(new meridian::msg::ServoStatusPubSubType());
  type.register_type(outsider.raw());
  auto* t =
      outsider.raw()->create_topic("meridian/servo/status", type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  ASSERT_NE(t, nullptr);
  ASSERT_NE(outsider.raw_subscriber()->create_datareader_with_profile(t, "control"), nullptr);

  json topics;
  ASSERT_TRUE(eventually(30, [&] {
    const CmdResult r = run(station.ctl() + "topics --wait 2 --json");
    if (r.rc != 0) return false;
    topics = json::parse(r.out.substr(r.out.find('{')));
    for (const auto& tp : topics["topics"])
      if (tp["topic"] == "meridian/hw/drive" && !tp["writers"].empty() && !tp["readers"].empty()) return true;
    return false;
  })) << topics.dump(2);
  auto find = [&](const std::string& name) -> const json* {
    for (const auto& tp : topics["topics"])
      if (tp["topic"] == name) return &tp;
    return nullptr;
  };
  const json* encoder = find("meridian/hw/encoder");
  ASSERT_NE(encoder, nullptr);
  EXPECT_EQ((*encoder)["type"], "meridian::msg::Encoder");
  EXPECT_EQ((*encoder)["class"], "control");
  EXPECT_NE((*encoder)["writers"].dump().find("meridian-gateway"), std::string::npos) << encoder->dump();
  EXPECT_NE((*encoder)["readers"].dump().find("meridian-servo"), std::string::npos) << encoder->dump();
  EXPECT_TRUE((*encoder)["mismatches"].empty()) << encoder->dump();
  const json* status = find("meridian/servo/status");
  ASSERT_NE(status, nullptr);
  const std::string problems = (*status)["mismatches"].dump();
  EXPECT_NE(problems.find("outsider"), std::string::npos) << status->dump(2);
  EXPECT_NE(problems.find("reliable"), std::string::npos) << status->dump(2);

  const CmdResult hz = run(station.ctl() + "hz meridian/hw/encoder --window 1 --count 3 --json");
  ASSERT_EQ(hz.rc, 0) << hz.out;
  std::istringstream lines(hz.out);
  std::string line;
  std::vector<json> windows;
  while (std::getline(lines, line))
    if (!line.empty() && line.front() == '{') windows.push_back(json::parse(line));
  ASSERT_EQ(windows.size(), 3u) << hz.out;
  const json& w = windows.back();
  EXPECT_GT(w["rate_hz"].get<double>(), 1.0) << w.dump();
  EXPECT_EQ(w["writers"], 1) << w.dump();
  // The interval agrees with the rate the same window counted.
  EXPECT_NEAR(w["interval_mean_s"].get<double>() * w["rate_hz"].get<double>(), 1.0, 0.3) << w.dump();
  std::printf("[ hz ] meridian/hw/encoder %.2f Hz, interval sd %.2f ms, %d missed\n",
              w["rate_hz"].get<double>(), w["interval_sd_s"].get<double>() * 1e3, w["gaps"].get<int>());

  const CmdResult info = run(station.ctl() + "info meridian/servo/status --wait 2");
  ASSERT_EQ(info.rc, 0) << info.out;
  EXPECT_NE(info.out.find("class telemetry"), std::string::npos) << info.out;
  EXPECT_NE(info.out.find("angle_rad"), std::string::npos) << info.out;
  EXPECT_NE(info.out.find("W meridian-servo"), std::string::npos) << info.out;
  const CmdResult unknown = run(station.ctl() + "info meridian/no/such");
  EXPECT_EQ(unknown.rc, 2) << unknown.out;
  EXPECT_NE(unknown.out.find("no topic 'meridian/no/such'"), std::string::npos) << unknown.out;
}
