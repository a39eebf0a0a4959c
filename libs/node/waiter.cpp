// WaitSet with a notify and a stop guard.
#include "node/waiter.hpp"

#include <fastdds/dds/core/condition/StatusCondition.hpp>
#include <fastdds/dds/core/status/StatusMask.hpp>

namespace meridian::node {

namespace fdds = eprosima::fastdds::dds;

Waiter::Waiter() {
  waitset_.attach_condition(notify_guard_);
  waitset_.attach_condition(stop_guard_);
  on_stop_ = std::make_unique<StopCallback>([this] { stop_guard_.set_trigger_value(true); });
}

Waiter::~Waiter() {
  on_stop_.reset();
  for (auto* c : attached_) waitset_.detach_condition(*c);
  waitset_.detach_condition(notify_guard_);
  waitset_.detach_condition(stop_guard_);
}

void Waiter::attach(fdds::DataReader* reader) {
  if (!reader) return;
  fdds::StatusCondition& c = reader->get_statuscondition();
  c.set_enabled_statuses(fdds::StatusMask::data_available());
  waitset_.attach_condition(c);
  attached_.push_back(&c);
}

void Waiter::notify() { notify_guard_.set_trigger_value(true); }

Wake Waiter::wait_until(std::chrono::steady_clock::time_point deadline) {
  if (stop_requested()) return Wake::kStop;
  if (hook_) hook_();
  const auto left = deadline - std::chrono::steady_clock::now();
  if (left <= std::chrono::steady_clock::duration::zero()) return Wake::kTimeout;
  const auto s = std::chrono::duration_cast<std::chrono::seconds>(left);
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(left - s);
  fdds::ConditionSeq active;
  const auto rc = waitset_.wait(active, eprosima::fastrtps::Duration_t(static_cast<std::int32_t>(s.count()),
                                                                       static_cast<std::uint32_t>(ns.count())));
  if (stop_requested()) return Wake::kStop;
  if (rc != eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) return Wake::kTimeout;
  bool notified = false, data = false;
  for (auto* c : active) {
    if (c == &notify_guard_) {
      notified = true;
      notify_guard_.set_trigger_value(false);
    } else if (c != &stop_guard_) {
      data = true;
    }
  }
  return data ? Wake::kData : notified ? Wake::kNotified : Wake::kTimeout;
}

}  // namespace meridian::node
