// The control path's real-time levers as a station runs them: the gateway and the servo asked for
// SCHED_FIFO, locked memory and a CPU get them on every thread (Fast DDS's included) where the machine
// permits, and where it does not (capabilities dropped) the servo says what was refused and why, runs at
// normal priority, and still takes commands.
#include <sched.h>
#include <sys/wait.h>
#include <unistd.h>

#include "harness.hpp"

namespace {
struct ThreadSched {
  int policy = -1;
  int priority = -1;
  std::string cpus;
};

/// Every thread of `pid`: its policy and real-time priority (/proc/PID/task/TID/stat fields 41 and 40) and
/// its allowed CPUs.
std::vector<ThreadSched> threads_of(pid_t pid) {
  std::vector<ThreadSched> out;
  std::error_code ec;
  for (const auto& t : fs::directory_iterator("/proc/" + std::to_string(pid) + "/task", ec)) {
    const std::string stat = read_text(t.path() / "stat");
    const auto close = stat.rfind(')');
    if (close == std::string::npos) continue;
    std::istringstream rest(stat.substr(close + 2));
    std::vector<std::string> f;
    for (std::string w; rest >> w;) f.push_back(w);
    if (f.size() < 39) continue;
    ThreadSched s;
    s.priority = std::stoi(f[40 - 3]);
    s.policy = std::stoi(f[41 - 3]);
    std::istringstream status(read_text(t.path() / "status"));
    for (std::string line; std::getline(status, line);)
      if (line.rfind("Cpus_allowed_list:", 0) == 0) s.cpus = line.substr(line.find_first_not_of(" \t", 18));
    out.push_back(s);
  }
  return out;
}

/// VmLck of /proc/PID/status in kB (-1 when absent).
long locked_kb(pid_t pid) {
  std::istringstream status(read_text("/proc/" + std::to_string(pid) + "/status"));
  for (std::string line; std::getline(status, line);)
    if (line.rfind("VmLck:", 0) == 0) return std::stol(line.substr(6));
  return -1;
}

/// Whether this machine lets a process of ours run SCHED_FIFO (a child tries, so the test itself is left
/// as it was).
bool fifo_permitted() {
  const pid_t c = fork();
  if (c == 0) {
    sched_param p{};
    p.sched_priority = 1;
    _exit(sched_setscheduler(0, SCHED_FIFO, &p) == 0 ? 0 : 1);
  }
  int st = 0;
  waitpid(c, &st, 0);
  return WIFEXITED(st) && WEXITSTATUS(st) == 0;
}

bool servo_takes(const LocalStation& st, const std::string& args) {
  CmdResult r;
  for (int i = 0; i < 5; ++i) {
    r = run(st.ctl() + "mode MANUAL_POSITION " + args + " --wait 3");
    if (r.rc == 0 && r.out.find("DONE") != std::string::npos) return true;
  }
  ADD_FAILURE() << "mode MANUAL_POSITION " << args << ": " << r.out;
  return false;
}
}  // namespace

TEST(Realtime, TheControlPathRunsSchedFifoWherePermittedAndSaysWhatWasRefusedWhereNot) {
  LocalStation st("realtime");
  const std::string port = std::to_string(meridian::launch::free_tcp_port());
  st.start("meridian-sim", {"--clock", "real", "--port", port, "--initial-deg", "0", "0"});
  const bool permitted = fifo_permitted();
  if (permitted) {
    auto& gw = st.start("meridian-gateway", {"--port", port, "--realtime", "11", "--lock-memory"});
    auto& servo =
        st.start("meridian-servo", {"--clock", "real", "--realtime", "12", "--lock-memory", "--cpus", "0",
                                    "--stats", (st.dir / "servo-fifo.json").string()});
    ASSERT_TRUE(servo_takes(st, "1 0"));
    for (const auto& [p, prio] : {std::pair{&gw, 11}, std::pair{&servo, 12}}) {
      const auto threads = threads_of(p->pid());
      ASSERT_GE(threads.size(), 3u) << "the DDS threads are there";
      for (const auto& t : threads) {
        EXPECT_EQ(t.policy, SCHED_FIFO) << p->pid();
        EXPECT_EQ(t.priority, prio) << p->pid();
      }
      EXPECT_GT(locked_kb(p->pid()), 0) << "memory locked";
    }
    for (const auto& t : threads_of(servo.pid())) EXPECT_EQ(t.cpus, "0");
    ASSERT_TRUE(servo.stop());
    const json s = json::parse(read_text(st.dir / "servo-fifo.json"));
    EXPECT_EQ(s["realtime"]["policy"], "fifo");
    EXPECT_EQ(s["realtime"]["priority"], 12);
    EXPECT_TRUE(s["realtime"]["memory_locked"].get<bool>());
    EXPECT_EQ(s["realtime"]["cpus"], json::array({0}));
    EXPECT_TRUE(s["realtime"]["refused"].empty());
    EXPECT_GT(s["iterations"].get<int>(), 0);
  } else {
    std::printf("this machine refuses SCHED_FIFO to the test itself: the refused half only\n");
    st.start("meridian-gateway", {"--port", port});
  }

  // The same servo where the capabilities are dropped: it starts, names both refusals, and runs.
  meridian::launch::ProcessSpec spec;
  spec.name = "meridian-servo-unprivileged";
  spec.argv = {"/usr/bin/setpriv",
               "--bounding-set=-sys_nice,-ipc_lock",
               "--inh-caps=-sys_nice,-ipc_lock",
               kBin + "/meridian-servo",
               "--station",
               st.station,
               "--domain",
               st.domain(),
               "--clock",
               "real",
               "--realtime",
               "12",
               "--lock-memory",
               "--stats",
               (st.dir / "servo-refused.json").string()};
  spec.log = st.dir / "servo-refused.log";
  auto& unpriv = st.procs.start(spec);
  ASSERT_TRUE(servo_takes(st, "0.5 0"));
  for (const auto& t : threads_of(unpriv.pid())) EXPECT_EQ(t.policy, SCHED_OTHER);
  EXPECT_EQ(locked_kb(unpriv.pid()), 0);
  ASSERT_TRUE(unpriv.stop());
  const json s = json::parse(read_text(st.dir / "servo-refused.json"));
  EXPECT_EQ(s["realtime"]["policy"], "other");
  EXPECT_FALSE(s["realtime"]["memory_locked"].get<bool>());
  ASSERT_EQ(s["realtime"]["refused"].size(), 2u) << s["realtime"].dump();
  const std::string refused = s["realtime"]["refused"].dump();
  EXPECT_NE(refused.find("mlockall"), std::string::npos) << refused;
  EXPECT_NE(refused.find("SCHED_FIFO 12: sched_setscheduler: Operation not permitted (needs CAP_SYS_NICE"),
            std::string::npos)
      << refused;
  EXPECT_GT(s["iterations"].get<int>(), 0);
  const std::string log = read_text(st.dir / "servo-refused.log");
  EXPECT_EQ(count_of(log, "refused by this machine, running without it"), 2u) << log;
  EXPECT_NE(log.find("real time, normal scheduling"), std::string::npos) << log;
}
