// The MCAP recorder's core over real DDS in one process: a stream writer's newest sample sent again to a
// reader that matched late is counted as repeated and recorded once; and when it says it is missing
// samples.
#include "mcap_recorder.hpp"

#include <gtest/gtest.h>
#include <fastdds/dds/subscriber/DataReader.hpp>

#include <chrono>
#include <filesystem>
#include <thread>

#include "dds/participant.hpp"
#include "launch/lease.hpp"
#include "mcap/mcap.hpp"

namespace md = meridian::dds;
namespace msg = meridian::msg;
namespace fs = std::filesystem;

namespace {

const std::string kProfiles = std::string(MERIDIAN_SOURCE_DIR) + "/deploy/profiles/meridian.xml";

template <class F>
bool eventually(F f, std::chrono::milliseconds within = std::chrono::milliseconds(10000)) {
  const auto until = std::chrono::steady_clock::now() + within;
  while (std::chrono::steady_clock::now() < until) {
    if (f()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return f();
}

}  // namespace

TEST(McapRecorder, AStreamSampleSentAgainToALateReaderIsCountedAsRepeatedAndRecordedOnce) {
  const auto lease = meridian::launch::DomainLease::acquire();
  const fs::path dir = fs::temp_directory_path() / ("meridian-recorder-unit-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  md::Participant servo(kProfiles, lease.domain(), "test-servo");
  auto w = servo.writer<md::topic::ServoStatus>();
  md::Participant raw(kProfiles, lease.domain(), "test-recorder");
  meridian::recorder::Options o;
  o.dir = dir;
  o.stem = "unit";
  o.topics = {md::find_topic("meridian/servo/status")};
  ASSERT_NE(o.topics[0], nullptr);
  o.flush_s = 0.0;
  std::size_t total = 0;
  {
    meridian::recorder::Recorder rec(raw, o);
    auto counted = [&] {
      rec.tick();
      const auto c = rec.counts();
      return c.at(0);
    };
    auto recorder_matched = [&] {
      eprosima::fastdds::dds::SubscriptionMatchedStatus st;
      rec.readers().at(0).second->get_subscription_matched_status(st);
      return st.current_count;
    };
    // Telemetry is best effort: both sides matched before the first sample.
    ASSERT_TRUE(eventually([&] { return w.matched() > 0 && recorder_matched() > 0; }));
    servo.resend_to_late_readers();  // the recorder is matched, and nothing was written yet
    msg::ServoStatus s;
    s.antenna("ant");
    s.tick(7);
    s.tai_ns(7'000'000);
    w.write(s);
    ASSERT_TRUE(eventually([&] { return counted().received == 1; }));
    // A reader that matches late: the writer sends its newest sample again, to every reader.
    md::Participant late(kProfiles, lease.domain(), "test-web");
    auto r = late.reader<md::topic::ServoStatus>();
    ASSERT_TRUE(eventually([&] { return r.matched() > 0 && w.matched() >= 2; }));
    servo.resend_to_late_readers();
    ASSERT_TRUE(eventually([&] { return counted().repeated == 1; }))
        << "received " << counted().received << ", repeated " << counted().repeated;
    EXPECT_EQ(counted().received, 1u);
    // The next tick is a sample of its own, and so is a sample of another writer equal byte for byte.
    s.tick(8);
    s.tai_ns(8'000'000);
    w.write(s);
    ASSERT_TRUE(eventually([&] { return counted().received == 2; }));
    md::Participant other(kProfiles, lease.domain(), "test-servo-2");
    auto w2 = other.writer<md::topic::ServoStatus>();
    ASSERT_TRUE(eventually([&] { return w2.matched() >= 2 && recorder_matched() >= 2; }));
    w2.write(s);
    ASSERT_TRUE(eventually([&] { return counted().received == 3; }));
    EXPECT_EQ(counted().repeated, 1u);
    EXPECT_EQ(counted().missed, 0u);
    rec.close();
    for (const auto& f : rec.files()) total += meridian::mcap::read(f).messages;
  }
  EXPECT_EQ(total, 3u);  // ticks 7 and 8 of the first writer, tick 8 of the second: the repeat is not there
  fs::remove_all(dir);
}

TEST(McapRecorder, TheRecorderIsMissingSamplesFromAMissUntilItsQuietTimePassesWithoutAnother) {
  using std::chrono::seconds;
  meridian::recorder::MissWatch w(seconds(60));
  const auto t0 = std::chrono::steady_clock::time_point{} + seconds(1000);
  w.update(0, t0);
  EXPECT_FALSE(w.missing(t0));
  EXPECT_FALSE(w.recovered(t0));  // never missed: nothing to recover from
  w.update(11, t0 + seconds(2));  // the start-up misses
  EXPECT_TRUE(w.missing(t0 + seconds(2)));
  w.update(11, t0 + seconds(30));  // none since
  EXPECT_TRUE(w.missing(t0 + seconds(61)));
  EXPECT_FALSE(w.missing(t0 + seconds(62)));
  EXPECT_TRUE(w.recovered(t0 + seconds(62)));
  w.update(12, t0 + seconds(100));  // one more: missing again, for its own 60 s
  EXPECT_TRUE(w.missing(t0 + seconds(159)));
  EXPECT_FALSE(w.recovered(t0 + seconds(159)));
  EXPECT_FALSE(w.missing(t0 + seconds(160)));
}
