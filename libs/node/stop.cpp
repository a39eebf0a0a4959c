// Signals on their own thread; stop callbacks.
#include "node/stop.hpp"

#include <poll.h>
#include <pthread.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdint>
#include <map>
#include <mutex>
#include <thread>

namespace meridian::node {

namespace {
struct Registry {
  std::mutex mutex;
  std::map<int, std::function<void()>> callbacks;
  int next_id = 1;
  std::atomic<bool> stopped{false};
  int fd = eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
};
Registry& registry() {
  static Registry r;
  return r;
}
}  // namespace

void request_stop() {
  auto& r = registry();
  // Under the lock, so that a callback's owner cannot be destroyed while it runs.
  std::lock_guard lock(r.mutex);
  if (r.stopped.exchange(true)) return;
  const std::uint64_t one = 1;
  if (r.fd >= 0) (void)!write(r.fd, &one, sizeof one);
  for (auto& [id, cb] : r.callbacks) cb();
}

bool sleep_for(std::chrono::nanoseconds d) {
  if (stop_requested()) return false;
  pollfd p{stop_fd(), POLLIN, 0};
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(d).count();
  const auto until = std::chrono::steady_clock::now() + d;
  if (ms > 0) ::poll(&p, 1, static_cast<int>(ms));
  // poll() counts whole milliseconds; the rest is slept on the clock.
  if (!stop_requested()) std::this_thread::sleep_until(until);
  return !stop_requested();
}

bool stop_requested() { return registry().stopped.load(); }
int stop_fd() { return registry().fd; }

void install_stop() {
  static std::once_flag once;
  std::call_once(once, [] {
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &set, nullptr);
    std::signal(SIGPIPE, SIG_IGN);  // a peer gone is a send error, not a death
    std::thread([set] {
      int sig = 0;
      while (sigwait(&set, &sig) == 0) {
        if (sig == SIGINT || sig == SIGTERM) {
          request_stop();
          return;
        }
      }
    }).detach();
  });
}

StopCallback::StopCallback(std::function<void()> on_stop) {
  auto& r = registry();
  bool now = false;
  {
    std::lock_guard lock(r.mutex);
    id_ = r.next_id++;
    if (r.stopped.load())
      now = true;
    else
      r.callbacks[id_] = on_stop;
  }
  if (now) on_stop();
}

StopCallback::~StopCallback() {
  auto& r = registry();
  std::lock_guard lock(r.mutex);
  r.callbacks.erase(id_);
}

}  // namespace meridian::node
