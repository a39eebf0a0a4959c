// The alarm book: debounce, hysteresis by the caller, latching, acknowledgement, mute and its expiry,
// the safety actions asked, the history rows.
#include <gtest/gtest.h>

#include <cmath>

#include "alarm_book.hpp"

namespace {

using namespace meridian::monitor;

constexpr TaiNs kS = 1'000'000'000;

std::vector<std::string> kinds(const std::vector<Event>& ev) {
  std::vector<std::string> k;
  for (const auto& e : ev) k.push_back(e.kind);
  return k;
}

TEST(AlarmBook, DebounceRaisesOnlyAfterTheConditionHeldItsTime) {
  AlarmBook b;
  // oil.warm: 5 s debounce, 10 s clear. A condition that flickers never raises.
  for (int i = 0; i < 40; ++i) b.observe("oil.warm", i % 2 == 0, Severity::kWarning, "warm", i * kS / 2);
  EXPECT_FALSE(b.active("oil.warm"));
  EXPECT_TRUE(b.take_events().empty());
  b.observe("oil.warm", true, Severity::kWarning, "warm", 100 * kS);
  b.observe("oil.warm", true, Severity::kWarning, "warm", 104 * kS);
  EXPECT_FALSE(b.active("oil.warm"));
  b.observe("oil.warm", true, Severity::kWarning, "warm", 105 * kS);
  EXPECT_TRUE(b.active("oil.warm"));
  EXPECT_EQ(b.find("oil.warm")->raised, 105 * kS);
  EXPECT_EQ(b.find("oil.warm")->component, "hydraulic_cooling");
  // Gone for less than the clear time: still active; then cleared, latched (nobody acknowledged).
  b.observe("oil.warm", false, Severity::kWarning, "", 106 * kS);
  b.observe("oil.warm", true, Severity::kWarning, "warm", 110 * kS);
  b.observe("oil.warm", false, Severity::kWarning, "", 111 * kS);
  b.observe("oil.warm", false, Severity::kWarning, "", 120 * kS);
  EXPECT_TRUE(b.active("oil.warm"));
  b.observe("oil.warm", false, Severity::kWarning, "", 121 * kS);
  EXPECT_FALSE(b.active("oil.warm"));
  EXPECT_EQ(b.find("oil.warm")->phase, Phase::kLatched);
  EXPECT_EQ(kinds(b.take_events()), (std::vector<std::string>{"raised", "cleared"}));
}

TEST(AlarmBook, AcknowledgeDoesNotClearAndALatchedAlarmLeavesOnlyAcknowledgedAndClear) {
  AlarmBook b;
  b.report("servo.input_brake", true, Severity::kSerious, "encoder stale", "meridian-servo", 10 * kS);
  EXPECT_EQ(b.find("servo.input_brake")->phase, Phase::kActive);
  EXPECT_EQ(b.acknowledge("servo.input_brake", "", 11 * kS).value(),
            "an acknowledgement needs a user (--user NAME)");
  EXPECT_FALSE(b.acknowledge("servo.input_brake", "ana", 11 * kS));
  const auto* r = b.find("servo.input_brake");
  EXPECT_TRUE(r->active);
  EXPECT_EQ(r->phase, Phase::kAcked);
  EXPECT_EQ(r->acknowledged_by, "ana");
  EXPECT_NE(b.acknowledge("servo.input_brake", "bo", 12 * kS)->find("acknowledged already by ana"),
            std::string::npos);
  b.report("servo.input_brake", false, Severity::kSerious, "inputs good", "meridian-servo", 13 * kS);
  EXPECT_EQ(b.find("servo.input_brake")->phase, Phase::kNormal);
  // Raised again: a new acknowledgement is needed; cleared first, it latches; acknowledged, it leaves.
  b.report("servo.input_brake", true, Severity::kSerious, "again", "meridian-servo", 20 * kS);
  EXPECT_EQ(b.find("servo.input_brake")->acknowledged_by, "");
  b.report("servo.input_brake", false, Severity::kSerious, "good", "meridian-servo", 21 * kS);
  EXPECT_EQ(b.find("servo.input_brake")->phase, Phase::kLatched);
  EXPECT_FALSE(b.acknowledge("servo.input_brake", "bo", 22 * kS));
  EXPECT_EQ(b.find("servo.input_brake")->phase, Phase::kNormal);
  EXPECT_EQ(b.find("servo.input_brake")->raises, 2u);
  EXPECT_NE(b.acknowledge("servo.input_brake", "bo", 23 * kS)->find("nothing to acknowledge"),
            std::string::npos);
  EXPECT_NE(b.acknowledge("no.such", "bo", 23 * kS)->find("no alarm 'no.such'"), std::string::npos);
}

TEST(AlarmBook, HighestSeveritySinceTheLastAcknowledgement) {
  AlarmBook b;
  // pointing.* is WARNING in the catalogue; a plan reports SERIOUS: the higher is taken.
  b.report("pointing.RATE.0", true, Severity::kWarning, "rate", "meridian-pointing", kS);
  EXPECT_EQ(b.find("pointing.RATE.0")->highest, Severity::kWarning);
  b.report("pointing.RATE.0", true, Severity::kSerious, "rate, worse", "meridian-pointing", 2 * kS);
  EXPECT_EQ(b.find("pointing.RATE.0")->highest, Severity::kSerious);
  EXPECT_FALSE(b.acknowledge("pointing.RATE.0", "ana", 3 * kS));
  EXPECT_EQ(b.find("pointing.RATE.0")->highest, Severity::kSerious);  // the present severity
  // A code the catalogue does not know keeps the reported severity and says so in its component.
  b.report("x.unknown", true, Severity::kSerious, "?", "someone", kS);
  EXPECT_EQ(b.find("x.unknown")->component, "unlisted");
  EXPECT_EQ(b.find("x.unknown")->severity, Severity::kSerious);
}

TEST(AlarmBook, MuteHasAUserAReasonAndAnEndAndTheAlarmIsStillEvaluated) {
  AlarmBook b;
  EXPECT_NE(b.mute("oil.warm", "ana", "", 60, kS)->find("reason"), std::string::npos);
  EXPECT_NE(b.mute("oil.warm", "", "x", 60, kS)->find("user"), std::string::npos);
  EXPECT_NE(b.mute("oil.warm", "ana", "x", 0, kS)->find("more than 0 s"), std::string::npos);
  EXPECT_NE(b.mute("oil.warm", "ana", "x", std::nan(""), kS)->find("more than 0 s"), std::string::npos);
  EXPECT_NE(b.mute("nope", "ana", "x", 10, kS)->find("no alarm 'nope'"), std::string::npos);
  // Muting a catalogued code before it raises is allowed (a known noisy channel during maintenance).
  EXPECT_FALSE(b.mute("oil.warm", "ana", "cooler serviced", 60, kS));
  EXPECT_EQ(b.find("oil.warm")->muted_until, 61 * kS);
  for (TaiNs t = 2; t <= 8; ++t) b.observe("oil.warm", true, Severity::kWarning, "warm", t * kS);
  EXPECT_TRUE(b.active("oil.warm"));  // evaluated and raised while muted
  b.tick(60 * kS);
  EXPECT_EQ(b.find("oil.warm")->muted_by, "ana");
  b.tick(61 * kS);
  EXPECT_EQ(b.find("oil.warm")->muted_until, 0);
  EXPECT_EQ(kinds(b.take_events()), (std::vector<std::string>{"muted", "raised", "mute_expired"}));
  EXPECT_FALSE(b.mute("oil.warm", "bo", "again", 100, 62 * kS));
  EXPECT_FALSE(b.unmute("oil.warm", "bo", 63 * kS));
  EXPECT_NE(b.unmute("oil.warm", "bo", 64 * kS)->find("not muted"), std::string::npos);
}

TEST(AlarmBook, ARaisedAlarmWithAnActionAsksForItOncePerRaise) {
  AlarmBook b;
  b.observe("interlock.open", true, Severity::kCritical, "open", kS);
  auto a = b.take_actions();
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0].code, "interlock.open");
  EXPECT_EQ(a[0].action, Action::kStandby);
  b.observe("interlock.open", true, Severity::kCritical, "open", 2 * kS);
  EXPECT_TRUE(b.take_actions().empty());
  b.action_result("interlock.open", "servo ACK_DONE: in effect: STANDBY", 2 * kS);
  EXPECT_EQ(b.find("interlock.open")->action_result, "servo ACK_DONE: in effect: STANDBY");
  b.observe("oil.warm", true, Severity::kWarning, "warm", 0);
  b.observe("oil.warm", true, Severity::kWarning, "warm", 10 * kS);
  EXPECT_TRUE(b.take_actions().empty());  // no action in the catalogue
}

TEST(AlarmBook, ARestoredActiveAlarmStaysUntilItsRuleSeesItGone) {
  AlarmBook first;
  first.observe("oil.hot", true, Severity::kCritical, "hot", 0);
  first.observe("oil.hot", true, Severity::kCritical, "hot", 3 * kS);
  ASSERT_TRUE(first.active("oil.hot"));
  AlarmBook second;
  second.restore(*first.find("oil.hot"));
  EXPECT_TRUE(second.take_changed().empty());
  second.observe("oil.hot", true, Severity::kCritical, "hot", 50 * kS);
  EXPECT_TRUE(second.take_events().empty());  // no second raise
  second.observe("oil.hot", false, Severity::kCritical, "", 51 * kS);
  second.observe("oil.hot", false, Severity::kCritical, "", 61 * kS);
  EXPECT_FALSE(second.active("oil.hot"));
}

}  // namespace
