// Process-wide stop: SIGINT and SIGTERM are taken by a thread of their own (sigwait), never by an
// asynchronous handler, so that a stop can wake every wait at once: the DDS WaitSets of node::Waiter
// through their guard conditions, condition variables through callbacks, and sockets through stop_fd().
#pragma once
#include <chrono>
#include <functional>

namespace meridian::node {

/// Blocks SIGINT and SIGTERM in the calling thread (and so in every thread it starts later) and starts
/// the thread that handles them. Call first in main. Children started by the launcher get the default
/// mask back before exec.
void install_stop();
bool stop_requested();
/// Stops the process's loops as a signal would. Any thread.
void request_stop();
/// An eventfd that becomes readable once stop is requested (for poll() on sockets); never reset.
int stop_fd();

/// Sleeps, waking at once on stop; false when stopped.
bool sleep_for(std::chrono::nanoseconds d);

/// Registration of something to wake on stop (a guard condition, a condition variable). The callback is
/// called once, on the thread that requests the stop; when stop was requested already it runs at once.
class StopCallback {
 public:
  explicit StopCallback(std::function<void()> on_stop);
  ~StopCallback();
  StopCallback(const StopCallback&) = delete;
  StopCallback& operator=(const StopCallback&) = delete;

 private:
  int id_;
};

}  // namespace meridian::node
