// One allocator of DDS domains and TCP ports for everything that starts processes on a shared machine
// (tests, scenario runs, benchmarks): a domain is held by an exclusive lock on a file under
// /tmp/meridian-locks (or $MERIDIAN_LOCK_DIR) for as long as its holder lives, so two test runs at once never
// share one; TCP ports are probed by binding.
#pragma once
#include <cstdint>
#include <string>

namespace meridian::launch {

class DomainLease {
 public:
  /// Locks a free domain in [first, last] (a random start, so concurrent runs spread). Throws
  /// std::runtime_error when every domain is held. `last` 0: the highest domain whose DDS ports lie below
  /// this machine's ephemeral port range (highest_safe_domain()).
  static DomainLease acquire(std::uint32_t first = 20, std::uint32_t last = 0);
  DomainLease(DomainLease&& other) noexcept;
  DomainLease& operator=(DomainLease&& other) noexcept;
  DomainLease(const DomainLease&) = delete;
  DomainLease& operator=(const DomainLease&) = delete;
  ~DomainLease();
  std::uint32_t domain() const { return domain_; }

 private:
  DomainLease(std::uint32_t domain, int fd) : domain_(domain), fd_(fd) {}
  std::uint32_t domain_ = 0;
  int fd_ = -1;
};

/// The highest DDS domain whose well-known ports (Fast DDS's 7400 + 250 per domain, 250 ports each) lie
/// below the kernel's ephemeral port range (/proc/sys/net/ipv4/ip_local_port_range; 32768 when it cannot
/// be read): 100 by Linux's default. Above it, any process's ephemeral socket (a UDP sender, a TCP client)
/// may hold a domain's discovery port, and that domain's participants then find only some of each other
/// (seen twice: a lockstep run on domain 117 and one on 118 whose processes never all met).
std::uint32_t highest_safe_domain();

/// A TCP port on 127.0.0.1 that nothing is bound to now (the kernel's choice of an ephemeral port).
std::uint16_t free_tcp_port();

}  // namespace meridian::launch
