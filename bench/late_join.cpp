// A late-joining reader of the control class against a writer that has already written N samples: how long
// until the new reader has its first sample, and how long its process hears nothing else meanwhile.
//
// Why: Debian 12's Fast DDS 2.9.1 walks, on a new reliable reader's first heartbeat from a matched writer,
// every sequence number the writer ever wrote, one at a time (StatefulReader::NotifyChanges; fixed upstream
// as CVE-2025-65016, not in Debian's 2.9.1+ds-1+deb12u2), on the receive thread and under the reader's
// lock. A station's 20 Hz writers write 1.73 million samples a day, so a process restarted after days
// (a monitor, a servo) starts deaf for a time that grows with its peers' uptime. This measures it.
//
//   late_join --profiles P --domain D --samples 1000,100000,1000000
// runs, for each N: a writer participant (this process) writes N samples on topic A with nobody reading,
// then writes A and B once a millisecond while a reader process (this binary, `join`) starts, reads B
// (a writer it joins early, few samples), then makes its reader of A and measures:
//   first_a_s   from making the reader of A to taking its first sample;
//   create_a_s  the time making that reader took;
//   b_gap_s     the longest time between two samples of B taken meanwhile (1 ms when nothing stalls).
// Prints one JSON object with a row per N.
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>
#include <CLI/CLI.hpp>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "clockPubSubTypes.h"
#include "dds/participant.hpp"
#include "node/cli.hpp"

extern char** environ;

namespace msg = meridian::msg;
namespace fdds = eprosima::fastdds::dds;
namespace md = meridian::dds;
using clk = std::chrono::steady_clock;
using namespace std::chrono_literals;

namespace {

constexpr const char* kTopicA = "bench/late_join/a";
constexpr const char* kTopicB = "bench/late_join/b";

double seconds(clk::duration d) { return std::chrono::duration<double>(d).count(); }

/// The benchmark's topics are not station topics: opened with the Fast DDS API on the control class's
/// profiles, so that what is measured is the control class.
fdds::Topic* open_topic(md::Participant& p, const char* name) {
  fdds::TypeSupport type(new msg::ClockTickPubSubType());
  type.register_type(p.raw());
  auto* t = p.raw()->create_topic(name, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  if (!t) throw std::runtime_error(std::string("cannot open topic ") + name);
  return t;
}

fdds::DataWriter* open_writer(md::Participant& p, fdds::Topic* t) {
  auto* w = p.raw_publisher()->create_datawriter_with_profile(t, md::writer_profile(md::QosClass::kControl));
  if (!w) throw std::runtime_error("cannot create a writer");
  return w;
}

fdds::DataReader* open_reader(md::Participant& p, fdds::Topic* t) {
  auto* r = p.raw_subscriber()->create_datareader_with_profile(
      t, md::reader_profile(md::QosClass::kControl, md::ReaderDepth::kClass));
  if (!r) throw std::runtime_error("cannot create a reader");
  return r;
}

bool take_one(fdds::DataReader* r) {
  msg::ClockTick s;
  fdds::SampleInfo info;
  bool any = false;
  while (r->take_next_sample(&s, &info) == ReturnCode_t::RETCODE_OK) any = any || info.valid_data;
  return any;
}

/// The reader process: B first (heard), then A; prints {"first_a_s", "create_a_s", "b_gap_s"}.
int join(const std::string& profiles, int domain, double limit_s) {
  md::Participant p(profiles, static_cast<std::uint32_t>(domain), "late-join-reader");
  auto* b = open_reader(p, open_topic(p, kTopicB));
  const auto start = clk::now();
  while (!take_one(b)) {
    if (clk::now() - start > 30s) {
      std::fprintf(stderr, "late_join: no sample of B within 30 s\n");
      return 1;
    }
    std::this_thread::sleep_for(200us);
  }
  auto* ta = open_topic(p, kTopicA);
  const auto t0 = clk::now();
  auto* a = open_reader(p, ta);
  const auto t1 = clk::now();
  clk::time_point first_a{}, last_b = clk::now();
  double gap = 0;
  // Until A's first sample and one more second (a stall may come after it), or the limit.
  while (clk::now() - t0 < std::chrono::duration<double>(limit_s)) {
    const auto now = clk::now();
    if (take_one(b)) {
      gap = std::max(gap, seconds(now - last_b));
      last_b = now;
    }
    if (first_a == clk::time_point{} && take_one(a)) first_a = now;
    if (first_a != clk::time_point{} && now - first_a > 1s) break;
    std::this_thread::sleep_for(200us);
  }
  gap = std::max(gap, seconds(clk::now() - last_b));
  std::printf("{\"first_a_s\": %.6f, \"create_a_s\": %.6f, \"b_gap_s\": %.6f}\n",
              first_a == clk::time_point{} ? -1.0 : seconds(first_a - t0), seconds(t1 - t0), gap);
  return first_a == clk::time_point{} ? 1 : 0;
}

/// Runs argv, returning its standard output (the reader's JSON line).
std::string run_child(const std::vector<std::string>& args) {
  int fds[2];
  if (pipe(fds) != 0) throw std::runtime_error("pipe");
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, fds[1], STDOUT_FILENO);
  posix_spawn_file_actions_addclose(&fa, fds[0]);
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, "/proc/self/exe", &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  close(fds[1]);
  if (rc != 0) {
    close(fds[0]);
    throw std::runtime_error("cannot start " + args[0]);
  }
  std::string out;
  char buf[512];
  for (ssize_t n; (n = read(fds[0], buf, sizeof buf)) > 0;) out.append(buf, static_cast<std::size_t>(n));
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) throw std::runtime_error("the reader process failed");
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"late_join"};
  std::string role = "write", profiles;
  int domain = 0;
  double limit_s = 120;
  std::vector<long> samples{1000, 100000, 1000000};
  app.add_option("role", role)->check(CLI::IsMember({"write", "join"}));
  app.add_option("--profiles", profiles)->required();
  app.add_option("--domain", domain)->required()->check(CLI::Range(0, 232));
  app.add_option("--samples", samples, "samples written on A before the reader joins")
      ->delimiter(',')
      ->check(CLI::Range(1L, 100000000L));
  app.add_option("--limit-s", limit_s, "the longest a reader waits for its first sample")
      ->check(CLI::Range(1.0, 3600.0));
  if (const int rc = meridian::node::parse_command_line(app, argc, argv); rc >= 0) return rc;
  try {
    if (role == "join") return join(profiles, domain, limit_s);
    std::string rows;
    for (const long n : samples) {
      md::Participant p(profiles, static_cast<std::uint32_t>(domain), "late-join-writer");
      auto* a = open_writer(p, open_topic(p, kTopicA));
      auto* b = open_writer(p, open_topic(p, kTopicB));
      msg::ClockTick s;
      const auto w0 = clk::now();
      for (long i = 0; i < n; ++i) {
        s.tick(static_cast<std::uint64_t>(i));
        a->write(&s);
      }
      const double write_s = seconds(clk::now() - w0);
      std::atomic<bool> done{false};
      std::thread pace([&] {
        msg::ClockTick t;
        for (std::uint64_t i = 0; !done.load(); ++i) {
          t.tick(i);
          a->write(&t);
          b->write(&t);
          std::this_thread::sleep_for(1ms);
        }
      });
      std::string out;
      try {
        out = run_child({argv[0], "join", "--profiles", profiles, "--domain", std::to_string(domain),
                         "--limit-s", std::to_string(limit_s)});
      } catch (...) {
        done = true;
        pace.join();
        throw;
      }
      done = true;
      pace.join();
      while (!out.empty() && (out.back() == '\n' || out.back() == '}')) out.pop_back();
      char head[160];
      std::snprintf(head, sizeof head, "%s{\"samples\": %ld, \"write_s\": %.3f, ", rows.empty() ? "" : ", ",
                    n, write_s);
      rows += head + out.substr(out.find('{') + 1) + "}";
      std::fprintf(stderr, "late_join: %ld samples before: %s}\n", n, out.c_str());
    }
    std::printf("{\"class\": \"control\", \"rows\": [%s]}\n", rows.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "late_join: %s\n", e.what());
    return 1;
  }
  return 0;
}
