// A DDS WaitSet over a loop's readers and a guard condition, so that a loop thread sleeps until data
// arrives, its deadline passes, someone notifies it, or the process stops: no sleep-polling.
#pragma once
#include <fastdds/dds/core/condition/GuardCondition.hpp>
#include <fastdds/dds/core/condition/WaitSet.hpp>

#include <chrono>
#include <functional>
#include <memory>
#include <vector>

#include "dds/participant.hpp"
#include "node/stop.hpp"

namespace meridian::node {

enum class Wake : std::uint8_t { kData = 0, kTimeout = 1, kNotified = 2, kStop = 3 };

class Waiter {
 public:
  Waiter();
  ~Waiter();
  Waiter(const Waiter&) = delete;
  Waiter& operator=(const Waiter&) = delete;

  /// Wakes on the reader's DATA_AVAILABLE. The reader must outlive the waiter.
  template <class T>
  Waiter& add(const meridian::dds::Reader<T>& reader) {
    attach(reader.raw());
    return *this;
  }
  /// Blocks until one of the readers has data, notify(), stop, or the deadline (monotonic clock).
  Wake wait_until(std::chrono::steady_clock::time_point deadline);
  Wake wait_for(std::chrono::steady_clock::duration d) {
    return wait_until(std::chrono::steady_clock::now() + d);
  }
  /// Wakes the waiting thread (from any thread).
  void notify();
  /// Runs before every wait (the node sends stream samples again to late readers here).
  void set_hook(std::function<void()> hook) { hook_ = std::move(hook); }

 private:
  void attach(eprosima::fastdds::dds::DataReader* reader);
  eprosima::fastdds::dds::WaitSet waitset_;
  eprosima::fastdds::dds::GuardCondition notify_guard_;
  eprosima::fastdds::dds::GuardCondition stop_guard_;
  std::vector<eprosima::fastdds::dds::Condition*> attached_;
  std::unique_ptr<StopCallback> on_stop_;
  std::function<void()> hook_;
};

}  // namespace meridian::node
