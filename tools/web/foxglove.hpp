// The Foxglove WebSocket protocol (foxglove.websocket.v1) as the console speaks it, apart from the
// socket and from DDS: every catalogue topic is a channel of JSON messages with a JSON Schema generated
// from the IDL; clients subscribe and unsubscribe; clients may publish on the command topics the console
// is allowed to write (the catalogue's writers), each message checked before it reaches DDS. The console
// page and Foxglove Studio are both clients of it.
#pragma once
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "dds/catalogue.hpp"
#include "idl/type_info.hpp"
#include "ws_server.hpp"

namespace meridian::web {

using nlohmann::json;

/// The JSON Schema of an IDL struct as the samples' JSON has it (tools' to_json): nested structs inline,
/// enums as their IDL names, arrays with their length, units and comments as descriptions.
json json_schema(const meridian::idl::StructInfo& s);

/// Binary opcodes of the protocol.
inline constexpr std::uint8_t kMessageData = 0x01;  // server: subscription, receive time, payload
inline constexpr std::uint8_t kClientData = 0x01;   // client: channel, payload

/// A Message Data frame: opcode, subscription id and receive time (little-endian), payload.
std::string message_data(std::uint32_t subscription, std::uint64_t receive_ns, std::string_view payload);

/// A client's binary frame, or why it is not one.
struct ClientData {
  bool ok = false;
  std::string why;
  std::uint32_t channel = 0;
  std::string_view payload;
};
ClientData parse_client_data(std::string_view frame);

struct Channel {
  std::uint32_t id;
  const meridian::dds::TopicInfo* topic;
  bool publishable;  // clients may publish on it (a command topic the console writes)
};

/// The channels of the catalogue: one per topic, ids from 1 in catalogue order.
std::vector<Channel> catalogue_channels(meridian::dds::ProcessSet writer);

struct HubOptions {
  std::string name = "meridian-web";
  std::string session;             // serverInfo's sessionId: a new one per process start
  json metadata = json::object();  // station, antenna, identity
  bool allow_publish = true;       // "clientPublish" offered
  double publish_per_s = 10;       // per connection; more is refused with a status
  std::size_t max_subscriptions = 256;
};

/// What a published message did: empty `error` when it went out.
struct PublishResult {
  std::string error;
  std::uint64_t seq = 0;
};

/// Connections, their subscriptions and client channels, and the fan-out of samples to them. Thread-safe:
/// the socket calls open/close/message, the DDS side calls sample.
class Hub {
 public:
  using Send = std::function<void(ConnectionId, bool binary, std::string payload)>;
  /// Writes `message` (a client's JSON) to `topic`: the console fills what the station fills.
  using Publish = std::function<PublishResult(const meridian::dds::TopicInfo& topic, const json& message,
                                              const std::string& who)>;
  Hub(std::vector<Channel> channels, HubOptions options, Send send, Publish publish);

  void open(ConnectionId id, const std::string& remote);
  void close(ConnectionId id);
  void message(ConnectionId id, bool binary, const std::string& payload);
  /// A sample of `topic`, as JSON text: to each subscriber of its channel, and kept for later subscribers
  /// (the latest per instance on state topics, the latest on the others).
  void sample(meridian::dds::TopicId topic, std::uint64_t receive_ns, const std::string& json_text,
              const std::string& instance);

  std::size_t connections() const;
  std::size_t subscribers(meridian::dds::TopicId topic) const;
  std::uint64_t published() const;
  std::uint64_t refused() const;

 private:
  struct Client {
    std::string remote;
    std::map<std::uint32_t, std::uint32_t> subscriptions;  // subscription id -> channel id
    std::map<std::uint32_t, std::uint32_t> advertised;     // client channel id -> server channel id
    std::chrono::steady_clock::time_point window;
    double tokens = 0;
  };
  struct Kept {
    std::uint64_t receive_ns;
    std::string json_text;
  };
  void status(ConnectionId id, int level, const std::string& text);
  void on_json(ConnectionId id, Client& c, const json& m);
  void on_data(ConnectionId id, Client& c, std::string_view frame);
  const Channel* channel(std::uint32_t id) const;
  const Channel* channel_of_topic(std::string_view topic) const;

  std::vector<Channel> channels_;
  std::string advertise_;  // the Advertise of every channel, sent to each new connection
  HubOptions options_;
  Send send_;
  Publish publish_;
  mutable std::mutex mu_;
  std::map<ConnectionId, Client> clients_;
  std::map<std::uint32_t, std::map<std::string, Kept>> kept_;  // channel -> instance -> latest
  std::uint64_t published_ = 0, refused_ = 0;
};

}  // namespace meridian::web
