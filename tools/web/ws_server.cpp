// The console's endpoint on websocketpp (ws_server.hpp). C++17: websocketpp 0.8 does not build as C++20.
// Standalone Asio (ASIO_STANDALONE, set by the build); TLS by Asio's OpenSSL streams.
#include "ws_server.hpp"

#include <websocketpp/config/asio.hpp>
#include <websocketpp/server.hpp>

#include <atomic>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>

namespace meridian::web {

namespace {

using Hdl = websocketpp::connection_hdl;

/// The TLS context, made once (so that a bad certificate or key is refused at the start, naming the
/// file): TLS 1.2 and later, the certificate chain and its key in PEM.
std::shared_ptr<asio::ssl::context> tls_context(const ServerOptions& o) {
  auto ctx = std::make_shared<asio::ssl::context>(asio::ssl::context::tls_server);
  ctx->set_options(asio::ssl::context::default_workarounds | asio::ssl::context::no_sslv2 |
                   asio::ssl::context::no_sslv3 | asio::ssl::context::no_tlsv1 |
                   asio::ssl::context::no_tlsv1_1 | asio::ssl::context::single_dh_use);
  asio::error_code ec;
  ctx->use_certificate_chain_file(o.tls_cert, ec);
  if (ec)
    throw std::runtime_error("web: TLS certificate " + o.tls_cert + ": " + ec.message() +
                             " (a PEM certificate chain)");
  ctx->use_private_key_file(o.tls_key, asio::ssl::context::pem, ec);
  // OpenSSL checks the key against the certificate as it loads it ("key values mismatch").
  if (ec && ec.message().find("mismatch") != std::string::npos)
    throw std::runtime_error("web: TLS key " + o.tls_key + " is not the key of the certificate " +
                             o.tls_cert);
  if (ec)
    throw std::runtime_error("web: TLS key " + o.tls_key + ": " + ec.message() + " (a PEM private key)");
  if (SSL_CTX_check_private_key(ctx->native_handle()) != 1)
    throw std::runtime_error("web: TLS key " + o.tls_key + " is not the key of the certificate " +
                             o.tls_cert);
  return ctx;
}

}  // namespace

/// What WsServer does, whichever transport: the interface the two endpoints below share.
struct WsServer::Impl {
  virtual ~Impl() = default;
  virtual std::uint16_t port() const = 0;
  virtual std::size_t connections() const = 0;
  virtual std::uint64_t dropped() const = 0;
  virtual void send(ConnectionId id, bool binary, std::string payload) = 0;
  virtual void close(ConnectionId id, const std::string& reason) = 0;
  virtual void stop() = 0;
};

namespace {

/// One endpoint over websocketpp's plain (asio) or TLS (asio_tls) configuration.
template <class Config>
struct Endpoint final : WsServer::Impl {
  using Server = websocketpp::server<Config>;
  static constexpr bool kTls = std::is_same_v<Config, websocketpp::config::asio_tls>;
  Endpoint(ServerOptions o, ServerHandlers hs);
  ~Endpoint() override { stop(); }
  std::uint16_t port() const override { return port_; }
  std::size_t connections() const override { return count.load(); }
  std::uint64_t dropped() const override { return dropped_.load(); }
  void send(ConnectionId id, bool binary, std::string payload) override;
  void close(ConnectionId id, const std::string& reason) override;
  void stop() override;

  ServerOptions options;
  ServerHandlers handlers;
  Server server;
  std::thread io;
  std::uint16_t port_ = 0;
  std::shared_ptr<asio::ssl::context> tls;
  // Touched on the I/O thread only, except the counts.
  std::map<ConnectionId, Hdl> by_id;
  std::map<Hdl, ConnectionId, std::owner_less<Hdl>> by_hdl;
  ConnectionId next = 1;
  std::atomic<std::size_t> count{0};
  std::atomic<std::uint64_t> dropped_{0};
  std::once_flag stopped;

  typename Server::connection_ptr connection(ConnectionId id) {
    const auto it = by_id.find(id);
    if (it == by_id.end()) return nullptr;
    websocketpp::lib::error_code ec;
    auto c = server.get_con_from_hdl(it->second, ec);
    return ec ? nullptr : c;
  }
};

template <class Config>
Endpoint<Config>::Endpoint(ServerOptions o, ServerHandlers hs) {
  auto& d = *this;
  d.options = std::move(o);
  d.handlers = std::move(hs);
  auto& s = d.server;
  if constexpr (kTls) {
    d.tls = tls_context(d.options);
    s.set_tls_init_handler([&d](Hdl) { return d.tls; });
  }
  s.clear_access_channels(websocketpp::log::alevel::all);
  s.clear_error_channels(websocketpp::log::elevel::all);
  s.init_asio();
  s.set_reuse_addr(true);
  s.set_max_message_size(d.options.max_message_bytes);
  s.set_validate_handler([&d](Hdl h) {
    auto c = d.server.get_con_from_hdl(h);
    if (d.count.load() >= d.options.max_connections) {
      c->set_status(websocketpp::http::status_code::service_unavailable);
      c->set_body("meridian-web: " + std::to_string(d.options.max_connections) + " connections already\n");
      return false;
    }
    for (const auto& p : c->get_requested_subprotocols())
      if (p == d.options.subprotocol) {
        c->select_subprotocol(p);
        return true;
      }
    c->set_status(websocketpp::http::status_code::bad_request);
    c->set_body("meridian-web: the WebSocket subprotocol must be " + d.options.subprotocol + "\n");
    return false;
  });
  s.set_open_handler([&d](Hdl h) {
    const ConnectionId id = d.next++;
    d.by_id[id] = h;
    d.by_hdl[h] = id;
    d.count = d.by_id.size();
    std::string remote;
    websocketpp::lib::error_code ec;
    if (auto c = d.server.get_con_from_hdl(h, ec); !ec) remote = c->get_remote_endpoint();
    if (d.handlers.open) d.handlers.open(id, remote);
  });
  s.set_close_handler([&d](Hdl h) {
    const auto it = d.by_hdl.find(h);
    if (it == d.by_hdl.end()) return;
    const ConnectionId id = it->second;
    d.by_hdl.erase(it);
    d.by_id.erase(id);
    d.count = d.by_id.size();
    if (d.handlers.close) d.handlers.close(id);
  });
  s.set_fail_handler([](Hdl) {});
  s.set_message_handler([&d](Hdl h, typename Server::message_ptr m) {
    const auto it = d.by_hdl.find(h);
    if (it == d.by_hdl.end() || !d.handlers.message) return;
    d.handlers.message(it->second, m->get_opcode() == websocketpp::frame::opcode::binary, m->get_payload());
  });
  s.set_http_handler([&d](Hdl h) {
    auto c = d.server.get_con_from_hdl(h);
    std::string path = c->get_resource();
    if (const auto q = path.find_first_of("?#"); q != std::string::npos) path.resize(q);
    HttpReply r;
    if (c->get_request().get_method() != "GET" && c->get_request().get_method() != "HEAD") {
      r.status = 405;
      r.body = "only GET\n";
    } else if (d.handlers.http) {
      r = d.handlers.http(path);
    }
    c->set_status(static_cast<websocketpp::http::status_code::value>(r.status));
    c->replace_header("Content-Type", r.content_type);
    c->replace_header("Cache-Control", "no-cache");
    c->replace_header("X-Content-Type-Options", "nosniff");
    c->set_body(std::move(r.body));
  });
  websocketpp::lib::error_code ec;
  asio::ip::address address = asio::ip::make_address(d.options.bind, ec);
  if (ec) throw std::runtime_error("web: bind address '" + d.options.bind + "' is not an IP address");
  s.listen(asio::ip::tcp::endpoint(address, d.options.port), ec);
  if (ec)
    throw std::runtime_error("web: cannot listen on " + d.options.bind + ":" +
                             std::to_string(d.options.port) + ": " + ec.message());
  s.start_accept(ec);
  if (ec) throw std::runtime_error("web: cannot accept on " + d.options.bind + ": " + ec.message());
  const auto ep = s.get_local_endpoint(ec);
  d.port_ = ec ? d.options.port : ep.port();
  d.io = std::thread([&d] {
    try {
      d.server.run();
    } catch (const std::exception&) {
      // The I/O thread ends; stop() joins it.
    }
  });
}

template <class Config>
void Endpoint<Config>::send(ConnectionId id, bool binary, std::string payload) {
  auto& d = *this;
  asio::post(d.server.get_io_service(), [&d, id, binary, p = std::move(payload)]() mutable {
    auto c = d.connection(id);
    if (!c) return;
    if (c->get_buffered_amount() > d.options.max_buffered_bytes) {
      ++d.dropped_;
      return;
    }
    c->send(p, binary ? websocketpp::frame::opcode::binary : websocketpp::frame::opcode::text);
  });
}

template <class Config>
void Endpoint<Config>::close(ConnectionId id, const std::string& reason) {
  auto& d = *this;
  asio::post(d.server.get_io_service(), [&d, id, reason] {
    auto c = d.connection(id);
    if (!c) return;
    websocketpp::lib::error_code ec;
    c->close(websocketpp::close::status::policy_violation, reason.substr(0, 120), ec);
  });
}

template <class Config>
void Endpoint<Config>::stop() {
  auto& d = *this;
  std::call_once(d.stopped, [&d] {
    asio::post(d.server.get_io_service(), [&d] {
      websocketpp::lib::error_code ec;
      d.server.stop_listening(ec);
      for (const auto& [id, h] : d.by_id) {
        auto c = d.server.get_con_from_hdl(h, ec);
        if (!ec) c->close(websocketpp::close::status::going_away, "meridian-web stopping", ec);
      }
    });
    // Give the closes a moment to go out, then end the loop.
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    d.server.stop();
    if (d.io.joinable()) d.io.join();
  });
}

}  // namespace

WsServer::WsServer(ServerOptions options, ServerHandlers handlers) {
  if (options.tls_cert.empty() != options.tls_key.empty())
    throw std::runtime_error("web: TLS needs both a certificate and its key");
  if (options.tls_cert.empty())
    impl_ = std::make_unique<Endpoint<websocketpp::config::asio>>(std::move(options), std::move(handlers));
  else
    impl_ =
        std::make_unique<Endpoint<websocketpp::config::asio_tls>>(std::move(options), std::move(handlers));
}

WsServer::~WsServer() { stop(); }

std::uint16_t WsServer::port() const { return impl_->port(); }

std::size_t WsServer::connections() const { return impl_->connections(); }

std::uint64_t WsServer::dropped() const { return impl_->dropped(); }

void WsServer::send(ConnectionId id, bool binary, std::string payload) {
  impl_->send(id, binary, std::move(payload));
}

void WsServer::close(ConnectionId id, const std::string& reason) { impl_->close(id, reason); }

void WsServer::stop() {
  if (impl_) impl_->stop();
}

}  // namespace meridian::web
