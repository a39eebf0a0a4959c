// One allocator of DDS domains and TCP ports for everything that starts processes on a shared machine
// (tests, scenario runs, benchmarks): a domain is held by an exclusive lock on a file under
// /tmp/meridian-locks (or $MERIDIAN_LOCK_DIR) for as long as its holder lives, so two test runs at once never share one; TCP
// ports are probed by binding.
#pragma once
#include <cstdint>
#include <string>

namespace meridian::launch {

class DomainLease {
 public:
  /// Locks a free domain in [first, last] (a random start, so concurrent runs spread). Throws
  /// std::runtime_error when every domain is held.
  static DomainLease acquire(std::uint32_t first = 20, std::uint32_t last = 220);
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

/// A TCP port on 127.0.0.1 that nothing is bound to now (the kernel's choice of an ephemeral port).
std::uint16_t free_tcp_port();

}  // namespace meridian::launch
