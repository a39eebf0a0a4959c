// Lock files for domains; bind-probing for ports.
#include "launch/lease.hpp"

#include <fcntl.h>
#include <netinet/in.h>
#include <sys/file.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <stdexcept>
#include <string>

namespace meridian::launch {

namespace {
std::string lock_dir() {
  const char* env = std::getenv("MERIDIAN_LOCK_DIR");  // tests of the allocator use their own
  return env && *env ? env : "/tmp/meridian-locks";
}

int lock(const std::string& name) {
  const std::string dir = lock_dir();
  ::mkdir(dir.c_str(), 01777);
  ::chmod(dir.c_str(), 01777);
  const std::string path = dir + "/" + name;
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
  if (fd < 0) return -1;
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}
}  // namespace

std::uint32_t highest_safe_domain() {
  long low = 32768;
  if (FILE* f = std::fopen("/proc/sys/net/ipv4/ip_local_port_range", "r")) {
    long a = 0, b = 0;
    if (std::fscanf(f, "%ld %ld", &a, &b) == 2 && a > 0) low = a;
    std::fclose(f);
  }
  const long d = (low - 7400 - 250) / 250;
  return static_cast<std::uint32_t>(std::clamp(d, 0L, 232L));
}

DomainLease DomainLease::acquire(std::uint32_t first, std::uint32_t last) {
  if (last == 0) last = highest_safe_domain();
  if (last < first) throw std::runtime_error("empty domain range");
  std::random_device rd;
  const std::uint32_t n = last - first + 1;
  const std::uint32_t start = rd() % n;
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::uint32_t d = first + (start + i) % n;
    const int fd = lock("domain-" + std::to_string(d));
    if (fd >= 0) return DomainLease(d, fd);
  }
  throw std::runtime_error("every DDS domain in [" + std::to_string(first) + ", " + std::to_string(last) +
                           "] is held by another run (" + lock_dir() + ")");
}

DomainLease::DomainLease(DomainLease&& o) noexcept : domain_(o.domain_), fd_(o.fd_) { o.fd_ = -1; }
DomainLease& DomainLease::operator=(DomainLease&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) ::close(fd_);
    domain_ = o.domain_;
    fd_ = o.fd_;
    o.fd_ = -1;
  }
  return *this;
}
DomainLease::~DomainLease() {
  if (fd_ >= 0) ::close(fd_);
}

std::uint16_t free_tcp_port() {
  for (int attempt = 0; attempt < 64; ++attempt) {
    const int s = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (s < 0) throw std::runtime_error(std::string("socket: ") + std::strerror(errno));
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t len = sizeof a;
    if (::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
        ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &len) != 0) {
      ::close(s);
      continue;
    }
    ::close(s);
    return ntohs(a.sin_port);
  }
  throw std::runtime_error("cannot find a free TCP port");
}

}  // namespace meridian::launch
