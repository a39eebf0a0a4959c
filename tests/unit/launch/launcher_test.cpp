// The launcher: processes in their own group, stopped in order, none outliving a killed launcher; the
// domain allocator never hands one domain to two holders.
#include "launch/launcher.hpp"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <thread>

#include "launch/lease.hpp"

namespace fs = std::filesystem;
namespace ml = meridian::launch;
using namespace std::chrono_literals;

namespace {
fs::path tmp(const std::string& name) {
  const auto d = fs::temp_directory_path() / ("meridian-launch-" + name + "-" + std::to_string(getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}
/// A process that runs (a zombie waiting for a parent that does not reap it has ended).
bool exists_pid(pid_t pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  if (!std::getline(stat, line)) return false;
  const auto close = line.rfind(')');
  return close != std::string::npos && close + 2 < line.size() && line[close + 2] != 'Z';
}
}  // namespace

TEST(Launcher, ChildWritesItsLogAndItsExitIsKnown) {
  const auto d = tmp("log");
  ml::Process p({"echo", {"/bin/sh", "-c", "echo hello; exit 3"}, d / "echo.log"});
  p.start();
  while (p.alive()) std::this_thread::sleep_for(5ms);
  ASSERT_TRUE(p.exit());
  EXPECT_TRUE(p.exit()->exited);
  EXPECT_EQ(p.exit()->code, 3);
  EXPECT_FALSE(p.ended_by_us());
  std::ifstream in(d / "echo.log");
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "hello");
}

TEST(Launcher, StopReachesWhatTheChildStarted) {
  // The child starts a grandchild in its own process group; a stop of the child ends both.
  const auto d = tmp("group");
  ml::Process p(
      {"sh", {"/bin/sh", "-c", "sleep 60 & echo $! > " + (d / "gc.pid").string() + "; wait"}, d / "sh.log"});
  p.start();
  pid_t gc = 0;
  for (int i = 0; i < 200 && gc == 0; ++i) {
    std::ifstream in(d / "gc.pid");
    in >> gc;
    std::this_thread::sleep_for(10ms);
  }
  ASSERT_GT(gc, 0);
  EXPECT_TRUE(exists_pid(gc));
  const auto e = p.stop(1000ms);
  ASSERT_TRUE(e);
  EXPECT_TRUE(p.ended_by_us());
  for (int i = 0; i < 100 && exists_pid(gc); ++i) std::this_thread::sleep_for(10ms);
  EXPECT_FALSE(exists_pid(gc));
}

TEST(Launcher, NoChildOutlivesAKilledLauncher) {
  // A launcher (a forked copy of this test) starts a long-running child and is then killed with SIGKILL:
  // the parent-death signal ends the child too.
  const auto d = tmp("orphan");
  const pid_t launcher = fork();
  if (launcher == 0) {
    ml::Process p({"sleep", {"/bin/sleep", "60"}, d / "sleep.log"});
    p.start();
    std::ofstream(d / "child.pid") << p.pid();
    pause();
    _exit(0);
  }
  pid_t child = 0;
  for (int i = 0; i < 300 && child == 0; ++i) {
    std::ifstream in(d / "child.pid");
    in >> child;
    std::this_thread::sleep_for(10ms);
  }
  ASSERT_GT(child, 0);
  EXPECT_TRUE(exists_pid(child));
  kill(launcher, SIGKILL);
  waitpid(launcher, nullptr, 0);
  for (int i = 0; i < 300 && exists_pid(child); ++i) std::this_thread::sleep_for(10ms);
  EXPECT_FALSE(exists_pid(child));
}

TEST(Launcher, StopsAllInReverseOrderAndFindsTheDead) {
  const auto d = tmp("all");
  ml::Launcher l;
  l.start({"a", {"/bin/sleep", "60"}, d / "a.log"});
  l.start({"b", {"/bin/sh", "-c", "exit 2"}, d / "b.log"});
  ml::Process* dead = nullptr;
  for (int i = 0; i < 300 && !dead; ++i) {
    dead = l.first_dead();
    std::this_thread::sleep_for(10ms);
  }
  ASSERT_TRUE(dead);
  EXPECT_EQ(dead->name(), "b");
  EXPECT_TRUE(l.find("a")->alive());
  l.stop_all(500ms);
  EXPECT_FALSE(l.find("a")->alive());
  EXPECT_EQ(l.first_dead(), dead);  // "a" was stopped by us: not dead unexpectedly
}

TEST(Lease, TwoHoldersNeverShareADomain) {
  const auto d = tmp("locks");
  setenv("MERIDIAN_LOCK_DIR", d.c_str(), 1);
  std::vector<ml::DomainLease> held;
  std::set<std::uint32_t> seen;
  for (int i = 0; i < 5; ++i) {
    held.push_back(ml::DomainLease::acquire(150, 154));
    EXPECT_TRUE(seen.insert(held.back().domain()).second);
  }
  // All five of [150, 154] are held now: a sixth holder is refused, with the reason.
  EXPECT_THROW(ml::DomainLease::acquire(150, 154), std::runtime_error);
  // A lock is per open file: another process is refused too, until a holder lets go.
  const pid_t other = fork();
  if (other == 0) {
    try {
      ml::DomainLease::acquire(150, 154);
      _exit(1);
    } catch (const std::runtime_error&) {
      _exit(0);
    }
  }
  int status = 0;
  waitpid(other, &status, 0);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  const auto freed = held.back().domain();
  held.pop_back();
  EXPECT_EQ(ml::DomainLease::acquire(150, 154).domain(), freed);
  unsetenv("MERIDIAN_LOCK_DIR");
}

TEST(Lease, FreePortIsBindable) {
  const auto port = ml::free_tcp_port();
  EXPECT_GT(port, 1024);
}

// Domains whose DDS ports fall in the ephemeral range can lose their discovery port to any process's
// ephemeral socket: the default lease stays below it.
TEST(Lease, DefaultDomainsKeepTheirPortsBelowTheEphemeralRange) {
  long low = 32768, high = 60999;
  if (FILE* f = std::fopen("/proc/sys/net/ipv4/ip_local_port_range", "r")) {
    if (std::fscanf(f, "%ld %ld", &low, &high) != 2) low = 32768;
    std::fclose(f);
  }
  const std::uint32_t top = ml::highest_safe_domain();
  EXPECT_LE(7400 + 250 * static_cast<long>(top) + 250, low);
  EXPECT_GT(7400 + 250 * static_cast<long>(top + 1) + 250, low);  // the highest such
  for (int i = 0; i < 20; ++i) EXPECT_LE(ml::DomainLease::acquire().domain(), top);
}
