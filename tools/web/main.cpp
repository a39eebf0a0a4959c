// meridian-web: the operator console (tools/web/README.md). Serves the page and its assets over HTTP and
// the station's topics over a WebSocket speaking the Foxglove WebSocket protocol, to the page and to
// Foxglove Studio alike; takes the page's commands through the same acknowledged command topics as
// meridianctl.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "bridge.hpp"
#include "foxglove.hpp"
#include "node/main.hpp"
#include "node/stop.hpp"
#include "security/security.hpp"
#include "ws_server.hpp"

namespace {

namespace fs = std::filesystem;

const char* content_type(const fs::path& p) {
  const auto e = p.extension().string();
  if (e == ".html") return "text/html; charset=utf-8";
  if (e == ".js") return "text/javascript; charset=utf-8";
  if (e == ".css") return "text/css; charset=utf-8";
  if (e == ".svg") return "image/svg+xml";
  if (e == ".png") return "image/png";
  if (e == ".json") return "application/json";
  return "application/octet-stream";
}

/// A file of the assets directory by its URL path; 404 for anything outside it or not a plain name.
meridian::web::HttpReply serve(const fs::path& root, const std::string& url) {
  meridian::web::HttpReply r;
  std::string rel = url == "/" ? "index.html" : url.substr(url.empty() ? 0 : 1);
  const bool plain =
      !rel.empty() && rel.find("..") == std::string::npos && rel.front() != '/' &&
      rel.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789._-/") ==
          std::string::npos;
  if (!plain) {
    r.body = "no such page\n";
    return r;
  }
  const fs::path p = root / rel;
  std::ifstream in(p, std::ios::binary);
  if (!in || fs::is_directory(p)) {
    r.body = "no such page: " + url + "\n";
    return r;
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  r.status = 200;
  r.content_type = content_type(p);
  r.body = ss.str();
  return r;
}

/// The assets next to the binary: build/bin -> build/share/meridian/web, or an install's share.
fs::path default_assets() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path("share/meridian/web") : exe.parent_path().parent_path() / "share" / "meridian" / "web";
}

}  // namespace

int main(int argc, char** argv) {
  namespace md = meridian::dds;
  namespace mw = meridian::web;
  namespace ms = meridian::security;
  meridian::node::Main m("meridian-web", "the operator console: the page, and the station over WebSocket");
  int port = -1;
  std::string bind, assets;
  bool read_only = false;
  m.cli()
      .add_option("--port", port, "listen on this port (overrides the station file's web.port; 0: any)")
      ->check(CLI::Range(0, 65535));
  m.cli().add_option("--bind", bind, "listen on this address (overrides web.bind)");
  m.cli().add_option("--assets", assets, "the page's files (default: share/meridian/web next to bin/)");
  m.cli().add_flag("--read-only", read_only, "take no commands (overrides web.read_only)");
  std::string tls_cert, tls_key;
  m.cli().add_option("--tls-cert", tls_cert,
                     "serve HTTPS and WSS with this PEM certificate chain (overrides web.tls_cert)");
  m.cli().add_option("--tls-key", tls_key, "the certificate's PEM private key (overrides web.tls_key)");
  return m.run(argc, argv, [&](meridian::node::Node& node) {
    const auto& cfg = node.station().web();
    const fs::path root = assets.empty() ? default_assets() : fs::path(assets);
    if (!fs::exists(root / "index.html"))
      throw std::runtime_error("--assets: no index.html in " + root.string() +
                               " (build the console's assets)");
    read_only = read_only || cfg.read_only();

    mw::HubOptions ho;
    ho.session = std::to_string(std::chrono::system_clock::now().time_since_epoch().count());
    ho.allow_publish = !read_only;
    ho.publish_per_s = cfg.commands_per_s();
    ho.metadata = {{"station", node.station_file().name},
                   {"antenna", node.antenna()},
                   {"host", node.host()},
                   {"domain", std::to_string(node.domain())},
                   {"read_only", read_only ? "true" : "false"}};
    std::unique_ptr<mw::WsServer> server;
    std::unique_ptr<mw::Bridge> bridge;
    mw::Hub hub(
        mw::catalogue_channels(md::proc::Web), ho,
        [&](mw::ConnectionId id, bool binary, std::string payload) {
          if (server) server->send(id, binary, std::move(payload));
        },
        [&](const md::TopicInfo& t, const nlohmann::json& msg, const std::string& who) {
          if (!bridge) return mw::PublishResult{"not ready", 0};
          auto r = bridge->publish(t, msg, who);
          if (r.error.empty())
            spdlog::info("{} from {}: seq {}", t.name, who, r.seq);
          else
            spdlog::warn("{} from {} refused: {}", t.name, who, r.error);
          return r;
        });

    // The readers on a participant that opens nothing typed; the writers on the node's. With DDS
    // Security the console acts for the people at its page, not as a process: its readers authenticate as
    // the operator (the observer when it takes no commands) and its commands go out on a participant of
    // their own as the operator; its own identity publishes only its status (README "Security").
    const bool secure = !node.station_file().security_dir.empty();
    const std::string reads_as = !secure ? "meridian-web" : read_only ? ms::kObserver : ms::kOperator;
    // In the antenna's partition: a console of one antenna of a station of several sees only its own.
    auto raw =
        meridian::node::open_participant(node.station_file(), node.domain(), "meridian-web", node.host(),
                                         false, nullptr, secure ? reads_as : "", nullptr, node.antenna());
    std::unique_ptr<md::Participant> commands;
    mw::Access access;
    md::Participant* writes = read_only && secure ? nullptr : &node.participant();
    if (secure) {
      const auto reads = ms::grant_of(reads_as), grant = ms::grant_of(ms::kOperator);
      access.read = [subscribe = reads.subscribe](const md::TopicInfo& t) {
        return std::find(subscribe.begin(), subscribe.end(), t.name) != subscribe.end();
      };
      access.write = [publish = grant.publish](const md::TopicInfo& t) {
        return std::find(publish.begin(), publish.end(), t.name) != publish.end();
      };
      if (!read_only) {
        commands =
            meridian::node::open_participant(node.station_file(), node.domain(), "meridian-web", node.host(),
                                             false, nullptr, ms::kOperator, nullptr, node.antenna());
        writes = commands.get();
      }
      spdlog::info("DDS Security: the console reads as {} and {}", reads_as,
                   read_only ? "takes no commands" : std::string("commands as ") + ms::kOperator);
    }
    bridge = std::make_unique<mw::Bridge>(*raw, writes, node.antenna(), hub, access);

    mw::ServerOptions so;
    so.bind = bind.empty() ? cfg.bind() : bind;
    so.port = static_cast<std::uint16_t>(port >= 0 ? port : static_cast<int>(cfg.port()));
    so.max_connections = cfg.max_viewers();
    {
      // The station file's paths are relative to its folder; the command line's to the working directory.
      const fs::path folder = fs::absolute(node.station_file().path).parent_path();
      const auto from_file = [&](const std::string& p) { return p.empty() ? p : (folder / p).string(); };
      so.tls_cert = !tls_cert.empty() ? tls_cert : from_file(cfg.tls_cert());
      so.tls_key = !tls_key.empty() ? tls_key : from_file(cfg.tls_key());
      if (so.tls_cert.empty() != so.tls_key.empty())
        throw std::runtime_error(
            std::string("TLS needs a certificate and its key: ") +
            (so.tls_cert.empty() ? "--tls-cert or web.tls_cert" : "--tls-key or web.tls_key") +
            " is missing");
    }
    mw::ServerHandlers h;
    // What the page needs of the station file: the mount, its axes' limits (the sky plot's keyholes).
    nlohmann::json axes = nlohmann::json::array();
    for (const auto& a : node.station().mount().axis())
      axes.push_back({{"name", a.name()},
                      {"min_deg", a.min_deg()},
                      {"max_deg", a.max_deg()},
                      {"stow_deg", a.stow_deg()}});
    const std::string station_json = nlohmann::json{
        {"station", node.station_file().name},
        {"antenna", node.antenna()},
        {"mount", meridian::config::MountType_Name(node.station().mount().type())},
        {"axes", axes},
        {"read_only", read_only}}.dump();
    h.http = [&](const std::string& path) {
      if (path == "/station.json") return mw::HttpReply{200, "application/json", station_json};
      return serve(root, path);
    };
    h.open = [&](mw::ConnectionId id, const std::string& remote) {
      spdlog::info("viewer {} connected from {}", id, remote);
      hub.open(id, remote);
    };
    h.close = [&](mw::ConnectionId id) {
      spdlog::info("viewer {} left", id);
      hub.close(id);
    };
    h.message = [&](mw::ConnectionId id, bool binary, const std::string& p) { hub.message(id, binary, p); };
    server = std::make_unique<mw::WsServer>(so, h);
    const std::string url =
        (so.tls_cert.empty() ? "http://" : "https://") + so.bind + ":" + std::to_string(server->port()) + "/";
    spdlog::info("console at {} ({}), assets {}", url, read_only ? "read only" : "commands allowed",
                 root.string());
    if (so.tls_cert.empty() && so.bind != "127.0.0.1" && so.bind != "::1")
      spdlog::warn(
          "the console listens on {} without TLS: {} go over the network in the clear (web.tls_cert and "
          "web.tls_key, tools/web/README.md \"TLS\")",
          so.bind,
          read_only ? "the page and the station's telemetry"
                    : "the page, the station's telemetry and the commands");
    auto describe = [&] {
      return "console at " + url + ": " + std::to_string(hub.connections()) + " viewer(s), " +
             std::to_string(hub.published()) + " command(s) sent, " + std::to_string(hub.refused()) +
             " refused, " + std::to_string(server->dropped()) + " message(s) dropped to slow viewers";
    };
    node.state().set(meridian::msg::SERVICE_ENABLED, describe());
    node.stats().set_extra("url", nlohmann::json(url).dump());
    auto last_state = std::chrono::steady_clock::now();
    while (!meridian::node::stop_requested()) {
      node.between_waits();
      bridge->poll();
      const auto now = std::chrono::steady_clock::now();
      if (now - last_state >= std::chrono::seconds(2)) {
        last_state = now;
        node.state().set(meridian::msg::SERVICE_ENABLED, describe());
      }
      meridian::node::sleep_for(std::chrono::milliseconds(50));
    }
    server->stop();
    spdlog::info("stopped: {}", describe());
    return 0;
  });
}
