// TCP carrier of the hardware protocol: varint-length-delimited protobuf messages in both directions,
// written and read with protobuf's delimited-message utilities.
#pragma once
#include <google/protobuf/message_lite.h>

#include <cstdint>
#include <string>

namespace meridian::hwlink {

/// Version of the hardware protocol (idl/hardware.proto) this build speaks; the Hello carries it.
constexpr std::uint32_t kProtocolVersion = 1;

enum class ReadResult : std::uint8_t { kMessage = 0, kTimeout = 1, kClosed = 2, kError = 3 };

/// One connected stream. Not thread-safe: one reader thread and one writer thread at most, each
/// using only its own half.
class Connection {
 public:
  Connection() = default;
  explicit Connection(int fd);
  ~Connection();
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;
  Connection(Connection&& other) noexcept;
  Connection& operator=(Connection&& other) noexcept;

  bool open() const { return fd_ >= 0; }
  /// Writes one delimited message; false when the peer is gone.
  bool send(const google::protobuf::MessageLite& message);
  /// Waits up to timeout_ms for one whole message. A malformed message is kError with error() set.
  /// `wake_fd` (e.g. the process's stop fd) readable ends the wait early as kTimeout.
  ReadResult receive(google::protobuf::MessageLite& message, int timeout_ms, int wake_fd = -1);
  /// Why the last receive failed (the reading thread's).
  const std::string& error() const { return error_; }
  /// Why the last send failed (the writing thread's).
  const std::string& send_error() const { return send_error_; }
  /// True when the peer has closed or reset its end, whatever is still unread: for a side that is not
  /// reading now (a sim before time starts), so that it does not keep serving a controller that is gone.
  /// Does not block and reads nothing.
  bool peer_gone() const;
  void close();
  /// Shuts the socket down so that a blocked receive in another thread returns.
  void shutdown();

 private:
  int fd_ = -1;
  std::string in_;
  std::string error_;
  std::string send_error_;
};

/// Takes one whole varint-delimited message off the front of `buffer` into `message`. Returns true when
/// one was taken; false when more bytes are needed or, with `malformed` set and `error` saying why, when
/// the bytes cannot be a message (a malformed body is consumed). Safe in the periodic path.
bool take_delimited(std::string& buffer, google::protobuf::MessageLite& message, bool& malformed,
                    std::string& error);

/// Listening socket on host:port (SO_REUSEADDR). Throws std::runtime_error naming the address.
int listen_tcp(const std::string& host, std::uint16_t port);
/// Accepts one connection within timeout_ms (sooner when `wake_fd` becomes readable); -1 when none.
int accept_tcp(int listen_fd, int timeout_ms, int wake_fd = -1);
/// Connects within timeout_ms; -1 on failure with `error` set.
int connect_tcp(const std::string& host, std::uint16_t port, int timeout_ms, std::string& error);

}  // namespace meridian::hwlink
