// The service skeleton: a stop wakes every wait at once (signal or call), lockstep ticks come in order
// and only newer ones, a lockstep wait ends when its peer's writer dies and never because time passed,
// and a reader that matches late still gets a stream's newest sample.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <thread>

#include "dds/participant.hpp"
#include "launch/lease.hpp"
#include "node/freeze_watch.hpp"
#include "node/loop_clock.hpp"
#include "node/realtime.hpp"
#include "node/stop.hpp"
#include "node/waiter.hpp"

using namespace std::chrono_literals;
namespace mn = meridian::node;
namespace md = meridian::dds;
namespace msg = meridian::msg;

namespace {
const std::string kProfiles = std::string(MERIDIAN_SOURCE_DIR) + "/deploy/profiles/meridian.xml";

/// Started with MERIDIAN_NODE_TEST_PEER_DOMAIN set, this binary is the peer of
/// LockstepWaitEndsWhenThePeerDiesNotWhenTimePasses: an encoder writer on that domain until it is killed.
const bool kPeer = [] {
  const char* d = std::getenv("MERIDIAN_NODE_TEST_PEER_DOMAIN");
  if (!d) return false;
  md::Participant a(kProfiles, static_cast<std::uint32_t>(std::stoul(d)), "test-peer");
  auto w = a.writer<md::topic::Encoder>();
  for (;;) std::this_thread::sleep_for(1s);
}();

/// Runs `body` in a child process (a stop is for the whole process) and returns its exit code.
template <class F>
int in_child(F body) {
  const pid_t pid = fork();
  if (pid == 0) _exit(body());
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 100 + WTERMSIG(status);
}

template <class Pred>
bool eventually(Pred p, std::chrono::seconds bound = 20s) {
  const auto until = std::chrono::steady_clock::now() + bound;
  while (!p()) {
    if (std::chrono::steady_clock::now() > until) return false;
    std::this_thread::sleep_for(10ms);
  }
  return true;
}
}  // namespace

TEST(Stop, SigtermWakesAWaitThatWouldLastAnHour) {
  EXPECT_EQ(in_child([] {
              mn::install_stop();
              mn::Waiter w;
              std::thread t([] {
                std::this_thread::sleep_for(100ms);
                kill(getpid(), SIGTERM);
              });
              const mn::Wake r = w.wait_for(std::chrono::hours(1));
              t.join();
              return r == mn::Wake::kStop && mn::stop_requested() ? 0 : 1;
            }),
            0);
}

TEST(Stop, RequestStopWakesEveryWaiterAndSleep) {
  EXPECT_EQ(in_child([] {
              mn::install_stop();
              mn::Waiter a, b;
              mn::Wake ra = mn::Wake::kTimeout, rb = mn::Wake::kTimeout;
              bool slept = true;
              std::thread ta([&] { ra = a.wait_for(std::chrono::hours(1)); });
              std::thread tb([&] { rb = b.wait_for(std::chrono::hours(1)); });
              std::thread tc([&] { slept = mn::sleep_for(std::chrono::hours(1)); });
              std::this_thread::sleep_for(100ms);
              mn::request_stop();
              ta.join();
              tb.join();
              tc.join();
              // A waiter made after the stop does not wait at all.
              mn::Waiter late;
              return ra == mn::Wake::kStop && rb == mn::Wake::kStop && !slept &&
                             late.wait_for(std::chrono::hours(1)) == mn::Wake::kStop
                         ? 0
                         : 1;
            }),
            0);
}

TEST(Waiter, WakesOnDataAndNotify) {
  const auto lease = meridian::launch::DomainLease::acquire();
  md::Participant a(kProfiles, lease.domain(), "test-a"), b(kProfiles, lease.domain(), "test-b");
  auto w = a.writer<md::topic::Clock>();
  auto r = b.reader<md::topic::Clock>();
  ASSERT_TRUE(eventually([&] { return w.matched() > 0 && r.matched() > 0; }));
  mn::Waiter waiter;
  waiter.add(r);
  msg::ClockTick t;
  t.antenna("x");
  t.tick(1);
  std::thread writer([&] {
    std::this_thread::sleep_for(50ms);
    w.write(t);
  });
  EXPECT_EQ(waiter.wait_for(std::chrono::hours(1)), mn::Wake::kData);
  writer.join();
  msg::ClockTick got;
  ASSERT_TRUE(r.take(got));
  EXPECT_EQ(got.tick(), 1u);
  std::thread n([&] { waiter.notify(); });
  EXPECT_EQ(waiter.wait_for(std::chrono::hours(1)), mn::Wake::kNotified);
  n.join();
}

TEST(LoopClock, LockstepTicksComeInOrderAndOnlyNewer) {
  const auto lease = meridian::launch::DomainLease::acquire();
  md::Participant a(kProfiles, lease.domain(), "test-sim"), b(kProfiles, lease.domain(), "test-loop");
  auto w = a.writer<md::topic::Clock>();
  auto r = b.reader<md::topic::Clock>();
  ASSERT_TRUE(eventually([&] { return w.matched() > 0 && r.matched() > 0; }));
  mn::LoopClock clock(0.05, "ant", &r, 60.0);
  mn::Waiter waiter;
  waiter.add(r);
  auto tick = [&](std::uint64_t k, const char* antenna = "ant") {
    msg::ClockTick t;
    t.antenna(antenna);
    t.tick(k);
    t.tai_ns(static_cast<std::int64_t>(k) * 50'000'000);
    w.write(t);
  };
  tick(5);
  mn::Tick t;
  ASSERT_TRUE(clock.next(t, waiter));
  EXPECT_EQ(t.k, 5u);
  EXPECT_EQ(clock.now(), 250'000'000);
  tick(5);           // a repeat
  tick(9, "other");  // another antenna's
  tick(4);           // an older one
  tick(6);
  ASSERT_TRUE(clock.next(t, waiter));
  EXPECT_EQ(t.k, 6u);
  EXPECT_TRUE(clock.lockstep());
}

TEST(LoopClock, LockstepWaitEndsWhenThePeerDiesNotWhenTimePasses) {
  // A writer in another process is killed (SIGKILL) while a lockstep wait for its sample goes on: the wait
  // ends with kPeerGone once the writer's liveliness lapses, and it counts as a lost peer.
  const auto lease = meridian::launch::DomainLease::acquire();
  // The writer is this test binary started again as a peer (a fresh process: a participant made in a
  // forked child shares the parent's Fast DDS state, its GUID among it, and may never match).
  const pid_t writer = fork();
  if (writer == 0) {
    const std::string domain = std::to_string(lease.domain());
    setenv("MERIDIAN_NODE_TEST_PEER_DOMAIN", domain.c_str(), 1);
    execl("/proc/self/exe", "node_test", static_cast<char*>(nullptr));
    _exit(127);
  }
  md::Participant b(kProfiles, lease.domain(), "test-loop");
  auto clock_reader = b.reader<md::topic::Clock>();
  auto r = b.reader<md::topic::Encoder>();
  ASSERT_TRUE(eventually([&] { return r.matched() > 0; }));
  mn::LoopClock clock(0.05, "ant", &clock_reader, 3600.0);
  mn::Waiter waiter;
  waiter.add(r);
  EXPECT_EQ(r.alive_writers(), 1u);  // matched and not known dead
  std::thread killer([&] {
    std::this_thread::sleep_for(300ms);
    kill(writer, SIGKILL);
  });
  const auto out = clock.await(
      waiter, [] {}, [] { return false; }, [&] { return r.alive_writers() > 0; },
      std::chrono::steady_clock::time_point::max());
  killer.join();
  waitpid(writer, nullptr, 0);
  EXPECT_EQ(out, mn::Await::kPeerGone);
  EXPECT_EQ(clock.counters().peer_lost, 1u);
  EXPECT_EQ(clock.counters().expired, 0u);
}

TEST(LoopClock, RealTimeWaitEndsAtItsDeadline) {
  mn::LoopClock clock(0.05);
  mn::Waiter waiter;
  EXPECT_FALSE(clock.lockstep());
  const auto out = clock.await(
      waiter, [] {}, [] { return false; }, [] { return true; }, std::chrono::steady_clock::now() + 20ms);
  EXPECT_EQ(out, mn::Await::kDeadline);
  int woken = 0;
  const auto ready = clock.await(
      waiter, [&] { ++woken; }, [&] { return woken >= 1; }, [] { return true; },
      std::chrono::steady_clock::now() + std::chrono::hours(1));
  EXPECT_EQ(ready, mn::Await::kReady);
}

TEST(LastSample, AReaderThatMatchesLateGetsTheNewestStreamSample) {
  const auto lease = meridian::launch::DomainLease::acquire();
  md::Participant a(kProfiles, lease.domain(), "test-gateway");
  auto w = a.writer<md::topic::Encoder>();
  msg::Encoder e;
  e.antenna("ant");
  e.tick(41);
  w.write(e);
  e.tick(42);
  w.write(e);  // written before anyone reads: a volatile topic would lose it
  md::Participant b(kProfiles, lease.domain(), "test-servo");
  auto r = b.reader<md::topic::Encoder>();
  ASSERT_TRUE(eventually([&] { return r.matched() > 0 && w.matched() > 0; }));
  msg::Encoder got;
  bool have = false;
  ASSERT_TRUE(eventually([&] {
    a.resend_to_late_readers();
    while (r.take(got)) have = true;
    return have;
  }));
  EXPECT_EQ(got.tick(), 42u);
}

TEST(GapJudge, AGapIsALookLaterThanItsPeriodByTheThresholdOrMore) {
  mn::GapJudge j(0.2, 4.0);
  EXPECT_EQ(j.look(100.0), 0.0);  // the first look has nothing before it
  for (double t = 100.2; t < 110.0; t += 0.2) EXPECT_EQ(j.look(t), 0.0) << t;
  EXPECT_EQ(j.look(113.8), 0.0);          // 3.6 s late: within
  EXPECT_NEAR(j.look(118.4), 4.4, 1e-9);  // stopped for 4.6 s between two looks
  EXPECT_EQ(j.look(118.6), 0.0);
}

TEST(FreezeWatch, OnlyOneAndZeroOfMeridianSupervisedMeanAnything) {
  const char* before = std::getenv("MERIDIAN_SUPERVISED");
  const std::string kept = before ? before : "";
  unsetenv("MERIDIAN_SUPERVISED");
  EXPECT_FALSE(mn::supervised());
  for (const auto& [value, supervised] : std::vector<std::pair<const char*, bool>>{
           {"1", true}, {"0", false}, {"", false}, {"yes", false}, {"11", false}}) {
    setenv("MERIDIAN_SUPERVISED", value, 1);
    EXPECT_EQ(mn::supervised(), supervised) << value;
  }
  if (before)
    setenv("MERIDIAN_SUPERVISED", kept.c_str(), 1);
  else
    unsetenv("MERIDIAN_SUPERVISED");
}

TEST(Realtime, CpuListsAreParsedOrRefusedNamingTheBadElement) {
  using meridian::node::parse_cpu_list;
  EXPECT_EQ(parse_cpu_list("1"), (std::vector<int>{1}));
  EXPECT_EQ(parse_cpu_list("3,0-1,1"), (std::vector<int>{0, 1, 3}));
  EXPECT_EQ(parse_cpu_list("0-3,6"), (std::vector<int>{0, 1, 2, 3, 6}));
  const auto why = [](const std::string& text) {
    try {
      parse_cpu_list(text);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(why(""), "CPU list is empty");
  EXPECT_EQ(why("1,,2"), "CPU list \"1,,2\": \"\" is not a CPU number");
  EXPECT_EQ(why("0-x"), "CPU list \"0-x\": \"x\" is not a CPU number");
  EXPECT_EQ(why("-1"), "CPU list \"-1\": \"\" is not a CPU number");
  EXPECT_EQ(why("3-1"), "CPU list \"3-1\": range \"3-1\" is reversed");
  EXPECT_EQ(why("2048"), "CPU list \"2048\": CPU 2048 is beyond 1023");
  EXPECT_EQ(why("99999999999"), "CPU list \"99999999999\": \"99999999999\" is not a CPU number");
}

TEST(Realtime, NothingAskedIsNothingChanged) {
  const auto o = meridian::node::apply_realtime({});
  EXPECT_FALSE(o.fifo);
  EXPECT_FALSE(o.memory_locked);
  EXPECT_TRUE(o.refused.empty());
  EXPECT_EQ(o.summary(), "normal scheduling");
  EXPECT_EQ(o.json(), R"({"policy":"other","priority":0,"memory_locked":false,"cpus":[],"refused":[]})");
}
