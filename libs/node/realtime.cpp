// Real-time levers.
#include "node/realtime.hpp"

#include <sched.h>
#include <sys/mman.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>

#include <fmt/format.h>
#include <fmt/ranges.h>

#ifndef MCL_ONFAULT
#define MCL_ONFAULT 4
#endif

namespace meridian::node {

namespace {
constexpr int kMaxCpu = 1023;

int parse_cpu(const std::string& s, const std::string& whole) {
  if (s.empty() || s.find_first_not_of("0123456789") != std::string::npos || s.size() > 4)
    throw std::invalid_argument(fmt::format("CPU list \"{}\": \"{}\" is not a CPU number", whole, s));
  const int v = std::stoi(s);
  if (v > kMaxCpu)
    throw std::invalid_argument(fmt::format("CPU list \"{}\": CPU {} is beyond {}", whole, v, kMaxCpu));
  return v;
}
}  // namespace

std::vector<int> parse_cpu_list(const std::string& text) {
  std::vector<int> out;
  if (text.empty()) throw std::invalid_argument("CPU list is empty");
  std::size_t start = 0;
  while (start <= text.size()) {
    const auto comma = text.find(',', start);
    const std::string item =
        text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const auto dash = item.find('-');
    if (dash == std::string::npos) {
      out.push_back(parse_cpu(item, text));
    } else {
      const int lo = parse_cpu(item.substr(0, dash), text), hi = parse_cpu(item.substr(dash + 1), text);
      if (hi < lo)
        throw std::invalid_argument(fmt::format("CPU list \"{}\": range \"{}\" is reversed", text, item));
      for (int c = lo; c <= hi; ++c) out.push_back(c);
    }
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

RealtimeOutcome apply_realtime(const RealtimeRequest& request) {
  RealtimeOutcome o;
  if (!request.cpus.empty()) {
    cpu_set_t set;
    CPU_ZERO(&set);
    for (const int c : request.cpus) CPU_SET(c, &set);
    if (sched_setaffinity(0, sizeof set, &set) == 0) {
      o.cpus = request.cpus;
    } else {
      o.refused.push_back(
          fmt::format("CPUs {}: sched_setaffinity: {}", fmt::join(request.cpus, ","), std::strerror(errno)));
    }
  }
  if (request.lock_memory) {
    // MCL_ONFAULT: a page is locked when first touched, so the reserved but untouched stacks of Fast DDS's
    // threads do not become resident; without it (kernels before 4.4) everything mapped is.
    if (mlockall(MCL_CURRENT | MCL_FUTURE | MCL_ONFAULT) == 0 || mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
      o.memory_locked = true;
    } else {
      const int e = errno;
      o.refused.push_back(fmt::format(
          "memory lock: mlockall: {}{}", std::strerror(e),
          e == ENOMEM || e == EPERM ? " (needs CAP_IPC_LOCK, or an RLIMIT_MEMLOCK above the process's size)"
                                    : ""));
    }
  }
  if (request.priority > 0) {
    sched_param p{};
    p.sched_priority = request.priority;
    if (sched_setscheduler(0, SCHED_FIFO, &p) == 0) {
      o.fifo = true;
      o.priority = request.priority;
    } else {
      const int e = errno;
      o.refused.push_back(fmt::format(
          "SCHED_FIFO {}: sched_setscheduler: {}{}", request.priority, std::strerror(e),
          e == EPERM ? fmt::format(" (needs CAP_SYS_NICE, or an RLIMIT_RTPRIO of {})", request.priority)
                     : ""));
    }
  }
  return o;
}

std::string RealtimeOutcome::json() const {
  std::string refused_json = "[";
  for (std::size_t i = 0; i < refused.size(); ++i) {
    if (i) refused_json += ",";
    refused_json += "\"";
    for (const char c : refused[i]) {
      if (c == '"' || c == '\\') refused_json += '\\';
      refused_json += c;
    }
    refused_json += "\"";
  }
  refused_json += "]";
  return fmt::format(R"({{"policy":"{}","priority":{},"memory_locked":{},"cpus":[{}],"refused":{}}})",
                     fifo ? "fifo" : "other", priority, memory_locked ? "true" : "false",
                     fmt::join(cpus, ","), refused_json);
}

std::string RealtimeOutcome::summary() const {
  std::string s = fifo ? fmt::format("SCHED_FIFO {}", priority) : "normal scheduling";
  if (memory_locked) s += ", memory locked";
  if (!cpus.empty()) s += fmt::format(", CPUs {}", fmt::join(cpus, ","));
  return s;
}

}  // namespace meridian::node
