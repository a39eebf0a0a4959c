// fork/exec with a process group and a parent-death signal per child.
#include "launch/launcher.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <thread>

namespace meridian::launch {

std::string Exit::text() const {
  if (exited) return "exit code " + std::to_string(code);
  return std::string("killed by signal ") + std::to_string(signal) + " (" + strsignal(signal) + ")";
}

namespace {
Exit decode(int status) {
  Exit e;
  if (WIFEXITED(status)) {
    e.exited = true;
    e.code = WEXITSTATUS(status);
  } else if (WIFSIGNALED(status)) {
    e.signal = WTERMSIG(status);
  }
  return e;
}
}  // namespace

Process::Process(ProcessSpec spec) : spec_(std::move(spec)) {}
Process::~Process() { stop(std::chrono::milliseconds(2000)); }

void Process::start() {
  if (pid_ > 0 && alive()) return;
  std::vector<char*> args;
  for (auto& a : spec_.argv) args.push_back(a.data());
  args.push_back(nullptr);
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("cannot start " + spec_.name + ": fork: " + std::strerror(errno));
  if (pid == 0) {
    // The child: its own process group (so a stop reaches anything it starts), SIGKILL when the launcher
    // dies, default signals (the launcher blocks SIGINT/SIGTERM for its own stop thread).
    setpgid(0, 0);
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(127);  // the launcher died before the line above
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, nullptr);
    ::signal(SIGPIPE, SIG_DFL);
    const int fd = open(spec_.log.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (fd >= 0) {
      dup2(fd, 1);
      dup2(fd, 2);
    }
    const int null = open("/dev/null", O_RDONLY);
    if (null >= 0) dup2(null, 0);
    execv(args[0], args.data());
    const std::string why = std::string("exec ") + args[0] + ": " + std::strerror(errno) + "\n";
    (void)!write(2, why.data(), why.size());
    _exit(127);
  }
  setpgid(pid, pid);  // also from the parent, so the group exists before we might signal it
  pid_ = pid;
  ++starts_;
  exit_.reset();
  ended_by_us_ = false;
}

bool Process::alive() {
  if (pid_ <= 0) return false;
  int status = 0;
  const pid_t r = waitpid(pid_, &status, WNOHANG);
  if (r == pid_) {
    exit_ = decode(status);
    kill(-pid_, SIGKILL);  // anything it left in its group
    pid_ = -1;
    return false;
  }
  return true;
}

void Process::signal(int sig) {
  if (pid_ <= 0) return;
  if (sig == SIGKILL || sig == SIGTERM || sig == SIGINT) ended_by_us_ = true;
  kill(-pid_, sig);
}

std::optional<Exit> Process::stop(std::chrono::milliseconds grace) {
  if (pid_ <= 0) return std::nullopt;
  ended_by_us_ = true;
  kill(-pid_, SIGCONT);  // a stopped process cannot handle SIGTERM
  kill(-pid_, SIGTERM);
  const auto until = std::chrono::steady_clock::now() + grace;
  while (std::chrono::steady_clock::now() < until) {
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      exit_ = decode(status);
      kill(-pid_, SIGKILL);
      pid_ = -1;
      return exit_;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  kill(-pid_, SIGKILL);
  int status = 0;
  waitpid(pid_, &status, 0);
  exit_ = decode(status);
  pid_ = -1;
  return exit_;
}

Launcher::~Launcher() { stop_all(std::chrono::milliseconds(2000)); }

Process& Launcher::add(ProcessSpec spec) {
  procs_.push_back(std::make_unique<Process>(std::move(spec)));
  return *procs_.back();
}

Process& Launcher::start(ProcessSpec spec) {
  auto& p = add(std::move(spec));
  p.start();
  return p;
}

Process* Launcher::find(const std::string& name) {
  for (auto& p : procs_)
    if (p->name() == name) return p.get();
  return nullptr;
}

void Launcher::stop_all(std::chrono::milliseconds grace) {
  for (auto it = procs_.rbegin(); it != procs_.rend(); ++it) (*it)->stop(grace);
}

Process* Launcher::first_dead() {
  for (auto& p : procs_) {
    if (p->starts() > 0 && !p->alive() && p->exit() && !p->ended_by_us()) return p.get();
  }
  return nullptr;
}

std::map<std::string, pid_t> processes_naming(const std::string& text, const std::set<std::string>& except) {
  namespace fs = std::filesystem;
  std::map<std::string, pid_t> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator("/proc", ec)) {
    const std::string pid = e.path().filename();
    if (pid.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream in(e.path() / "cmdline");
    const std::string cmd((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (cmd.find(text) == std::string::npos) continue;
    const std::string exe = fs::path(cmd.substr(0, cmd.find('\0'))).filename();
    if (except.count(exe)) continue;
    std::ifstream stat(e.path() / "stat");
    const std::string st((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
    if (st.find(") Z") != std::string::npos) continue;  // a zombie: gone
    out[exe] = std::stoi(pid);
  }
  return out;
}

}  // namespace meridian::launch
