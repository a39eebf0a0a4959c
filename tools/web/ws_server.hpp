// The console's HTTP and WebSocket endpoint: one port serves the page's files and the WebSocket
// connections (subprotocol foxglove.websocket.v1), in the clear or over TLS. websocketpp on standalone Asio,
// kept behind this interface in a C++17 translation unit of its own (websocketpp 0.8 does not build as
// C++20). One I/O thread runs every connection; calls from other threads are posted to it.
#pragma once
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

namespace meridian::web {

struct HttpReply {
  int status = 404;
  std::string content_type = "text/plain; charset=utf-8";
  std::string body;
};

using ConnectionId = std::uint64_t;

struct ServerHandlers {
  /// A GET of `path` (the query removed), on the I/O thread.
  std::function<HttpReply(const std::string& path)> http;
  /// A WebSocket connection opened (its subprotocol selected), on the I/O thread.
  std::function<void(ConnectionId id, const std::string& remote)> open;
  std::function<void(ConnectionId id)> close;
  /// A text (binary false) or binary message, on the I/O thread.
  std::function<void(ConnectionId id, bool binary, const std::string& payload)> message;
};

struct ServerOptions {
  std::string bind = "127.0.0.1";
  std::uint16_t port = 0;  // 0: any free port (port() tells which)
  std::string subprotocol = "foxglove.websocket.v1";
  std::size_t max_connections = 64;
  /// A connection whose unsent bytes exceed this is sent nothing more until it drains (counted as
  /// dropped): a slow viewer cannot make the server hold the station's stream for it.
  std::size_t max_buffered_bytes = 8u << 20;
  std::size_t max_message_bytes = 1u << 20;  // larger client messages close the connection
  /// HTTPS and WSS on the port instead of HTTP and WS (TLS 1.2 and later): the certificate chain and its
  /// private key, PEM files; both or neither.
  std::string tls_cert, tls_key;
};

class WsServer {
 public:
  /// Listens at once; throws std::runtime_error naming the address when it cannot, or the file when a TLS
  /// certificate or key cannot be used.
  WsServer(ServerOptions options, ServerHandlers handlers);
  ~WsServer();
  WsServer(const WsServer&) = delete;
  WsServer& operator=(const WsServer&) = delete;

  std::uint16_t port() const;
  /// Queues a message to one connection (any thread). A connection gone by then gets nothing; one whose
  /// unsent bytes are over the bound gets nothing and the message counts in dropped().
  void send(ConnectionId id, bool binary, std::string payload);
  /// Closes one connection with a reason (any thread).
  void close(ConnectionId id, const std::string& reason);
  std::size_t connections() const;
  /// Messages not sent to a connection over its bound, since start.
  std::uint64_t dropped() const;
  /// Stops listening and closes every connection; idempotent.
  void stop();

  struct Impl;  // the endpoint behind it, plain or TLS (ws_server.cpp)

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace meridian::web
