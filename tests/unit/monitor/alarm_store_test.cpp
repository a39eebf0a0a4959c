// The alarm database: what is saved is what a restarted monitor loads; history in order; bad files
// are refused with their path.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "alarm_store.hpp"

namespace {

using namespace meridian::monitor;
namespace fs = std::filesystem;

fs::path temp(const std::string& name) {
  const auto dir = fs::temp_directory_path() / ("meridian-store-" + std::to_string(getpid()));
  fs::create_directories(dir);
  const auto p = dir / name;
  fs::remove(p);
  return p;
}

TEST(AlarmStore, ARestartedMonitorLoadsEveryRecordAsSaved) {
  const auto path = temp("a.sqlite");
  AlarmBook b;
  b.report("servo.fault", true, Severity::kCritical, "drive stall on axis 1", "meridian-servo", 5);
  ASSERT_FALSE(b.acknowledge("servo.fault", "ana", 6));
  ASSERT_FALSE(b.mute("servo.fault", "ana", "known, fixing", 3600, 7));
  b.action_result("servo.fault", "none", 8);
  {
    AlarmStore s(path.string());
    std::vector<Record> rows;
    for (const auto& c : b.take_changed()) rows.push_back(*b.find(c));
    s.save("sim40", rows, b.take_events());
    s.save("other", rows, {});
  }
  AlarmStore s(path.string());
  const auto loaded = s.load("sim40");
  ASSERT_EQ(loaded.size(), 1u);
  const auto& r = loaded[0];
  const auto& w = *b.find("servo.fault");
  EXPECT_EQ(r.code, w.code);
  EXPECT_EQ(r.phase, Phase::kAcked);
  EXPECT_TRUE(r.active);
  EXPECT_EQ(r.severity, Severity::kCritical);
  EXPECT_EQ(r.text, w.text);
  EXPECT_EQ(r.source, "meridian-servo");
  EXPECT_EQ(r.raised, 5);
  EXPECT_EQ(r.acknowledged_by, "ana");
  EXPECT_EQ(r.acknowledged, 6);
  EXPECT_EQ(r.muted_until, w.muted_until);
  EXPECT_EQ(r.mute_why, "known, fixing");
  EXPECT_EQ(r.action_result, "none");
  EXPECT_EQ(r.raises, 1u);
  const auto h = s.history("sim40", 100);
  ASSERT_EQ(h.size(), 4u);
  EXPECT_EQ(h[0].event.kind, "raised");
  EXPECT_EQ(h[1].event.kind, "acknowledged");
  EXPECT_EQ(h[1].event.user, "ana");
  EXPECT_EQ(h[2].event.kind, "muted");
  EXPECT_EQ(h[3].event.kind, "action");
  EXPECT_EQ(s.history("sim40", 2).size(), 2u);
  EXPECT_EQ(s.history("sim40", 2)[1].event.kind, "action");  // the newest, oldest first
  EXPECT_EQ(s.load("other").size(), 1u);
  EXPECT_TRUE(s.load("nobody").empty());
}

TEST(AlarmStore, AFileThatIsNotADatabaseIsRefusedWithItsPath) {
  const auto path = temp("garbage.sqlite");
  std::ofstream(path) << "this is not a database, it is a text file that happens to sit here\n";
  try {
    AlarmStore s(path.string());
    FAIL() << "opened a text file";
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
  try {
    AlarmStore s((temp("x") / "no" / "such" / "dir.sqlite").string());
    FAIL() << "opened a file in a missing directory";
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("dir.sqlite"), std::string::npos) << e.what();
  }
}

}  // namespace

namespace {
TEST(AlarmStore, TheRunningMarkerOutlivesTheProcessThatWroteItAndAReaderSeesIt) {
  const auto path = temp("marker.sqlite");
  {
    AlarmStore s(path.string());
    EXPECT_EQ(s.meta("running.sim40"), "");
    s.set_meta("running.sim40", "pid 12 on ops since 2026-12-18T08:00:00Z");
  }  // the monitor gone without clearing it (killed)
  {
    const AlarmStore reader(path.string(), true);
    EXPECT_EQ(reader.meta("running.sim40"), "pid 12 on ops since 2026-12-18T08:00:00Z");
  }
  AlarmStore s(path.string());
  EXPECT_EQ(s.meta("running.sim40"), "pid 12 on ops since 2026-12-18T08:00:00Z");
  s.set_meta("running.sim40", "");  // a clean stop
  EXPECT_EQ(s.meta("running.sim40"), "");
  EXPECT_EQ(s.meta("running.other"), "");
}
}  // namespace
