// The console's side of the Foxglove WebSocket protocol (foxglove.hpp).
#include "foxglove.hpp"

#include <algorithm>
#include <cstring>

namespace meridian::web {

namespace md = meridian::dds;
namespace mi = meridian::idl;

namespace {

json field_schema(const mi::FieldInfo& f);

json element_schema(const mi::FieldInfo& f) {
  switch (f.kind) {
    case mi::FieldKind::kBool:
      return {{"type", "boolean"}};
    case mi::FieldKind::kUInt8:
    case mi::FieldKind::kUInt16:
    case mi::FieldKind::kUInt32:
    case mi::FieldKind::kUInt64:
      return {{"type", "integer"}, {"minimum", 0}};
    case mi::FieldKind::kChar:
    case mi::FieldKind::kInt16:
    case mi::FieldKind::kInt32:
    case mi::FieldKind::kInt64:
      return {{"type", "integer"}};
    case mi::FieldKind::kFloat:
    case mi::FieldKind::kDouble:
      return {{"type", "number"}};
    case mi::FieldKind::kString:
      return {{"type", "string"}};
    case mi::FieldKind::kEnum: {
      json e = {{"type", "string"}};
      if (const auto* en = mi::find_enum(f.type)) {
        json values = json::array();
        for (std::size_t k = 0; k < en->value_count; ++k) values.push_back(en->values[k]);
        e["enum"] = values;
      }
      return e;
    }
    case mi::FieldKind::kStruct:
      if (const auto* s = mi::find_struct(f.type)) return json_schema(*s);
      return {{"type", "object"}};
  }
  return json::object();
}

json field_schema(const mi::FieldInfo& f) {
  json e = element_schema(f);
  if (f.array > 0) {
    e = {{"type", "array"}, {"items", e}, {"minItems", f.array}, {"maxItems", f.array}};
  } else if (f.sequence) {
    e = {{"type", "array"}, {"items", e}};
    if (f.bound > 0) e["maxItems"] = f.bound;
  }
  if (f.comment && *f.comment) e["description"] = f.comment;
  return e;
}

void put_le(std::string& out, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}

}  // namespace

json json_schema(const mi::StructInfo& s) {
  json props = json::object();
  json required = json::array();
  for (const auto& f : s.field_span()) {
    props[f.name] = field_schema(f);
    required.push_back(f.name);
  }
  json out = {{"type", "object"}, {"title", s.name}, {"properties", props}, {"required", required}};
  if (s.comment && *s.comment) out["description"] = s.comment;
  return out;
}

std::string message_data(std::uint32_t subscription, std::uint64_t receive_ns, std::string_view payload) {
  std::string out;
  out.reserve(13 + payload.size());
  out.push_back(static_cast<char>(kMessageData));
  put_le(out, subscription, 4);
  put_le(out, receive_ns, 8);
  out.append(payload);
  return out;
}

ClientData parse_client_data(std::string_view frame) {
  ClientData d;
  if (frame.empty()) {
    d.why = "an empty binary message";
    return d;
  }
  if (static_cast<std::uint8_t>(frame[0]) != kClientData) {
    d.why = "binary opcode " + std::to_string(static_cast<unsigned>(static_cast<std::uint8_t>(frame[0]))) +
            " is not Client Message Data (1)";
    return d;
  }
  if (frame.size() < 5) {
    d.why = "a Client Message Data of " + std::to_string(frame.size()) + " bytes has no channel id";
    return d;
  }
  for (int i = 0; i < 4; ++i)
    d.channel |= static_cast<std::uint32_t>(static_cast<std::uint8_t>(frame[1 + i])) << (8 * i);
  d.payload = frame.substr(5);
  d.ok = true;
  return d;
}

std::vector<Channel> catalogue_channels(md::ProcessSet writer) {
  std::vector<Channel> out;
  std::uint32_t id = 1;
  for (const auto& t : md::topics())
    out.push_back({id++, &t, t.qos == md::QosClass::kCommand && (t.writers & writer) != 0});
  return out;
}

Hub::Hub(std::vector<Channel> channels, HubOptions options, Send send, Publish publish)
    : channels_(std::move(channels)),
      options_(std::move(options)),
      send_(std::move(send)),
      publish_(std::move(publish)) {
  json list = json::array();
  for (const auto& ch : channels_) {
    const auto* s = mi::find_struct(ch.topic->type);
    list.push_back({{"id", ch.id},
                    {"topic", ch.topic->name},
                    {"encoding", "json"},
                    {"schemaName", ch.topic->type},
                    {"schema", s ? json_schema(*s).dump() : std::string("{}")},
                    {"schemaEncoding", "jsonschema"}});
  }
  advertise_ = json{{"op", "advertise"}, {"channels", list}}.dump();
}

const Channel* Hub::channel(std::uint32_t id) const {
  for (const auto& c : channels_)
    if (c.id == id) return &c;
  return nullptr;
}

const Channel* Hub::channel_of_topic(std::string_view topic) const {
  for (const auto& c : channels_)
    if (topic == c.topic->name) return &c;
  return nullptr;
}

void Hub::status(ConnectionId id, int level, const std::string& text) {
  send_(id, false, json{{"op", "status"}, {"level", level}, {"message", text}}.dump());
}

void Hub::open(ConnectionId id, const std::string& remote) {
  std::lock_guard lock(mu_);
  auto& c = clients_[id];
  c.remote = remote;
  c.window = std::chrono::steady_clock::now();
  c.tokens = options_.publish_per_s;
  json caps = json::array();
  if (options_.allow_publish) caps.push_back("clientPublish");
  json info = {{"op", "serverInfo"},
               {"name", options_.name},
               {"capabilities", caps},
               {"metadata", options_.metadata},
               {"sessionId", options_.session}};
  if (options_.allow_publish) info["supportedEncodings"] = json::array({"json"});
  send_(id, false, info.dump());
  send_(id, false, advertise_);
}

void Hub::close(ConnectionId id) {
  std::lock_guard lock(mu_);
  clients_.erase(id);
}

void Hub::message(ConnectionId id, bool binary, const std::string& payload) {
  std::unique_lock lock(mu_);
  const auto it = clients_.find(id);
  if (it == clients_.end()) return;
  if (binary) {
    // on_data publishes without the lock held (a DDS write); it takes the lock back itself.
    Client copy = it->second;
    lock.unlock();
    on_data(id, copy, payload);
    return;
  }
  json m;
  try {
    m = json::parse(payload);
  } catch (const json::exception& e) {
    status(id, 2, std::string("not a JSON message: ") + e.what());
    return;
  }
  if (!m.is_object() || !m.contains("op") || !m["op"].is_string()) {
    status(id, 2, "a JSON message without a string 'op'");
    return;
  }
  try {
    on_json(id, it->second, m);
  } catch (const json::exception& e) {
    status(id, 2, "op '" + m["op"].get<std::string>() + "': " + e.what());
  }
}

void Hub::on_json(ConnectionId id, Client& c, const json& m) {
  const std::string op = m["op"];
  auto uint32_of = [](const json& v, const char* what) {
    if (!v.is_number_unsigned() || v.get<std::uint64_t>() > 0xffffffffu)
      throw std::invalid_argument(std::string(what) + " must be an integer from 0 to 2^32-1");
    return v.get<std::uint32_t>();
  };
  try {
    if (op == "subscribe") {
      for (const auto& s : m.at("subscriptions")) {
        const std::uint32_t sid = uint32_of(s.at("id"), "subscription id");
        const std::uint32_t cid = uint32_of(s.at("channelId"), "channelId");
        const Channel* ch = channel(cid);
        if (!ch) {
          status(id, 2, "subscribe: no channel " + std::to_string(cid));
          continue;
        }
        if (c.subscriptions.count(sid)) {
          status(id, 2, "subscribe: subscription id " + std::to_string(sid) + " is in use");
          continue;
        }
        if (c.subscriptions.size() >= options_.max_subscriptions) {
          status(id, 2,
                 "subscribe: " + std::to_string(options_.max_subscriptions) + " subscriptions at most");
          continue;
        }
        c.subscriptions[sid] = cid;
        // What the channel last carried, so a new viewer sees the station's state at once.
        if (const auto k = kept_.find(cid); k != kept_.end())
          for (const auto& [instance, kept] : k->second)
            send_(id, true, message_data(sid, kept.receive_ns, kept.json_text));
      }
    } else if (op == "unsubscribe") {
      for (const auto& s : m.at("subscriptionIds")) c.subscriptions.erase(uint32_of(s, "subscription id"));
    } else if (op == "advertise") {
      if (!options_.allow_publish) {
        status(id, 2, "advertise: this console does not take commands (read only)");
        return;
      }
      for (const auto& a : m.at("channels")) {
        const std::uint32_t cid = uint32_of(a.at("id"), "channel id");
        const std::string topic = a.at("topic").get<std::string>();
        const std::string encoding = a.at("encoding").get<std::string>();
        const Channel* ch = channel_of_topic(topic);
        if (!ch || !ch->publishable) {
          status(id, 2, "advertise: '" + topic + "' is not a command topic this console may write");
          continue;
        }
        if (encoding != "json") {
          status(id, 2, "advertise: '" + topic + "': encoding '" + encoding + "' (only json)");
          continue;
        }
        c.advertised[cid] = ch->id;
      }
    } else if (op == "unadvertise") {
      for (const auto& a : m.at("channelIds")) c.advertised.erase(uint32_of(a, "channel id"));
    } else {
      status(id, 1, "op '" + op + "' is not supported here");
    }
  } catch (const std::invalid_argument& e) {
    status(id, 2, op + ": " + e.what());
  }
}

void Hub::on_data(ConnectionId id, Client& snapshot, std::string_view frame) {
  const ClientData d = parse_client_data(frame);
  auto refuse = [&](const std::string& why) {
    std::lock_guard lock(mu_);
    ++refused_;
    status(id, 2, why);
  };
  if (!d.ok) return refuse(d.why);
  const auto a = snapshot.advertised.find(d.channel);
  if (a == snapshot.advertised.end())
    return refuse("client channel " + std::to_string(d.channel) + " was not advertised");
  const Channel* ch = channel(a->second);
  {
    // The connection's budget: publish_per_s, refilled continuously.
    std::lock_guard lock(mu_);
    const auto it = clients_.find(id);
    if (it == clients_.end()) return;
    auto& c = it->second;
    const auto now = std::chrono::steady_clock::now();
    c.tokens =
        std::min(options_.publish_per_s,
                 c.tokens + options_.publish_per_s * std::chrono::duration<double>(now - c.window).count());
    c.window = now;
    if (c.tokens < 1.0) {
      ++refused_;
      status(id, 2,
             std::string(ch->topic->name) + ": more than " + std::to_string(options_.publish_per_s) +
                 " commands a second from this connection; this one was dropped");
      return;
    }
    c.tokens -= 1.0;
  }
  json m;
  try {
    m = json::parse(d.payload);
  } catch (const json::exception& e) {
    return refuse(std::string(ch->topic->name) + ": the message is not JSON: " + e.what());
  }
  const PublishResult r = publish_(*ch->topic, m, snapshot.remote);
  if (!r.error.empty()) return refuse(std::string(ch->topic->name) + ": " + r.error);
  std::lock_guard lock(mu_);
  ++published_;
  status(id, 0, "sent " + std::string(ch->topic->name) + " seq " + std::to_string(r.seq));
}

void Hub::sample(md::TopicId topic, std::uint64_t receive_ns, const std::string& json_text,
                 const std::string& instance) {
  const auto cid = static_cast<std::uint32_t>(topic) + 1;
  std::lock_guard lock(mu_);
  auto& kept = kept_[cid];
  if (kept.size() < 1024 || kept.count(instance)) kept[instance] = {receive_ns, json_text};
  for (const auto& [id, c] : clients_)
    for (const auto& [sid, ch] : c.subscriptions)
      if (ch == cid) send_(id, true, message_data(sid, receive_ns, json_text));
}

std::size_t Hub::connections() const {
  std::lock_guard lock(mu_);
  return clients_.size();
}

std::size_t Hub::subscribers(md::TopicId topic) const {
  const auto cid = static_cast<std::uint32_t>(topic) + 1;
  std::lock_guard lock(mu_);
  std::size_t n = 0;
  for (const auto& [id, c] : clients_)
    for (const auto& [sid, ch] : c.subscriptions) n += ch == cid;
  return n;
}

std::uint64_t Hub::published() const {
  std::lock_guard lock(mu_);
  return published_;
}

std::uint64_t Hub::refused() const {
  std::lock_guard lock(mu_);
  return refused_;
}

}  // namespace meridian::web
