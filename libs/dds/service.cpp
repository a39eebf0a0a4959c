// Stop flag and service state.
#include "dds/service.hpp"

#include <unistd.h>

#include <csignal>

namespace meridian::dds {

namespace {
std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop.store(true); }
std::string host_name() {
  char buf[256] = {};
  if (gethostname(buf, sizeof buf - 1) != 0) return "unknown";
  return buf;
}
}  // namespace

void install_stop_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}
bool stop_requested() { return g_stop.load(); }
void request_stop() { g_stop.store(true); }

ServiceStateWriter::ServiceStateWriter(Participant& participant, const std::string& antenna,
                                       const std::string& service, const meridian::time::Clock& clock)
    : writer_(
          participant.writer<meridian::msg::ServiceStatePubSubType>(topic::kServiceState, QosClass::kState)),
      clock_(clock) {
  last_.antenna(antenna);
  last_.service(service);
  last_.host(host_name());
  last_.pid(static_cast<std::int32_t>(getpid()));
}

void ServiceStateWriter::set(meridian::msg::ServiceStateKind state, const std::string& reason, bool force) {
  if (written_ && !force && last_.state() == state && last_.reason() == reason) return;
  last_.state(state);
  last_.reason(reason);
  last_.tai_ns(clock_.now());
  last_.seq(last_.seq() + 1);
  writer_.write(last_);
  written_ = true;
}

}  // namespace meridian::dds
