// Raw (serialized) endpoints (raw.hpp).
#include "dds/raw.hpp"

#include <cstring>
#include <stdexcept>

namespace meridian::dds {

using eprosima::fastrtps::rtps::InstanceHandle_t;
using eprosima::fastrtps::rtps::SerializedPayload_t;

fdds::TopicDataType* make_type(const TopicInfo& topic) {
  fdds::TopicDataType* out = nullptr;
  visit_topic(topic.name, [&](auto t) { out = new typename decltype(t)::PubSub(); });
  if (!out) throw DdsError(std::string("no catalogue type for topic ") + topic.name);
  return out;
}

RawType::RawType(std::unique_ptr<fdds::TopicDataType> real) : real_(std::move(real)) {
  setName(real_->getName());
  m_typeSize = real_->m_typeSize;
  m_isGetKeyDefined = real_->m_isGetKeyDefined;
  auto_fill_type_object(false);
  auto_fill_type_information(false);
}

bool RawType::serialize(void* data, SerializedPayload_t* payload) {
  const auto& b = static_cast<RawSample*>(data)->bytes;
  if (b.size() < 4 || b.size() > payload->max_size) return false;
  std::memcpy(payload->data, b.data(), b.size());
  payload->length = static_cast<std::uint32_t>(b.size());
  payload->encapsulation = b[1] == 1 ? CDR_LE : CDR_BE;
  return true;
}

bool RawType::deserialize(SerializedPayload_t* payload, void* data) {
  auto& b = static_cast<RawSample*>(data)->bytes;
  b.assign(payload->data, payload->data + payload->length);
  return true;
}

std::function<std::uint32_t()> RawType::getSerializedSizeProvider(void* data) {
  const auto n = static_cast<std::uint32_t>(static_cast<RawSample*>(data)->bytes.size());
  return [n] { return n; };
}

bool RawType::getKey(void* data, InstanceHandle_t* handle, bool force_md5) {
  if (!m_isGetKeyDefined) return false;
  auto& b = static_cast<RawSample*>(data)->bytes;
  SerializedPayload_t payload(static_cast<std::uint32_t>(b.size()));
  std::memcpy(payload.data, b.data(), b.size());
  payload.length = static_cast<std::uint32_t>(b.size());
  void* typed = real_->createData();
  const bool ok = real_->deserialize(&payload, typed) && real_->getKey(typed, handle, force_md5);
  real_->deleteData(typed);
  return ok;
}

const char* record_profile(QosClass qos) {
  switch (qos) {
    case QosClass::kControl:
      return "record_control";
    case QosClass::kTelemetry:
      return "record_telemetry";
    case QosClass::kState:
      return "record_state";
    case QosClass::kCommand:
      return "record_command";
  }
  return "record_control";
}

fdds::Topic* RawEndpoints::topic_for(const TopicInfo& topic) {
  auto* p = participant_.raw();
  if (auto* d = p->lookup_topicdescription(topic.name)) {
    auto* t = dynamic_cast<fdds::Topic*>(d);
    if (!t) throw DdsError(std::string(topic.name) + ": not a topic");
    return t;
  }
  fdds::TypeSupport type(new RawType(std::unique_ptr<fdds::TopicDataType>(make_type(topic))));
  if (type.register_type(p) != ReturnCode_t::RETCODE_OK)
    throw DdsError(std::string("cannot register the raw type of ") + topic.name +
                   " (this participant has it typed already?)");
  fdds::Topic* t = p->create_topic(topic.name, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  if (!t) throw DdsError(std::string("cannot create topic ") + topic.name);
  return t;
}

fdds::DataReader* RawEndpoints::reader(const TopicInfo& topic, fdds::DataReaderListener* listener) {
  fdds::Topic* t = topic_for(topic);
  const char* profile = record_profile(topic.qos);
  fdds::DataReader* r = participant_.raw_subscriber()->create_datareader_with_profile(
      t, profile, listener, listener ? fdds::StatusMask::data_available() : fdds::StatusMask::none());
  if (!r)
    throw DdsError(std::string("cannot create a recording reader on ") + topic.name + " with profile " +
                   profile +
                   (participant_.secure() ? " (or its permissions do not let it subscribe there)" : ""));
  return r;
}

fdds::DataWriter* RawEndpoints::writer(const TopicInfo& topic) {
  fdds::Topic* t = topic_for(topic);
  fdds::DataWriter* w =
      participant_.raw_publisher()->create_datawriter_with_profile(t, writer_profile(topic.qos));
  if (!w)
    throw DdsError(std::string("cannot create a replay writer on ") + topic.name + " with profile " +
                   writer_profile(topic.qos) +
                   (participant_.secure() ? " (or its permissions do not let it publish there)" : ""));
  return w;
}

}  // namespace meridian::dds
