// Topics as serialized payloads: a reader that hands over each sample's bytes exactly as they arrived
// (CDR with its 4-byte encapsulation header) and a writer that sends bytes as they were recorded. The
// recorder and replay use them; the type name, key and size bound are the catalogue type's, so they match
// the station's typed endpoints.
#pragma once
#include <fastdds/dds/topic/TopicDataType.hpp>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "dds/catalogue.hpp"
#include "dds/participant.hpp"

namespace meridian::dds {

/// One sample as bytes (the data pointer a raw reader takes into and a raw writer writes from).
struct RawSample {
  std::vector<std::uint8_t> bytes;
};

/// The catalogue type of `topic`, as Fast DDS's type support (new object; the caller owns it).
fdds::TopicDataType* make_type(const TopicInfo& topic);

/// A topic data type that stands for `real` on the wire but whose samples are RawSample. Keys are
/// computed by decoding the bytes with `real`, so instances are the same as the typed endpoints'.
class RawType final : public fdds::TopicDataType {
 public:
  explicit RawType(std::unique_ptr<fdds::TopicDataType> real);
  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override;
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override;
  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override;
  void* createData() override { return new RawSample(); }
  void deleteData(void* data) override { delete static_cast<RawSample*>(data); }
  bool getKey(void* data, eprosima::fastrtps::rtps::InstanceHandle_t* handle,
              bool force_md5 = false) override;

 private:
  std::unique_ptr<fdds::TopicDataType> real_;
};

/// A participant's endpoints on topics by name, as bytes. The participant must not open the same topic
/// typed (a topic has one type per participant): a recorder or replay tool keeps a participant of its own
/// for this.
class RawEndpoints {
 public:
  explicit RawEndpoints(Participant& participant) : participant_(participant) {}
  /// A reader with the record profile of the topic's class (record_control, record_telemetry,
  /// record_state, record_command: every sample kept until taken, reliability and durability as the
  /// class). `listener` (may be null) gets on_data_available.
  fdds::DataReader* reader(const TopicInfo& topic, fdds::DataReaderListener* listener = nullptr);
  /// A writer with the class's writer profile.
  fdds::DataWriter* writer(const TopicInfo& topic);

 private:
  fdds::Topic* topic_for(const TopicInfo& topic);
  Participant& participant_;
};

/// The record reader profile of a class (deploy/profiles/meridian.xml).
const char* record_profile(QosClass qos);

}  // namespace meridian::dds
