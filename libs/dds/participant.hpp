// The one thin DDS helper: a participant whose every reader and writer takes its QoS from a named
// profile of deploy/profiles (control, telemetry, state, command) and never from code.
#pragma once
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>

namespace meridian::dds {

namespace fdds = eprosima::fastdds::dds;
using ReturnCode_t = eprosima::fastrtps::types::ReturnCode_t;

/// QoS classes of DESIGN "Topics"; each names a data_writer and a data_reader profile. The two record
/// classes are reader-only profiles with a deep history, for recorders of control and telemetry topics.
enum class QosClass : std::uint8_t {
  kControl = 0,
  kTelemetry = 1,
  kState = 2,
  kCommand = 3,
  kRecordControl = 4,
  kRecordTelemetry = 5
};
const char* profile_name(QosClass qos);

class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

template <class T>
class Writer {
 public:
  Writer() = default;
  explicit Writer(fdds::DataWriter* w) : w_(w) {}
  /// Publishes one sample; false when DDS refused it. Safe in the periodic path.
  bool write(T& sample) { return w_ && w_->write(&sample); }
  fdds::DataWriter* raw() const { return w_; }
  /// Number of matched readers.
  std::size_t matched() const {
    fdds::PublicationMatchedStatus st;
    return (w_ && w_->get_publication_matched_status(st) == ReturnCodeOk())
               ? static_cast<std::size_t>(st.current_count)
               : 0;
  }

 private:
  static ReturnCode_t ReturnCodeOk() { return ReturnCode_t::RETCODE_OK; }
  fdds::DataWriter* w_ = nullptr;
};

template <class T>
class Reader {
 public:
  Reader() = default;
  explicit Reader(fdds::DataReader* r) : r_(r) {}
  /// Takes the next valid sample; false when none is waiting. Safe in the periodic path.
  bool take(T& sample) {
    fdds::SampleInfo info;
    while (r_ && r_->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
      if (info.valid_data) return true;
    }
    return false;
  }
  /// Blocks up to timeout for unread data.
  bool wait(std::chrono::nanoseconds timeout) {
    if (!r_) return false;
    const auto s = std::chrono::duration_cast<std::chrono::seconds>(timeout);
    const auto ns = timeout - s;
    return r_->wait_for_unread_message(eprosima::fastrtps::Duration_t(
        static_cast<std::int32_t>(s.count()), static_cast<std::uint32_t>(ns.count())));
  }
  fdds::DataReader* raw() const { return r_; }
  /// Number of matched writers.
  std::size_t matched() const {
    fdds::SubscriptionMatchedStatus st;
    return (r_ && r_->get_subscription_matched_status(st) == ReturnCode_t::RETCODE_OK) ? static_cast<std::size_t>(st.current_count) : 0;
  }

 private:
  fdds::DataReader* r_ = nullptr;
};

/// A domain participant created from the profile file. Throws DdsError at start-up.
class Participant {
 public:
  Participant(const std::string& profiles_xml, std::uint32_t domain, const std::string& name);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  template <class PubSubType>
  Writer<typename PubSubType::type> writer(const std::string& topic, QosClass qos) {
    return Writer<typename PubSubType::type>(make_writer(topic_for<PubSubType>(topic), qos));
  }
  template <class PubSubType>
  Reader<typename PubSubType::type> reader(const std::string& topic, QosClass qos) {
    return Reader<typename PubSubType::type>(make_reader(topic_for<PubSubType>(topic), qos));
  }
  std::uint32_t domain() const { return domain_; }
  fdds::DomainParticipant* raw() const { return participant_; }

 private:
  template <class PubSubType>
  fdds::Topic* topic_for(const std::string& name) {
    auto it = topics_.find(name);
    if (it != topics_.end()) return it->second;
    fdds::TypeSupport type(new PubSubType());
    if (type.register_type(participant_) != ReturnCode_t::RETCODE_OK &&
        participant_->find_type(type.get_type_name()).empty()) {
      throw DdsError("cannot register type " + type.get_type_name());
    }
    fdds::Topic* topic = participant_->create_topic(name, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    if (!topic) throw DdsError("cannot create topic " + name);
    topics_[name] = topic;
    return topic;
  }
  fdds::DataWriter* make_writer(fdds::Topic* topic, QosClass qos);
  fdds::DataReader* make_reader(fdds::Topic* topic, QosClass qos);

  std::uint32_t domain_;
  fdds::DomainParticipant* participant_ = nullptr;
  fdds::Publisher* publisher_ = nullptr;
  fdds::Subscriber* subscriber_ = nullptr;
  std::map<std::string, fdds::Topic*> topics_;
};

}  // namespace meridian::dds
