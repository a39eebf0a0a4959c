// The console's endpoint on websocketpp (ws_server.hpp). C++17: websocketpp 0.8 does not build as C++20.
// Standalone Asio (ASIO_STANDALONE, set by the build).
#include "ws_server.hpp"

#include <websocketpp/config/asio_no_tls.hpp>
#include <websocketpp/server.hpp>

#include <atomic>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>

namespace meridian::web {

namespace {

using Server = websocketpp::server<websocketpp::config::asio>;
using Hdl = websocketpp::connection_hdl;

}  // namespace

struct WsServer::Impl {
  ServerOptions options;
  ServerHandlers handlers;
  Server server;
  std::thread io;
  std::uint16_t port = 0;
  // Touched on the I/O thread only, except the counts.
  std::map<ConnectionId, Hdl> by_id;
  std::map<Hdl, ConnectionId, std::owner_less<Hdl>> by_hdl;
  ConnectionId next = 1;
  std::atomic<std::size_t> count{0};
  std::atomic<std::uint64_t> dropped{0};
  std::once_flag stopped;

  Server::connection_ptr connection(ConnectionId id) {
    const auto it = by_id.find(id);
    if (it == by_id.end()) return nullptr;
    websocketpp::lib::error_code ec;
    auto c = server.get_con_from_hdl(it->second, ec);
    return ec ? nullptr : c;
  }
};

WsServer::WsServer(ServerOptions options, ServerHandlers handlers) : impl_(std::make_unique<Impl>()) {
  auto& d = *impl_;
  d.options = std::move(options);
  d.handlers = std::move(handlers);
  auto& s = d.server;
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
  s.set_message_handler([&d](Hdl h, Server::message_ptr m) {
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
  d.port = ec ? d.options.port : ep.port();
  d.io = std::thread([&d] {
    try {
      d.server.run();
    } catch (const std::exception&) {
      // The I/O thread ends; stop() joins it.
    }
  });
}

WsServer::~WsServer() { stop(); }

std::uint16_t WsServer::port() const { return impl_->port; }

std::size_t WsServer::connections() const { return impl_->count.load(); }

std::uint64_t WsServer::dropped() const { return impl_->dropped.load(); }

void WsServer::send(ConnectionId id, bool binary, std::string payload) {
  auto& d = *impl_;
  asio::post(d.server.get_io_service(), [&d, id, binary, p = std::move(payload)]() mutable {
    auto c = d.connection(id);
    if (!c) return;
    if (c->get_buffered_amount() > d.options.max_buffered_bytes) {
      ++d.dropped;
      return;
    }
    c->send(p, binary ? websocketpp::frame::opcode::binary : websocketpp::frame::opcode::text);
  });
}

void WsServer::close(ConnectionId id, const std::string& reason) {
  auto& d = *impl_;
  asio::post(d.server.get_io_service(), [&d, id, reason] {
    auto c = d.connection(id);
    if (!c) return;
    websocketpp::lib::error_code ec;
    c->close(websocketpp::close::status::policy_violation, reason.substr(0, 120), ec);
  });
}

void WsServer::stop() {
  auto& d = *impl_;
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

}  // namespace meridian::web
