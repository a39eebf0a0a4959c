// The topic catalogue and what is generated from it and the IDL: every topic's type is known, every IDL
// field reaches the JSON of its topic (checked against a reading of the IDL files independent of the
// generator), JSON reads back to the same sample, bad JSON names the field, and docs/topics.md is current.
#include "dds/catalogue.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>

#include "idl/json_support.hpp"
#include "idl/type_info.hpp"
#include "idl_json.hpp"
#include "tool_json.hpp"

namespace md = meridian::dds;
using nlohmann::json;

namespace {

/// struct name -> member names, read from idl/*.idl with a regular expression (not the generator).
std::map<std::string, std::vector<std::string>> idl_members() {
  std::map<std::string, std::vector<std::string>> out;
  for (const auto& e : std::filesystem::directory_iterator(std::string(MERIDIAN_SOURCE_DIR) + "/idl")) {
    if (e.path().extension() != ".idl") continue;
    std::ifstream in(e.path());
    std::string line, current;
    const std::regex open(R"(^\s*struct\s+(\w+)\s*\{)"), member(R"(^\s*(?:@key\s+)?[\w:<>, ]+?\s(\w+)\s*(\[\d+\])?\s*;)");
    while (std::getline(in, line)) {
      const auto code = line.substr(0, line.find("//"));
      std::smatch m;
      if (std::regex_search(code, m, open)) {
        current = m[1];
        out[current];
        continue;
      }
      if (code.find("};") != std::string::npos) {
        current.clear();
        continue;
      }
      if (!current.empty() && std::regex_search(code, m, member)) {
        const std::string name = m[1];
        // IDL escapes a keyword with a leading underscore: "_component" is the member "component".
        out[current].push_back(name.starts_with("_") ? name.substr(1) : name);
      }
    }
  }
  return out;
}

std::string plain(const std::string& scoped) { return scoped.substr(scoped.rfind("::") + 2); }

/// Every member of `type` (and of the structs it holds) is a key of `j`.
void expect_complete(const json& j, const std::string& type, const std::map<std::string, std::vector<std::string>>& idl,
                     const std::string& where) {
  ASSERT_TRUE(idl.count(type)) << where << ": struct " << type << " not found in idl/";
  ASSERT_TRUE(j.is_object()) << where;
  for (const auto& m : idl.at(type)) {
    EXPECT_TRUE(j.contains(m)) << where << ": IDL field " << type << "." << m << " is missing from the JSON";
  }
  const auto* info = meridian::idl::find_struct(type);
  ASSERT_TRUE(info) << type;
  for (const auto& f : info->field_span()) {
    if (f.kind != meridian::idl::FieldKind::kStruct || !j.contains(f.name)) continue;
    const json& v = j.at(f.name);
    if (v.is_array()) {
      for (std::size_t i = 0; i < v.size(); ++i)
        expect_complete(v[i], plain(f.type), idl, where + "." + f.name + "[" + std::to_string(i) + "]");
    } else {
      expect_complete(v, plain(f.type), idl, where + "." + f.name);
    }
  }
}

}  // namespace

TEST(Catalogue, EveryTopicIsUniqueNamedAndTyped) {
  std::set<std::string> names;
  for (const auto& t : md::topics()) {
    EXPECT_TRUE(names.insert(t.name).second) << "topic twice: " << t.name;
    EXPECT_EQ(std::string(t.name).rfind("meridian/", 0), 0u) << t.name;
    EXPECT_TRUE(meridian::idl::find_struct(t.type)) << t.name << ": type " << t.type << " not in the IDL";
    EXPECT_NE(t.writers, 0u) << t.name << " has no writer";
    EXPECT_GT(std::string(t.description).size(), 10u) << t.name;
  }
  EXPECT_EQ(md::find_topic("meridian/hw/drive")->writers, md::proc::Servo);  // only the servo drives
  EXPECT_EQ(md::find_topic("meridian/nope"), nullptr);
  EXPECT_STREQ(md::topic::Encoder::name, "meridian/hw/encoder");
  EXPECT_EQ(md::topic::Encoder::qos, md::QosClass::kControl);
}

TEST(Catalogue, EveryIdlFieldOfEveryTopicReachesItsJson) {
  const auto idl = idl_members();
  ASSERT_GT(idl.size(), 20u);
  int topics = 0;
  md::for_each_topic([&](auto tag) {
    using Tag = decltype(tag);
    typename Tag::Type sample{};
    // Sequences hold one element, so that their element type's fields are checked too.
    const json j0 = sample;
    json j = j0;
    const auto* info = meridian::idl::find_struct(md::topic_info(Tag::id).type);
    ASSERT_TRUE(info);
    for (const auto& f : info->field_span()) {
      if (f.sequence && f.kind == meridian::idl::FieldKind::kStruct) {
        typename Tag::Type filled{};
        json with = filled;
        with[f.name] = json::array({json::object()});
        // An empty object reads as a default element; its JSON then has every field.
        meridian::idl::read_json(with, filled);
        j = filled;
      }
    }
    expect_complete(j, plain(md::topic_info(Tag::id).type), idl, Tag::name);
    ++topics;
  });
  EXPECT_EQ(topics, static_cast<int>(md::topics().size()));
}

TEST(Catalogue, JsonReadsBackToTheSameSample) {
  meridian::msg::ServoStatus s;
  s.antenna("sim40");
  s.tai_ns(1'800'000'000'123'456'789LL);
  s.seq(42);
  s.mode(meridian::msg::MODE_AUGMENT);
  s.cause(meridian::msg::CAUSE_TRACK_COASTING);
  s.axis()[1].error_rad(-1.25e-4);
  s.axis()[0].saturated(true);
  s.reason("a, \"quoted\" reason");
  const json j = s;
  EXPECT_EQ(j["mode"], "MODE_AUGMENT");
  EXPECT_EQ(j["tai_ns"].get<std::int64_t>(), 1'800'000'000'123'456'789LL);
  meridian::msg::ServoStatus back;
  meridian::idl::read_json(j, back);
  EXPECT_EQ(back, s);
  meridian::msg::PredictTable t;
  t.rows().resize(3);
  t.rows()[2].el_rad(0.5);
  t.kind(meridian::msg::TARGET_CIRCULAR);
  meridian::msg::PredictTable t2;
  meridian::idl::read_json(json(t), t2);
  EXPECT_EQ(t2, t);
}

TEST(Catalogue, BadJsonNamesTheField) {
  meridian::msg::Encoder e;
  auto error = [&](const json& j) {
    try {
      meridian::idl::read_json(j, e);
    } catch (const meridian::idl::JsonError& x) {
      return std::string(x.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(error(json::parse(R"({"axis":[{"angle_rad":"x"},{}]})")), "axis[0].angle_rad: expected a number");
  EXPECT_EQ(error(json::parse(R"({"axis":[{}]})")), "axis: expected an array of 2");
  EXPECT_EQ(error(json::parse(R"({"tick":-1})")), "tick: expected a non-negative integer");
  EXPECT_EQ(error(json::parse(R"({"axis":[{"available":1},{}]})")), "axis[0].available: expected true or false");
  EXPECT_EQ(error(json::parse(R"({"bogus":1})")), "bogus: no such field in meridian::msg::Encoder");
  meridian::msg::ModeCommand m;
  try {
    meridian::idl::read_json(json::parse(R"({"mode":"MODE_WARP"})"), m);
    FAIL() << "accepted";
  } catch (const meridian::idl::JsonError& x) {
    EXPECT_STREQ(x.what(), "mode: 'MODE_WARP' is not a meridian::msg::ServoMode enumerator");
  }
  meridian::msg::PredictTable t;
  json rows = json::array();
  for (int i = 0; i < 20002; ++i) rows.push_back(json::object());
  try {
    meridian::idl::read_json(json{{"rows", rows}}, t);
    FAIL() << "accepted";
  } catch (const meridian::idl::JsonError& x) {
    EXPECT_STREQ(x.what(), "rows: more than 20001 elements");
  }
}

TEST(Catalogue, EnumsHaveTheirIdlNames) {
  EXPECT_STREQ(meridian::msg::to_string(meridian::msg::MODE_PROGRAM), "MODE_PROGRAM");
  meridian::msg::ServoMode m;
  EXPECT_TRUE(meridian::msg::from_string("MODE_STOW", m));
  EXPECT_EQ(m, meridian::msg::MODE_STOW);
  EXPECT_FALSE(meridian::msg::from_string("STOW", m));
  EXPECT_STREQ(meridian::msg::to_string(static_cast<meridian::msg::ServoMode>(99)), "");
  const json j = static_cast<meridian::msg::ServoMode>(99);
  EXPECT_EQ(j, 99);  // an out-of-range value on the wire is shown, not hidden
}

TEST(Catalogue, TopicsDocumentIsCurrent) {
  const std::string profiles = std::string(MERIDIAN_SOURCE_DIR) + "/deploy/profiles/meridian.xml";
  std::ifstream in(std::string(MERIDIAN_SOURCE_DIR) + "/docs/topics.md");
  ASSERT_TRUE(in) << "docs/topics.md is missing";
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_EQ(ss.str(), meridian::tools::topics_markdown(profiles))
      << "docs/topics.md is out of date: build/bin/meridianctl catalogue --markdown > docs/topics.md";
}
