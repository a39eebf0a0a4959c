// The monitor's rules on health channels and loop statistics, and the catalogue they name.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "alarm_catalogue.hpp"
#include "rules.hpp"

namespace {

using namespace meridian::monitor;
namespace fs = std::filesystem;

meridian::config::Station station() {
  meridian::config::Station s;
  s.mutable_plant();  // nominal plant: supply 13.8 MPa, K_f1 1e12, mains 120 V 60 Hz
  return s;
}

std::vector<ChannelReading> healthy() {
  return {{"ac_mains", 120.0, 0},  {"ac_mains_freq", 60.0, 0}, {"dc_28v", 28.0, 0.05},
          {"dc_p15v", 15.0, 0.02}, {"dc_n15v", -15.0, 0.02},   {"oil_temp", 30.0, 0},
          {"p1_1", 13.8e6, 0},     {"p1_2", 13.8e6, 0},        {"dp1_1", 0.0, 0},
          {"q1_1", 3e-7, 0}};
}

const Observation* find(const std::vector<Observation>& obs, const std::string& code) {
  for (const auto& o : obs)
    if (o.code == code) return &o;
  return nullptr;
}

TEST(Rules, AHealthyStationHoldsNoCondition) {
  Rules r(station());
  AlarmBook b;
  for (const auto& o : r.health(healthy(), true, true, b)) EXPECT_FALSE(o.holds) << o.code << ": " << o.text;
}

TEST(Rules, SupplyPressureHasHysteresis) {
  Rules r(station());
  AlarmBook b;
  auto ch = healthy();
  ch[6].value = 11.0e6;  // below 0.85 * 13.8 MPa = 11.73 MPa
  auto o = r.health(ch, true, true, b);
  ASSERT_TRUE(find(o, "hyd.supply_low.1")->holds);
  EXPECT_NE(find(o, "hyd.supply_low.1")->text.find("p1_1 1.1e+07 Pa below its minimum 1.173e+07 Pa"),
            std::string::npos)
      << find(o, "hyd.supply_low.1")->text;
  for (const auto& x : o) b.observe(x.code, x.holds, x.severity, x.text, 0, x.debounce_s, x.clear_s);
  for (const auto& x : o)
    b.observe(x.code, x.holds, x.severity, x.text, 1'000'000'000, x.debounce_s, x.clear_s);
  ASSERT_TRUE(b.active("hyd.supply_low.1"));
  // Just above the limit is not enough to clear: the band narrows by 2 % of the supply.
  ch[6].value = 11.9e6;
  EXPECT_TRUE(find(r.health(ch, true, true, b), "hyd.supply_low.1")->holds);
  ch[6].value = 12.1e6;
  EXPECT_FALSE(find(r.health(ch, true, true, b), "hyd.supply_low.1")->holds);
}

TEST(Rules, TheOilCoolerIsJudgedByItsEffectivenessWhileTheOilIsAboveTheAir) {
  Rules r(station());  // nominal effectiveness 0.3, limit 0.7 of it: 0.21
  AlarmBook b;
  auto ch = healthy();  // oil at 30 degC
  ch.push_back({"ambient_temp", 25.0, 0});
  ch.push_back({"oil_cooler_out", 30.0 - 0.3 * 5.0, 0});
  auto o = r.health(ch, true, true, b);
  ASSERT_NE(find(o, "oil.cooler"), nullptr);
  EXPECT_FALSE(find(o, "oil.cooler")->holds) << find(o, "oil.cooler")->text;
  ch.back().value = 30.0 - 0.1 * 5.0;  // a third of its nominal effectiveness
  o = r.health(ch, true, true, b);
  ASSERT_TRUE(find(o, "oil.cooler")->holds);
  EXPECT_NE(find(o, "oil.cooler")->text.find("oil cooler effectiveness 0.100"), std::string::npos)
      << find(o, "oil.cooler")->text;
  // The oil near the air: nothing to measure, the last measurement stands.
  ch[5].value = 26.0;
  ch.back().value = 26.0;
  EXPECT_TRUE(find(r.health(ch, true, true, b), "oil.cooler")->holds);
  // A hardware without the cooler's channels has no such condition.
  Rules fresh(station());
  EXPECT_EQ(find(fresh.health(healthy(), true, true, b), "oil.cooler"), nullptr);
}

TEST(Rules, FilterResistanceIsMeasuredOnlyWithFlowAndKeptBetween) {
  Rules r(station());
  AlarmBook b;
  auto ch = healthy();
  // Rated flow 6e-8 * 10 * sqrt(13.8e6) = 2.23e-3 m3/s; a tenth is 2.23e-4.
  ch[8].value = 3.0e12 * 1e-3 * 1e-3;  // dp1 for K = 3e12 at q = 1e-3
  ch[9].value = 1e-3;
  auto o = r.health(ch, true, true, b);
  ASSERT_NE(find(o, "hyd.pressure_filter.1"), nullptr);
  EXPECT_TRUE(find(o, "hyd.pressure_filter.1")->holds);
  // Flow too low to tell: the last measurement stands.
  ch[8].value = 0;
  ch[9].value = 1e-6;
  EXPECT_TRUE(find(r.health(ch, true, true, b), "hyd.pressure_filter.1")->holds);
  ch[8].value = 1.0e12 * 1e-6;
  ch[9].value = 1e-3;
  EXPECT_FALSE(find(r.health(ch, true, true, b), "hyd.pressure_filter.1")->holds);
}

TEST(Rules, NonFiniteChannelsRippleAndTheSafetyChain) {
  Rules r(station());
  AlarmBook b;
  auto ch = healthy();
  ch[0].value = std::nan("");
  ch[2].ripple = 0.5;
  const auto o = r.health(ch, false, false, b);
  EXPECT_TRUE(find(o, "power.ac_voltage")->holds);
  EXPECT_NE(find(o, "power.ac_voltage")->text.find("not a finite number"), std::string::npos);
  EXPECT_TRUE(find(o, "power.dc_28v")->holds);
  EXPECT_NE(find(o, "power.dc_28v")->text.find("ripple"), std::string::npos);
  EXPECT_TRUE(find(o, "interlock.open")->holds);
  EXPECT_TRUE(find(o, "breaker.tripped")->holds);
}

TEST(Rules, StationFileLimitsReplaceTheDerivedOnesAndMustNameACataloguedCode) {
  auto s = station();
  auto* l = s.mutable_monitor()->add_limit();
  l->set_code("oil.warm");
  l->set_channel("oil_temp");
  l->set_max(35.0);
  Rules r(s);
  AlarmBook b;
  auto ch = healthy();
  ch[5].value = 36.0;
  EXPECT_TRUE(find(r.health(ch, true, true, b), "oil.warm")->holds);
  l->set_code("oil.lukewarm");
  try {
    Rules bad(s);
    FAIL() << "an unknown code was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("monitor.limit[0].code: 'oil.lukewarm'"), std::string::npos)
        << e.what();
  }
}

TEST(Rules, OverrunsAreCountedOverTheWindow) {
  auto s = station();
  s.mutable_monitor()->set_overrun_window_s(60);
  s.mutable_monitor()->set_overruns_max(5);
  Rules r(s);
  AlarmBook b;
  constexpr TaiNs kS = 1'000'000'000;
  EXPECT_FALSE(find(r.servo_loop(0, 100, 0.001, 0.05, b), "servo.overruns")->holds);  // old overruns
  EXPECT_FALSE(find(r.servo_loop(10 * kS, 105, 0.001, 0.05, b), "servo.overruns")->holds);
  EXPECT_TRUE(find(r.servo_loop(20 * kS, 106, 0.001, 0.05, b), "servo.overruns")->holds);
  EXPECT_FALSE(find(r.servo_loop(75 * kS, 106, 0.001, 0.05, b), "servo.overruns")
                   ->holds);  // the early overruns left the window
  EXPECT_TRUE(find(r.servo_loop(76 * kS, 106, 0.04, 0.05, b), "servo.latency")->holds);
}

TEST(AlarmCatalogue, EveryCodeTheServicesRaiseIsCatalogued) {
  const std::regex call(R"re((?:alarms\.(?:raise|clear|set)|alarm)\(\s*"([a-z_.]+)")re");
  std::size_t found = 0;
  for (const char* dir : {"services", "gateway", "sim"}) {
    for (const auto& f : fs::recursive_directory_iterator(fs::path(MERIDIAN_SOURCE_DIR) / dir)) {
      if (f.path().extension() != ".cpp") continue;
      std::ifstream in(f.path());
      std::stringstream ss;
      ss << in.rdbuf();
      const std::string text = ss.str();
      for (std::sregex_iterator it(text.begin(), text.end(), call), end; it != end; ++it) {
        ++found;
        const std::string code = (*it)[1];
        EXPECT_NE(find_rule(code), nullptr) << code << " (" << f.path() << ") is not in the alarm catalogue";
      }
    }
  }
  EXPECT_GT(found, 8u);
  EXPECT_NE(find_rule("pointing.RATE.3"), nullptr);
  EXPECT_STREQ(find_rule("pointing.table")->code, "pointing.table");
  EXPECT_STREQ(find_rule("service.servo.lost")->code, "service.*.lost");
  EXPECT_EQ(find_rule("service..lost"), nullptr);
  EXPECT_EQ(find_rule("hyd.supply_low."), nullptr);
  EXPECT_STREQ(find_rule("launch.crash_loop.servo")->code, "launch.crash_loop.*");  // the launcher's, by name
}

TEST(AlarmCatalogue, EveryRuleNamesAKnownComponentAndSaysWhatToDo) {
  for (const auto& r : catalogue()) {
    bool known = false;
    for (const auto& c : components()) known = known || std::string(c.name) == r.component;
    EXPECT_TRUE(known) << r.code << ": component " << r.component;
    EXPECT_GT(std::string(r.text).size(), 20u) << r.code;
    EXPECT_GE(r.debounce_s, 0.0);
  }
}

TEST(AlarmCatalogue, AlarmsDocumentIsCurrent) {
  std::ifstream in(fs::path(MERIDIAN_SOURCE_DIR) / "docs" / "alarms.md");
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_EQ(ss.str(), catalogue_markdown())
      << "docs/alarms.md is stale: build/bin/meridian-monitor --catalogue > docs/alarms.md";
}

}  // namespace
