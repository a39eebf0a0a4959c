// Delimited protobuf over TCP.
#include "hwlink/link.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/io/zero_copy_stream_impl_lite.h>
#include <google/protobuf/util/delimited_message_util.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace meridian::hwlink {

namespace pbio = google::protobuf::io;

namespace {
constexpr std::size_t kMaxMessage = 4 * 1024 * 1024;

sockaddr_in address(const std::string& host, std::uint16_t port) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  if (inet_pton(AF_INET, host.c_str(), &a.sin_addr) != 1)
    throw std::runtime_error("not an IPv4 address: " + host);
  return a;
}
}  // namespace

Connection::Connection(int fd) : fd_(fd) {
  const int one = 1;
  setsockopt(fd_, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
}
Connection::~Connection() { close(); }
Connection::Connection(Connection&& other) noexcept : fd_(other.fd_), in_(std::move(other.in_)) {
  other.fd_ = -1;
}
Connection& Connection::operator=(Connection&& other) noexcept {
  if (this != &other) {
    close();
    fd_ = other.fd_;
    in_ = std::move(other.in_);
    other.fd_ = -1;
  }
  return *this;
}

void Connection::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  in_.clear();
}

bool Connection::peer_gone() const {
  if (fd_ < 0) return true;
  pollfd p{fd_, POLLRDHUP, 0};
  if (::poll(&p, 1, 0) < 0) return false;  // EINTR: asked again on the next look
  return (p.revents & (POLLRDHUP | POLLHUP | POLLERR | POLLNVAL)) != 0;
}

void Connection::shutdown() {
  if (fd_ >= 0) ::shutdown(fd_, SHUT_RDWR);
}

bool Connection::send(const google::protobuf::MessageLite& message) {
  if (fd_ < 0) return false;
  std::string out;
  {
    pbio::StringOutputStream stream(&out);
    if (!google::protobuf::util::SerializeDelimitedToZeroCopyStream(message, &stream)) return false;
  }
  std::size_t done = 0;
  while (done < out.size()) {
    const ssize_t n = ::send(fd_, out.data() + done, out.size() - done, MSG_NOSIGNAL);
    if (n < 0) {
      if (errno == EINTR) continue;
      send_error_ = std::strerror(errno);
      return false;
    }
    done += static_cast<std::size_t>(n);
  }
  return true;
}

bool take_delimited(std::string& in, google::protobuf::MessageLite& message, bool& malformed,
                    std::string& error) {
  malformed = false;
  if (in.empty()) return false;
  pbio::CodedInputStream peek(reinterpret_cast<const std::uint8_t*>(in.data()),
                              static_cast<int>(std::min<std::size_t>(in.size(), 16)));
  std::uint32_t size = 0;
  if (!peek.ReadVarint32(&size)) {
    if (in.size() >= 5) {
      malformed = true;
      error = "bad length prefix";
    }
    return false;
  }
  if (size > kMaxMessage) {
    malformed = true;
    error = "message of " + std::to_string(size) + " bytes exceeds the limit";
    return false;
  }
  const auto header = static_cast<std::size_t>(peek.CurrentPosition());
  if (in.size() < header + size) return false;
  pbio::ArrayInputStream whole(in.data(), static_cast<int>(header + size));
  bool clean_eof = false;
  const bool ok = google::protobuf::util::ParseDelimitedFromZeroCopyStream(&message, &whole, &clean_eof);
  in.erase(0, header + size);
  if (!ok) {
    malformed = true;
    error = "message does not parse";
  }
  return ok;
}

ReadResult Connection::receive(google::protobuf::MessageLite& message, int timeout_ms, int wake_fd) {
  if (fd_ < 0) return ReadResult::kClosed;
  bool malformed = false;
  if (take_delimited(in_, message, malformed, error_)) return ReadResult::kMessage;
  if (malformed) return ReadResult::kError;
  char buf[65536];
  for (;;) {
    pollfd p[2] = {{fd_, POLLIN, 0}, {wake_fd, POLLIN, 0}};
    const int r = ::poll(p, wake_fd >= 0 ? 2 : 1, timeout_ms);
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) {
      error_ = std::strerror(errno);
      return ReadResult::kError;
    }
    if (r == 0 || (wake_fd >= 0 && (p[1].revents & POLLIN) && !(p[0].revents & (POLLIN | POLLHUP))))
      return ReadResult::kTimeout;
    const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
    if (n == 0) return ReadResult::kClosed;
    if (n < 0) {
      if (errno == EINTR || errno == EAGAIN) continue;
      error_ = std::strerror(errno);
      return ReadResult::kClosed;
    }
    in_.append(buf, static_cast<std::size_t>(n));
    if (take_delimited(in_, message, malformed, error_)) return ReadResult::kMessage;
    if (malformed) return ReadResult::kError;
    timeout_ms = std::min(timeout_ms, 50);  // rest of a message that has started
  }
}

int listen_tcp(const std::string& host, std::uint16_t port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) throw std::runtime_error(std::string("socket: ") + std::strerror(errno));
  const int one = 1;
  setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  const sockaddr_in a = address(host, port);
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0 || ::listen(fd, 4) != 0) {
    const std::string why = std::strerror(errno);
    ::close(fd);
    throw std::runtime_error("cannot listen on " + host + ":" + std::to_string(port) + ": " + why);
  }
  return fd;
}

int accept_tcp(int listen_fd, int timeout_ms, int wake_fd) {
  pollfd p[2] = {{listen_fd, POLLIN, 0}, {wake_fd, POLLIN, 0}};
  if (::poll(p, wake_fd >= 0 ? 2 : 1, timeout_ms) <= 0 || !(p[0].revents & POLLIN)) return -1;
  return ::accept4(listen_fd, nullptr, nullptr, SOCK_CLOEXEC);
}

int connect_tcp(const std::string& host, std::uint16_t port, int timeout_ms, std::string& error) {
  sockaddr_in a{};
  try {
    a = address(host, port);
  } catch (const std::exception& e) {
    error = e.what();
    return -1;
  }
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (fd < 0) {
    error = std::strerror(errno);
    return -1;
  }
  int r = ::connect(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a);
  if (r != 0 && errno == EINPROGRESS) {
    pollfd p{fd, POLLOUT, 0};
    r = ::poll(&p, 1, timeout_ms) == 1 ? 0 : -1;
    int so = 0;
    socklen_t len = sizeof so;
    if (r == 0 && (getsockopt(fd, SOL_SOCKET, SO_ERROR, &so, &len) != 0 || so != 0)) {
      errno = so;
      r = -1;
    }
  }
  if (r != 0) {
    error = "connect " + host + ":" + std::to_string(port) + ": " + std::strerror(errno ? errno : ETIMEDOUT);
    ::close(fd);
    return -1;
  }
  const int flags = fcntl(fd, F_GETFL);
  fcntl(fd, F_SETFL, flags & ~O_NONBLOCK);
  return fd;
}

}  // namespace meridian::hwlink
