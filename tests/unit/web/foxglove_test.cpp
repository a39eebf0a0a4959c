// The console's Foxglove WebSocket protocol, apart from sockets and DDS (tools/web/foxglove.hpp).
#include "foxglove.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <vector>

namespace {

namespace mw = meridian::web;
namespace md = meridian::dds;
using nlohmann::json;

struct Sent {
  mw::ConnectionId id;
  bool binary;
  std::string payload;
};

struct Fixture {
  std::vector<Sent> sent;
  std::vector<json> published;
  std::string publish_error;
  mw::HubOptions options;
  std::unique_ptr<mw::Hub> hub;
  explicit Fixture(double per_s = 10) {
    options.session = "s1";
    options.publish_per_s = per_s;
    hub = std::make_unique<mw::Hub>(
        mw::catalogue_channels(md::proc::Web), options,
        [this](mw::ConnectionId id, bool binary, std::string p) {
          sent.push_back({id, binary, std::move(p)});
        },
        [this](const md::TopicInfo& t, const json& m, const std::string&) {
          published.push_back({{"topic", t.name}, {"message", m}});
          return mw::PublishResult{publish_error, 7};
        });
  }
  std::vector<json> texts(mw::ConnectionId id) const {
    std::vector<json> out;
    for (const auto& s : sent)
      if (s.id == id && !s.binary) out.push_back(json::parse(s.payload));
    return out;
  }
  std::vector<std::string> binaries(mw::ConnectionId id) const {
    std::vector<std::string> out;
    for (const auto& s : sent)
      if (s.id == id && s.binary) out.push_back(s.payload);
    return out;
  }
  std::uint32_t channel_of(const std::string& topic) const {
    for (const auto& c : mw::catalogue_channels(md::proc::Web))
      if (topic == c.topic->name) return c.id;
    return 0;
  }
  json last_status(mw::ConnectionId id) const {
    json s;
    for (const auto& t : texts(id))
      if (t["op"] == "status") s = t;
    return s;
  }
};

std::string client_data(std::uint32_t channel, const std::string& payload) {
  std::string f(1, '\x01');
  for (int i = 0; i < 4; ++i) f.push_back(static_cast<char>((channel >> (8 * i)) & 0xff));
  return f + payload;
}

TEST(Foxglove, TheSchemaOfAnIdlStructHasEveryFieldWithArraysEnumsAndNestedStructs) {
  const auto* s = meridian::idl::find_struct("meridian::msg::ServoStatus");
  ASSERT_TRUE(s);
  const json j = mw::json_schema(*s);
  EXPECT_EQ(j["type"], "object");
  EXPECT_EQ(j["properties"].size(), s->field_count);
  EXPECT_EQ(j["properties"]["mode"]["type"], "string");
  EXPECT_NE(j["properties"]["mode"]["enum"].dump().find("MODE_PROGRAM"), std::string::npos);
  const json& axis = j["properties"]["axis"];
  EXPECT_EQ(axis["type"], "array");
  EXPECT_EQ(axis["minItems"], 2);
  EXPECT_EQ(axis["maxItems"], 2);
  EXPECT_EQ(axis["items"]["properties"]["angle_rad"]["type"], "number");
  EXPECT_EQ(j["properties"]["seq"]["minimum"], 0);
  const auto* table = meridian::idl::find_struct("meridian::msg::PredictTable");
  ASSERT_TRUE(table);
  EXPECT_EQ(mw::json_schema(*table)["properties"]["rows"]["maxItems"], 20001);
}

TEST(Foxglove, MessageDataIsTheOpcodeTheSubscriptionTheTimeAndThePayloadLittleEndian) {
  const std::string f = mw::message_data(0x01020304u, 0x1122334455667788ull, "{}");
  ASSERT_EQ(f.size(), 15u);
  const unsigned char want[] = {0x01, 0x04, 0x03, 0x02, 0x01, 0x88, 0x77, 0x66, 0x55, 0x44, 0x33, 0x22, 0x11};
  EXPECT_EQ(std::memcmp(f.data(), want, sizeof want), 0);
  EXPECT_EQ(f.substr(13), "{}");
}

TEST(Foxglove, AClientFrameIsParsedOrRefusedWithItsReason) {
  EXPECT_FALSE(mw::parse_client_data("").ok);
  EXPECT_NE(mw::parse_client_data("\x02xxxx").why.find("opcode 2"), std::string::npos);
  EXPECT_NE(mw::parse_client_data(std::string("\x01\x01\x00", 3)).why.find("no channel id"),
            std::string::npos);
  const auto d = mw::parse_client_data(client_data(258, "{\"a\":1}"));
  ASSERT_TRUE(d.ok);
  EXPECT_EQ(d.channel, 258u);
  EXPECT_EQ(d.payload, "{\"a\":1}");
}

TEST(Foxglove, ANewConnectionGetsServerInfoAndEveryTopicAsAJsonChannel) {
  Fixture f;
  f.hub->open(1, "peer");
  const auto t = f.texts(1);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[0]["op"], "serverInfo");
  EXPECT_EQ(t[0]["sessionId"], "s1");
  EXPECT_EQ(t[0]["capabilities"], json::array({"clientPublish"}));
  EXPECT_EQ(t[0]["supportedEncodings"], json::array({"json"}));
  EXPECT_EQ(t[1]["op"], "advertise");
  ASSERT_EQ(t[1]["channels"].size(), md::topics().size());
  for (const auto& c : t[1]["channels"]) {
    EXPECT_EQ(c["encoding"], "json");
    EXPECT_EQ(c["schemaEncoding"], "jsonschema");
    EXPECT_EQ(json::parse(c["schema"].get<std::string>())["type"], "object") << c["topic"];
  }
}

TEST(Foxglove, SamplesGoToSubscribersOnlyAndANewSubscriberGetsTheLatestAtOnce) {
  Fixture f;
  f.hub->open(1, "a");
  f.hub->open(2, "b");
  const auto status = f.channel_of("meridian/servo/status");
  f.hub->sample(md::TopicId::kServoStatus, 100, "{\"tick\":1}", "");
  f.hub->message(1, false,
                 json{{"op", "subscribe"}, {"subscriptions", {{{"id", 5}, {"channelId", status}}}}}.dump());
  auto b1 = f.binaries(1);
  ASSERT_EQ(b1.size(), 1u);  // the kept sample
  EXPECT_EQ(b1[0], mw::message_data(5, 100, "{\"tick\":1}"));
  f.hub->sample(md::TopicId::kServoStatus, 200, "{\"tick\":2}", "");
  f.hub->sample(md::TopicId::kEncoder, 200, "{}", "");
  b1 = f.binaries(1);
  ASSERT_EQ(b1.size(), 2u);
  EXPECT_EQ(b1[1], mw::message_data(5, 200, "{\"tick\":2}"));
  EXPECT_TRUE(f.binaries(2).empty());
  EXPECT_EQ(f.hub->subscribers(md::TopicId::kServoStatus), 1u);
  f.hub->message(1, false, json{{"op", "unsubscribe"}, {"subscriptionIds", {5}}}.dump());
  f.hub->sample(md::TopicId::kServoStatus, 300, "{\"tick\":3}", "");
  EXPECT_EQ(f.binaries(1).size(), 2u);
  EXPECT_EQ(f.hub->subscribers(md::TopicId::kServoStatus), 0u);
}

TEST(Foxglove, StateTopicsKeepTheLatestOfEachInstanceForLateSubscribers) {
  Fixture f;
  f.hub->sample(md::TopicId::kAlarmState, 1, "{\"code\":\"a\",\"v\":1}", "a");
  f.hub->sample(md::TopicId::kAlarmState, 2, "{\"code\":\"b\",\"v\":1}", "b");
  f.hub->sample(md::TopicId::kAlarmState, 3, "{\"code\":\"a\",\"v\":2}", "a");
  f.hub->open(1, "late");
  f.hub->message(1, false,
                 json{{"op", "subscribe"},
                      {"subscriptions", {{{"id", 0}, {"channelId", f.channel_of("meridian/monitor/alarm")}}}}}
                     .dump());
  const auto b = f.binaries(1);
  ASSERT_EQ(b.size(), 2u);
  EXPECT_NE(b[0].find("\"v\":2"), std::string::npos);  // a's latest
  EXPECT_NE(b[1].find("\"code\":\"b\""), std::string::npos);
}

TEST(Foxglove, BadClientMessagesAreRefusedWithAStatusNamingWhatAndNothingIsPublished) {
  Fixture f;
  f.hub->open(1, "x");
  f.hub->message(1, false, "{not json");
  EXPECT_EQ(f.last_status(1)["level"], 2);
  EXPECT_NE(f.last_status(1)["message"].get<std::string>().find("not a JSON message"), std::string::npos);
  f.hub->message(1, false, "[1,2]");
  EXPECT_NE(f.last_status(1)["message"].get<std::string>().find("'op'"), std::string::npos);
  f.hub->message(1, false,
                 json{{"op", "subscribe"}, {"subscriptions", {{{"id", -1}, {"channelId", 1}}}}}.dump());
  EXPECT_NE(f.last_status(1)["message"].get<std::string>().find("subscription id"), std::string::npos);
  f.hub->message(1, false,
                 json{{"op", "subscribe"}, {"subscriptions", {{{"id", 1}, {"channelId", 9999}}}}}.dump());
  EXPECT_NE(f.last_status(1)["message"].get<std::string>().find("no channel 9999"), std::string::npos);
  // Publishing on a topic the console does not write (the hardware's drive) is refused at advertise.
  f.hub->message(1, false,
                 json{{"op", "advertise"},
                      {"channels", {{{"id", 1}, {"topic", "meridian/hw/drive"}, {"encoding", "json"}}}}}
                     .dump());
  EXPECT_NE(f.last_status(1)["message"].get<std::string>().find("'meridian/hw/drive' is not a command topic"),
            std::string::npos);
  f.hub->message(1, true, client_data(1, "{}"));
  EXPECT_NE(f.last_status(1)["message"].get<std::string>().find("was not advertised"), std::string::npos);
  f.hub->message(1, false,
                 json{{"op", "advertise"},
                      {"channels", {{{"id", 2}, {"topic", "meridian/servo/mode"}, {"encoding", "cdr"}}}}}
                     .dump());
  EXPECT_NE(f.last_status(1)["message"].get<std::string>().find("only json"), std::string::npos);
  f.hub->message(1, true, "\x07");
  EXPECT_NE(f.last_status(1)["message"].get<std::string>().find("opcode 7"), std::string::npos);
  EXPECT_TRUE(f.published.empty());
  EXPECT_GE(f.hub->refused(), 2u);
}

TEST(Foxglove, AnAdvertisedCommandIsPublishedAndTheSenderToldItsSequence) {
  Fixture f;
  f.hub->open(1, "op");
  f.hub->message(1, false,
                 json{{"op", "advertise"},
                      {"channels", {{{"id", 3}, {"topic", "meridian/servo/mode"}, {"encoding", "json"}}}}}
                     .dump());
  f.hub->message(1, true, client_data(3, "{\"mode\":\"MODE_STOW\"}"));
  ASSERT_EQ(f.published.size(), 1u);
  EXPECT_EQ(f.published[0]["topic"], "meridian/servo/mode");
  EXPECT_EQ(f.published[0]["message"]["mode"], "MODE_STOW");
  EXPECT_EQ(f.last_status(1)["message"], "sent meridian/servo/mode seq 7");
  EXPECT_EQ(f.last_status(1)["level"], 0);
  // Not JSON, and what the writer refuses: a status, nothing more published.
  f.hub->message(1, true, client_data(3, "{mode"));
  EXPECT_NE(f.last_status(1)["message"].get<std::string>().find("not JSON"), std::string::npos);
  f.publish_error = "mode: unknown enumerator";
  f.hub->message(1, true, client_data(3, "{\"mode\":\"MODE_X\"}"));
  EXPECT_EQ(f.last_status(1)["message"], "meridian/servo/mode: mode: unknown enumerator");
  EXPECT_EQ(f.hub->published(), 1u);
}

TEST(Foxglove, AFloodOfCommandsFromOneConnectionIsCutToItsBudget) {
  Fixture f(3);
  f.hub->open(1, "flood");
  f.hub->message(
      1, false,
      json{{"op", "advertise"},
           {"channels", {{{"id", 1}, {"topic", "meridian/monitor/request"}, {"encoding", "json"}}}}}
          .dump());
  for (int i = 0; i < 50; ++i) f.hub->message(1, true, client_data(1, "{}"));
  // The budget refills with time: 3 at once and at most a few more while the loop ran.
  EXPECT_GE(f.published.size(), 3u);
  EXPECT_LT(f.published.size(), 50u);
  EXPECT_NE(f.last_status(1)["message"].get<std::string>().find("commands a second"), std::string::npos);
}

TEST(Foxglove, AReadOnlyConsoleOffersNoPublishingAndRefusesAdvertise) {
  mw::HubOptions o;
  o.allow_publish = false;
  std::vector<Sent> sent;
  mw::Hub hub(
      mw::catalogue_channels(md::proc::Web), o,
      [&](mw::ConnectionId id, bool b, std::string p) {
        sent.push_back({id, b, std::move(p)});
      },
      [](const md::TopicInfo&, const json&, const std::string&) { return mw::PublishResult{}; });
  hub.open(1, "viewer");
  EXPECT_EQ(json::parse(sent[0].payload)["capabilities"], json::array());
  hub.message(1, false,
              json{{"op", "advertise"},
                   {"channels", {{{"id", 1}, {"topic", "meridian/servo/mode"}, {"encoding", "json"}}}}}
                  .dump());
  EXPECT_NE(sent.back().payload.find("read only"), std::string::npos);
}

}  // namespace
