// meridianctl topics | info | hz (ctl_live.hpp).
#include "ctl_live.hpp"

#include <fastdds/rtps/common/Locator.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "config/deployment.hpp"
#include "dds/raw.hpp"
#include "idl/type_info.hpp"
#include "node/node.hpp"
#include "node/stop.hpp"

namespace meridian::tools {

namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;
namespace md = meridian::dds;
using nlohmann::json;

namespace {

struct Endpoint {
  bool writer = false;
  std::string topic, type;
  rtps::GuidPrefix_t participant;
  bool reliable = false;
  int durability = 0;      // 0 volatile, 1 transient-local, 2 transient, 3 persistent
  double deadline_s = -1;  // -1: infinite
};

struct ParticipantInfo {
  std::string name, address;
};

/// Everything discovery reports: participants by prefix, endpoints by GUID.
class Graph final : public fdds::DomainParticipantListener {
 public:
  void on_participant_discovery(fdds::DomainParticipant*, rtps::ParticipantDiscoveryInfo&& info) override {
    std::lock_guard lock(mutex_);
    const auto& d = info.info;
    if (info.status == rtps::ParticipantDiscoveryInfo::REMOVED_PARTICIPANT ||
        info.status == rtps::ParticipantDiscoveryInfo::DROPPED_PARTICIPANT) {
      participants_.erase(d.m_guid.guidPrefix);
      return;
    }
    ParticipantInfo p;
    p.name = d.m_participantName.to_string();
    for (const auto& l : d.default_locators.unicast)
      if (l.kind == LOCATOR_KIND_UDPv4) {
        p.address = rtps::IPLocator::toIPv4string(l);
        break;
      }
    if (p.address.empty())
      for (const auto& l : d.metatraffic_locators.unicast)
        if (l.kind == LOCATOR_KIND_UDPv4) {
          p.address = rtps::IPLocator::toIPv4string(l);
          break;
        }
    participants_[d.m_guid.guidPrefix] = p;
  }
  void on_publisher_discovery(fdds::DomainParticipant*, rtps::WriterDiscoveryInfo&& info) override {
    const auto& d = info.info;
    Endpoint e;
    e.writer = true;
    e.topic = d.topicName().to_string();
    e.type = d.typeName().to_string();
    e.participant = d.guid().guidPrefix;
    e.reliable = d.m_qos.m_reliability.kind == fdds::RELIABLE_RELIABILITY_QOS;
    e.durability = static_cast<int>(d.m_qos.m_durability.kind);
    e.deadline_s = deadline(d.m_qos.m_deadline.period);
    update(d.guid(), e, info.status == rtps::WriterDiscoveryInfo::REMOVED_WRITER);
  }
  void on_subscriber_discovery(fdds::DomainParticipant*, rtps::ReaderDiscoveryInfo&& info) override {
    const auto& d = info.info;
    Endpoint e;
    e.topic = d.topicName().to_string();
    e.type = d.typeName().to_string();
    e.participant = d.guid().guidPrefix;
    e.reliable = d.m_qos.m_reliability.kind == fdds::RELIABLE_RELIABILITY_QOS;
    e.durability = static_cast<int>(d.m_qos.m_durability.kind);
    e.deadline_s = deadline(d.m_qos.m_deadline.period);
    update(d.guid(), e, info.status == rtps::ReaderDiscoveryInfo::REMOVED_READER);
  }
  std::map<rtps::GUID_t, Endpoint> endpoints() const {
    std::lock_guard lock(mutex_);
    return endpoints_;
  }
  std::map<rtps::GuidPrefix_t, ParticipantInfo> participants() const {
    std::lock_guard lock(mutex_);
    return participants_;
  }

 private:
  static double deadline(const eprosima::fastrtps::Duration_t& d) {
    if (d == eprosima::fastrtps::c_TimeInfinite) return -1;
    return d.seconds + d.nanosec * 1e-9;
  }
  void update(const rtps::GUID_t& g, const Endpoint& e, bool removed) {
    std::lock_guard lock(mutex_);
    if (removed)
      endpoints_.erase(g);
    else
      endpoints_[g] = e;
  }
  mutable std::mutex mutex_;
  std::map<rtps::GuidPrefix_t, ParticipantInfo> participants_;
  std::map<rtps::GUID_t, Endpoint> endpoints_;
};

const char* durability_name(int d) {
  switch (d) {
    case 0:
      return "volatile";
    case 1:
      return "transient-local";
    case 2:
      return "transient";
    default:
      return "persistent";
  }
}

std::string qos_text(const Endpoint& e) {
  std::string s = std::string(e.reliable ? "reliable" : "best-effort") + ", " + durability_name(e.durability);
  if (e.deadline_s >= 0)
    s += ", deadline " + std::to_string(static_cast<int>(std::lround(e.deadline_s * 1000))) + " ms";
  return s;
}

/// Why `r` cannot receive from `w` (DDS's requested-offered rules), "" when it can.
std::string mismatch(const Endpoint& w, const Endpoint& r) {
  std::vector<std::string> why;
  if (r.reliable && !w.reliable)
    why.emplace_back("the reader asks for reliable, the writer offers best-effort");
  if (r.durability > w.durability)
    why.push_back(std::string("the reader asks for ") + durability_name(r.durability) +
                  ", the writer offers " + durability_name(w.durability));
  if (r.deadline_s >= 0 && (w.deadline_s < 0 || w.deadline_s > r.deadline_s))
    why.emplace_back("the reader's deadline is shorter than the writer's");
  if (r.type != w.type) why.push_back("types differ (" + w.type + " written, " + r.type + " read)");
  std::string out;
  for (const auto& s : why) out += (out.empty() ? "" : "; ") + s;
  return out;
}

struct Live {
  Graph graph;
  std::unique_ptr<md::Participant> participant;
  std::string who(const rtps::GuidPrefix_t& prefix, const meridian::config::StationFile& st) const {
    const auto ps = graph.participants();
    const auto it = ps.find(prefix);
    if (it == ps.end()) return "(unknown participant)";
    std::string host;
    for (const auto& h : st.station.host())
      if (h.address() == it->second.address) host = h.name();
    std::string s = it->second.name.empty() ? "(unnamed)" : it->second.name;
    if (!host.empty() && s.find('@') == std::string::npos) s += " on " + host;
    if (!it->second.address.empty()) s += " (" + it->second.address + ")";
    return s;
  }
};

std::unique_ptr<Live> listen(const meridian::config::StationFile& station, std::uint32_t domain,
                             const LiveArgs& a) {
  auto live = std::make_unique<Live>();
  live->participant = meridian::node::open_participant(station, domain, "meridianctl", a.host, false, nullptr,
                                                       a.identity, &live->graph);
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(a.wait_s);
  while (std::chrono::steady_clock::now() < end && !meridian::node::stop_requested())
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  return live;
}

json topic_json(const Live& live, const meridian::config::StationFile& st, const std::string& name,
                const std::vector<std::pair<rtps::GUID_t, Endpoint>>& eps) {
  const auto* info = md::find_topic(name);
  json t = {{"topic", name},
            {"catalogue", info != nullptr},
            {"type", info ? info->type : (eps.empty() ? "" : eps.front().second.type)},
            {"class", info ? md::qos_name(info->qos) : ""},
            {"writers", json::array()},
            {"readers", json::array()},
            {"mismatches", json::array()}};
  for (const auto& [g, e] : eps) {
    json j = {{"process", live.who(e.participant, st)}, {"type", e.type}, {"qos", qos_text(e)}};
    t[e.writer ? "writers" : "readers"].push_back(j);
    if (info && e.type != info->type)
      t["mismatches"].push_back(live.who(e.participant, st) + ": type " + e.type + ", the catalogue says " +
                                info->type);
  }
  for (const auto& [gw, w] : eps) {
    if (!w.writer) continue;
    for (const auto& [gr, r] : eps) {
      if (r.writer) continue;
      const std::string why = mismatch(w, r);
      if (!why.empty())
        t["mismatches"].push_back(live.who(r.participant, st) + " cannot read " +
                                  live.who(w.participant, st) + ": " + why);
    }
  }
  if (!info) t["mismatches"].push_back("not a topic of the catalogue");
  return t;
}

std::map<std::string, std::vector<std::pair<rtps::GUID_t, Endpoint>>> by_topic(const Live& live) {
  std::map<std::string, std::vector<std::pair<rtps::GUID_t, Endpoint>>> out;
  const auto own = live.participant->raw()->guid().guidPrefix;
  for (const auto& [g, e] : live.graph.endpoints())
    if (e.participant != own) out[e.topic].emplace_back(g, e);
  return out;
}

void print_topic(const json& t) {
  std::printf("%s  %s%s%s\n", t["topic"].get<std::string>().c_str(), t["type"].get<std::string>().c_str(),
              t["class"].get<std::string>().empty() ? "" : "  ", t["class"].get<std::string>().c_str());
  for (const char* side : {"writers", "readers"})
    for (const auto& e : t[side])
      std::printf("  %s %-44s %s\n", side[0] == 'w' ? "W" : "R", e["process"].get<std::string>().c_str(),
                  e["qos"].get<std::string>().c_str());
  for (const auto& m : t["mismatches"]) std::printf("  ! %s\n", m.get<std::string>().c_str());
}

void print_fields(const meridian::idl::StructInfo& s, const std::string& indent, int depth) {
  for (const auto& f : s.field_span()) {
    std::printf("%s%-28s %-28s%s%s\n", indent.c_str(), f.name, f.idl_type, f.key ? " key " : " ", f.comment);
    if (f.kind == meridian::idl::FieldKind::kStruct && depth < 6)
      if (const auto* n = meridian::idl::find_struct(f.type)) print_fields(*n, indent + "  ", depth + 1);
  }
}

}  // namespace

int live_topics(const meridian::config::StationFile& station, std::uint32_t domain, const LiveArgs& a) {
  auto live = listen(station, domain, a);
  const auto topics = by_topic(*live);
  json out = json::array();
  std::set<std::string> done;
  for (const auto& t : md::topics()) {  // catalogue order first
    const auto it = topics.find(t.name);
    if (it == topics.end()) continue;
    out.push_back(topic_json(*live, station, t.name, it->second));
    done.insert(t.name);
  }
  for (const auto& [name, eps] : topics)
    if (!done.count(name)) out.push_back(topic_json(*live, station, name, eps));
  std::size_t mismatches = 0;
  for (const auto& t : out) mismatches += t["mismatches"].size();
  if (a.json) {
    std::cout << json{{"domain", domain},
                      {"participants", live->graph.participants().size()},
                      {"topics", out}}
                     .dump()
              << "\n";
  } else {
    std::printf("domain %u: %zu participants, %zu topics, %zu problems (listened %.1f s)\n", domain,
                live->graph.participants().size(), out.size(), mismatches, a.wait_s);
    for (const auto& t : out) print_topic(t);
  }
  return 0;
}

int live_info(const meridian::config::StationFile& station, std::uint32_t domain, const std::string& topic,
              const LiveArgs& a) {
  const auto* info = md::find_topic(topic);
  if (!info) {
    std::cerr << "meridianctl info: no topic '" << topic
              << "' in the catalogue (meridianctl catalogue lists them)\n";
    return 2;
  }
  auto live = listen(station, domain, a);
  const auto topics = by_topic(*live);
  const auto it = topics.find(topic);
  const json t = topic_json(*live, station, topic, it == topics.end() ? decltype(it->second){} : it->second);
  if (a.json) {
    json fields = json::array();
    if (const auto* s = meridian::idl::find_struct(info->type))
      for (const auto& f : s->field_span())
        fields.push_back(
            {{"name", f.name}, {"idl_type", f.idl_type}, {"key", f.key}, {"comment", f.comment}});
    json j = t;
    j["description"] = info->description;
    j["fields"] = fields;
    j["reader_profile"] = md::qos_name(info->qos);
    std::cout << j.dump() << "\n";
    return 0;
  }
  std::printf(
      "%s: %s\nclass %s: readers outside the station use the profile '%s' of deploy/profiles/meridian.xml\n",
      topic.c_str(), info->description, md::qos_name(info->qos), md::qos_name(info->qos));
  if (const auto* s = meridian::idl::find_struct(info->type)) {
    std::printf("type %s (%s)\n", s->name, s->where);
    print_fields(*s, "  ", 0);
  }
  std::printf("live endpoints (listened %.1f s):\n", a.wait_s);
  if (t["writers"].empty() && t["readers"].empty()) std::printf("  none\n");
  for (const char* side : {"writers", "readers"})
    for (const auto& e : t[side])
      std::printf("  %s %-44s %s\n", side[0] == 'w' ? "W" : "R", e["process"].get<std::string>().c_str(),
                  e["qos"].get<std::string>().c_str());
  for (const auto& m : t["mismatches"]) std::printf("  ! %s\n", m.get<std::string>().c_str());
  return 0;
}

namespace {

/// Samples of one topic as they arrive: reception times and each writer's sequence gaps.
class Rate final : public fdds::DataReaderListener {
 public:
  void on_data_available(fdds::DataReader* r) override {
    md::RawSample s;
    fdds::SampleInfo info;
    std::lock_guard lock(mutex_);
    while (r->take_next_sample(&s, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      times_.push_back(std::chrono::steady_clock::now());
      bytes_ += s.bytes.size();
      const auto seq = static_cast<std::uint64_t>(info.sample_identity.sequence_number().to64long());
      auto [it, fresh] = last_.emplace(info.sample_identity.writer_guid(), seq);
      if (!fresh) {
        if (seq > it->second + 1) gaps_ += seq - it->second - 1;
        it->second = std::max(it->second, seq);
      }
    }
  }
  struct Window {
    std::vector<std::chrono::steady_clock::time_point> times;
    std::uint64_t gaps = 0, bytes = 0;
    std::size_t writers = 0;
  };
  Window take() {
    std::lock_guard lock(mutex_);
    Window w{std::move(times_), gaps_, bytes_, last_.size()};
    times_.clear();
    gaps_ = bytes_ = 0;
    return w;
  }

 private:
  std::mutex mutex_;
  std::vector<std::chrono::steady_clock::time_point> times_;
  std::map<rtps::GUID_t, std::uint64_t> last_;
  std::uint64_t gaps_ = 0, bytes_ = 0;
};

}  // namespace

int live_hz(const meridian::config::StationFile& station, std::uint32_t domain, const std::string& topic,
            double window_s, int count, const LiveArgs& a) {
  const auto* info = md::find_topic(topic);
  if (!info) {
    std::cerr << "meridianctl hz: no topic '" << topic
              << "' in the catalogue (meridianctl catalogue lists them)\n";
    return 2;
  }
  auto p =
      meridian::node::open_participant(station, domain, "meridianctl", a.host, false, nullptr, a.identity);
  Rate rate;
  md::RawEndpoints raw(*p);
  fdds::DataReader* r = raw.reader(*info, &rate);
  std::optional<std::chrono::steady_clock::time_point> last_sample;
  for (int n = 0; (count == 0 || n < count) && !meridian::node::stop_requested(); ++n) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(window_s);
    while (std::chrono::steady_clock::now() < end && !meridian::node::stop_requested())
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    auto w = rate.take();
    std::vector<double> dt;
    for (const auto& t : w.times) {
      if (last_sample) dt.push_back(std::chrono::duration<double>(t - *last_sample).count());
      last_sample = t;
    }
    double mean = 0, sd = 0, mx = 0;
    for (double d : dt) mean += d;
    if (!dt.empty()) mean /= static_cast<double>(dt.size());
    for (double d : dt) {
      sd += (d - mean) * (d - mean);
      mx = std::max(mx, d);
    }
    if (dt.size() > 1) sd = std::sqrt(sd / static_cast<double>(dt.size() - 1));
    const double hz = static_cast<double>(w.times.size()) / window_s;
    if (a.json) {
      std::cout << json{{"topic", topic},          {"rate_hz", hz},        {"samples", w.times.size()},
                        {"interval_mean_s", mean}, {"interval_sd_s", sd},  {"interval_max_s", mx},
                        {"gaps", w.gaps},          {"writers", w.writers}, {"bytes", w.bytes}}
                       .dump()
                << std::endl;
    } else {
      std::printf(
          "%s: %.2f Hz, interval %.1f ms (sd %.2f ms, max %.1f ms), %llu missed, %zu writers, %.1f kB/s\n",
          topic.c_str(), hz, mean * 1e3, sd * 1e3, mx * 1e3, static_cast<unsigned long long>(w.gaps),
          w.writers, static_cast<double>(w.bytes) / window_s / 1e3);
      std::fflush(stdout);
    }
  }
  r->set_listener(nullptr);
  p->raw_subscriber()->delete_datareader(r);
  return 0;
}

}  // namespace meridian::tools
