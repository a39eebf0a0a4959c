// Participant set-up from XML profiles.
#include "dds/participant.hpp"

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>

#include <mutex>

namespace meridian::dds {

const char* profile_name(QosClass qos) {
  switch (qos) {
    case QosClass::kControl:
      return "control";
    case QosClass::kTelemetry:
      return "telemetry";
    case QosClass::kState:
      return "state";
    case QosClass::kCommand:
      return "command";
    case QosClass::kRecordControl:
      return "record_control";
    case QosClass::kRecordTelemetry:
      return "record_telemetry";
  }
  return "control";
}

Participant::Participant(const std::string& profiles_xml, std::uint32_t domain, const std::string& name)
    : domain_(domain) {
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  static std::mutex loaded_mutex;
  static std::string loaded;
  {
    std::lock_guard lock(loaded_mutex);
    if (loaded != profiles_xml) {
      if (factory->load_XML_profiles_file(profiles_xml) != ReturnCode_t::RETCODE_OK) {
        throw DdsError("cannot load QoS profiles from " + profiles_xml);
      }
      loaded = profiles_xml;
    }
  }
  fdds::DomainParticipantQos pqos;
  if (factory->get_participant_qos_from_profile("meridian_participant", pqos) != ReturnCode_t::RETCODE_OK) {
    throw DdsError(profiles_xml + ": no participant profile 'meridian_participant'");
  }
  pqos.name(name);  // the name identifies the process in discovery; everything else comes from the profile
  participant_ = factory->create_participant(static_cast<fdds::DomainId_t>(domain), pqos);
  if (!participant_) throw DdsError("cannot create a DDS participant on domain " + std::to_string(domain));
  publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (!publisher_ || !subscriber_) throw DdsError("cannot create publisher/subscriber");
}

Participant::~Participant() {
  if (participant_) {
    participant_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }
}

fdds::DataWriter* Participant::make_writer(fdds::Topic* topic, QosClass qos) {
  fdds::DataWriter* w = publisher_->create_datawriter_with_profile(topic, profile_name(qos));
  if (!w)
    throw DdsError(std::string("cannot create writer on ") + topic->get_name() + " with profile " +
                   profile_name(qos));
  return w;
}

fdds::DataReader* Participant::make_reader(fdds::Topic* topic, QosClass qos) {
  fdds::DataReader* r = subscriber_->create_datareader_with_profile(topic, profile_name(qos));
  if (!r)
    throw DdsError(std::string("cannot create reader on ") + topic->get_name() + " with profile " +
                   profile_name(qos));
  return r;
}

}  // namespace meridian::dds
