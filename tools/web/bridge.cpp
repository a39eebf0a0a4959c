// The console's DDS side (bridge.hpp).
#include "bridge.hpp"

#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include "idl/type_info.hpp"
#include "idl_json.hpp"
#include "recording.hpp"
#include "time/clock.hpp"

namespace meridian::web {

namespace md = meridian::dds;
namespace fdds = eprosima::fastdds::dds;
using nlohmann::json;

namespace {

std::uint64_t ns_of(const eprosima::fastrtps::rtps::Time_t& t) {
  return static_cast<std::uint64_t>(t.seconds()) * 1000000000ull + t.nanosec();
}

/// The instance a state sample belongs to: its key fields' values.
std::string instance_of(const md::TopicInfo& topic, const json& sample) {
  if (topic.qos != md::QosClass::kState) return "";
  std::string key;
  if (const auto* s = meridian::idl::find_struct(topic.type))
    for (const auto& f : s->field_span())
      if (f.key && sample.contains(f.name)) key += sample[f.name].dump() + "/";
  return key;
}

}  // namespace

Bridge::Bridge(md::Participant& raw, md::Participant* typed, std::string antenna, Hub& hub,
               const Access& access)
    : raw_(raw), antenna_(std::move(antenna)), hub_(hub) {
  for (const auto& t : md::topics()) {
    if (!typed || t.qos != md::QosClass::kCommand || !(t.writers & md::proc::Web)) continue;
    if (access.write && !access.write(t)) continue;
    md::visit_topic(t.name, [&](auto tag) {
      using Tag = decltype(tag);
      auto w = typed->writer<Tag>();
      writers_[t.name] = [w](json& m) mutable {
        typename Tag::Type value;
        try {
          value = m.get<typename Tag::Type>();
        } catch (const std::exception& e) {
          return PublishResult{e.what(), 0};
        }
        if (!w.write(value)) return PublishResult{"DDS refused the write", 0};
        return PublishResult{"", value.seq()};
      };
    });
  }
  for (const auto& t : md::topics())
    if (!access.read || access.read(t)) readers_.emplace_back(&t, raw_.reader(t));
}

std::size_t Bridge::poll() {
  std::size_t n = 0;
  for (const auto& [t, r] : readers_) {
    md::RawSample sample;
    fdds::SampleInfo info;
    while (r->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      ++n;
      json j;
      try {
        j = meridian::tools::decode_payload(*t, sample.bytes);
      } catch (const std::exception&) {
        ++undecodable_;  // a peer's bytes that are not the type: counted, never forwarded
        continue;
      }
      hub_.sample(t->id, ns_of(info.reception_timestamp), j.dump(), instance_of(*t, j));
    }
  }
  return n;
}

PublishResult Bridge::publish(const md::TopicInfo& topic, const json& message, const std::string& who) {
  const auto w = writers_.find(topic.name);
  if (w == writers_.end()) return {"the console does not write " + std::string(topic.name), 0};
  if (!message.is_object()) return {"a command is a JSON object", 0};
  json m = message;
  if (m.contains("antenna") &&
      !(m["antenna"].is_string() && (m["antenna"] == antenna_ || m["antenna"] == "")))
    return {"this console serves antenna '" + antenna_ + "', not " + m["antenna"].dump(), 0};
  m["antenna"] = antenna_;
  m["tai_ns"] = meridian::time::RealClock().now();
  std::lock_guard lock(publish_mu_);
  m["seq"] = ++seq_;
  // Who asked, where the type says (the mode command's source); the monitor's user is the operator's own.
  if (topic.id == md::TopicId::kServoMode) {
    const std::string given =
        m.contains("source") && m["source"].is_string() ? m["source"].get<std::string>() : "";
    m["source"] = "meridian-web " + (given.empty() ? who : given);
  }
  return w->second(m);
}

}  // namespace meridian::web
