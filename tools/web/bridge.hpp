// The console's DDS side: one reader of every catalogue topic, as bytes, each sample decoded to JSON
// once and handed to the hub for every viewer (the station sees one subscriber however many viewers
// there are); one writer of each command topic the console may write, kept open so that a click finds
// its executor matched.
#pragma once
#include <nlohmann/json.hpp>

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "dds/catalogue.hpp"
#include "dds/participant.hpp"
#include "dds/raw.hpp"
#include "foxglove.hpp"

namespace meridian::web {

/// Which topics the console's participants may read and write (with DDS Security: their identities'
/// grants); an empty test allows every topic.
struct Access {
  std::function<bool(const meridian::dds::TopicInfo&)> read, write;
};

class Bridge {
 public:
  /// `raw`: a participant that opens nothing typed (the readers); `typed`: the command writers' (nullptr:
  /// none, a console that takes no commands). `antenna`: the one the console serves. A topic `access`
  /// does not allow gets no reader or writer (a publish to it is refused as one the console does not
  /// write).
  Bridge(meridian::dds::Participant& raw, meridian::dds::Participant* typed, std::string antenna, Hub& hub,
         const Access& access = {});
  /// Takes every reader's samples and hands them on; returns how many.
  std::size_t poll();
  /// Writes a client's command: the antenna (this console's), the station time and a sequence number of
  /// the console's writer are filled in; every other field as the client gave it, checked by the IDL's
  /// JSON reader (a field the type lacks, or of the wrong type, is refused with its path).
  PublishResult publish(const meridian::dds::TopicInfo& topic, const nlohmann::json& message,
                        const std::string& who);
  const std::vector<std::pair<const meridian::dds::TopicInfo*, eprosima::fastdds::dds::DataReader*>>&
  readers() const {
    return readers_;
  }
  std::uint64_t undecodable() const { return undecodable_; }

 private:
  meridian::dds::RawEndpoints raw_;
  std::string antenna_;
  Hub& hub_;
  std::vector<std::pair<const meridian::dds::TopicInfo*, eprosima::fastdds::dds::DataReader*>> readers_;
  std::map<std::string, std::function<PublishResult(nlohmann::json&)>> writers_;
  std::uint64_t seq_ = 0;
  std::uint64_t undecodable_ = 0;
  std::mutex publish_mu_;
};

}  // namespace meridian::web
