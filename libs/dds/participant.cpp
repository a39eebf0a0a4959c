// Participant set-up from XML profiles.
#include "dds/participant.hpp"

#include <spdlog/spdlog.h>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>

#include <mutex>
#include <set>

namespace meridian::dds {

const char* writer_profile(QosClass qos) { return qos_name(qos); }

const char* reader_profile(QosClass qos, ReaderDepth depth) {
  if (depth == ReaderDepth::kRecord) {
    if (qos == QosClass::kControl) return "record_control";
    if (qos == QosClass::kTelemetry) return "record_telemetry";
  }
  return qos_name(qos);
}

void WriteFailures::record(const char* topic) {
  const auto n = ++count;
  if (n == 1 || n % 100 == 0) spdlog::warn("DDS refused a write on {} ({} refused so far)", topic, n);
}

bool CommandRepeats::first(const fdds::InstanceHandle_t& writer, std::uint64_t seq) {
  for (const auto& s : seen_) {
    if (s.seq == seq && s.writer == writer) {
      ++dropped_;
      return false;
    }
  }
  if (seen_.size() < kDepth) {
    seen_.push_back({writer, seq});
  } else {
    seen_[next_] = {writer, seq};
    next_ = (next_ + 1) % kDepth;
  }
  return true;
}

Participant::Participant(const std::string& profiles_xml, std::uint32_t domain, const std::string& name,
                         const std::string& host_profile_name, const std::string& host_profile,
                         const Properties& properties, fdds::DomainParticipantListener* listener,
                         const std::string& antenna)
    : domain_(domain), secure_(!properties.empty()) {
  if (domain > kMaxDomain)
    throw DdsError("DDS domain " + std::to_string(domain) + " is out of range: use 0.." +
                   std::to_string(kMaxDomain) + " (Fast DDS's default port mapping)");
  if (antenna.find_first_of("*?[]\\") != std::string::npos)
    throw DdsError("antenna name '" + antenna + "' cannot name a DDS partition: no * ? [ ] or \\ in it");
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  static std::mutex loaded_mutex;
  static std::string loaded;
  static std::set<std::string> loaded_hosts;
  fdds::DomainParticipantQos pqos;
  {
    std::lock_guard lock(loaded_mutex);
    if (loaded != profiles_xml) {
      if (factory->load_XML_profiles_file(profiles_xml) != ReturnCode_t::RETCODE_OK) {
        throw DdsError("cannot load QoS profiles from " + profiles_xml);
      }
      loaded = profiles_xml;
    }
    if (!host_profile_name.empty() && !loaded_hosts.count(host_profile)) {
      if (factory->load_XML_profiles_string(host_profile.c_str(), host_profile.size()) !=
          ReturnCode_t::RETCODE_OK)
        throw DdsError("cannot load the generated participant profile " + host_profile_name);
      loaded_hosts.insert(host_profile);
    }
  }
  if (factory->get_participant_qos_from_profile("meridian_participant", pqos) != ReturnCode_t::RETCODE_OK) {
    throw DdsError(profiles_xml + ": no participant profile 'meridian_participant'");
  }
  if (!host_profile_name.empty()) {
    fdds::DomainParticipantQos host;
    if (factory->get_participant_qos_from_profile(host_profile_name, host) != ReturnCode_t::RETCODE_OK)
      throw DdsError("no participant profile " + host_profile_name + " in the generated profile");
    // Discovery role and servers, the server's own prefix and locator, and the host's transports; the
    // lease and announcement periods stay the profile file's.
    auto& d = pqos.wire_protocol().builtin.discovery_config;
    const auto& hd = host.wire_protocol().builtin.discovery_config;
    d.discoveryProtocol = hd.discoveryProtocol;
    d.m_DiscoveryServers = hd.m_DiscoveryServers;
    pqos.wire_protocol().prefix = host.wire_protocol().prefix;
    pqos.wire_protocol().builtin.metatrafficUnicastLocatorList =
        host.wire_protocol().builtin.metatrafficUnicastLocatorList;
    pqos.wire_protocol().builtin.initialPeersList = host.wire_protocol().builtin.initialPeersList;
    pqos.transport().user_transports = host.transport().user_transports;
    pqos.transport().use_builtin_transports = false;
  }
  pqos.name(name);  // the name identifies the process in discovery; everything else comes from the profile
  for (const auto& [key, value] : properties) pqos.properties().properties().emplace_back(key, value);
  // Discovery callbacks do not depend on the mask; with none, every entity's statuses stay its own.
  participant_ = factory->create_participant(static_cast<fdds::DomainId_t>(domain), pqos, listener,
                                             fdds::StatusMask::none());
  if (!participant_)
    throw DdsError("cannot create a DDS participant on domain " + std::to_string(domain) +
                   (secure_ ? " (DDS Security refused its credentials: see Fast DDS's error above)" : ""));
  // One partition per antenna keeps an antenna's samples and reliability traffic among its own processes
  // (docs/performance.md, "Scale"); "" beside it lets an outside reader with default QoS hear them.
  fdds::PublisherQos pub = fdds::PUBLISHER_QOS_DEFAULT;
  fdds::SubscriberQos sub = fdds::SUBSCRIBER_QOS_DEFAULT;
  if (antenna.empty()) {
    pub.partition().push_back("*");
    sub.partition().push_back("*");
  } else {
    pub.partition().push_back(antenna.c_str());
    pub.partition().push_back("");
    sub.partition().push_back(antenna.c_str());
  }
  publisher_ = participant_->create_publisher(pub);
  subscriber_ = participant_->create_subscriber(sub);
  if (!publisher_ || !subscriber_) throw DdsError("cannot create publisher/subscriber");
}

std::vector<std::string> Participant::matched_inputs() const {
  std::vector<std::string> out;
  std::lock_guard lock(last_mutex_);
  for (const auto& [name, r] : stream_readers_) {
    fdds::SubscriptionMatchedStatus st;
    if (r->get_subscription_matched_status(st) == ReturnCode_t::RETCODE_OK && st.current_count > 0 &&
        std::find(out.begin(), out.end(), name) == out.end())
      out.emplace_back(name);
  }
  return out;
}

Participant::~Participant() {
  if (participant_) {
    participant_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }
}

fdds::DataWriter* Participant::make_writer(fdds::Topic* topic, QosClass qos) {
  fdds::DataWriter* w = publisher_->create_datawriter_with_profile(topic, writer_profile(qos));
  if (!w)
    throw DdsError(std::string("cannot create writer on ") + topic->get_name() + " with profile " +
                   writer_profile(qos) +
                   (secure_ ? " (or its permissions do not let it publish there)" : ""));
  return w;
}

fdds::DataReader* Participant::make_reader(fdds::Topic* topic, QosClass qos, ReaderDepth depth) {
  fdds::DataReader* r = subscriber_->create_datareader_with_profile(topic, reader_profile(qos, depth));
  if (!r)
    throw DdsError(std::string("cannot create reader on ") + topic->get_name() + " with profile " +
                   reader_profile(qos, depth) +
                   (secure_ ? " (or its permissions do not let it subscribe there)" : ""));
  return r;
}

}  // namespace meridian::dds
