// Acknowledgement of commands: every command topic has its ack topic (accepted, rejected with the
// reason, done), written by the process that executes the command.
#pragma once
#include <string>

#include "dds/fields.hpp"
#include "dds/participant.hpp"

namespace meridian::dds {

class AckWriter {
 public:
  /// Acks the commands of CommandTag on AckTag, numbering its own samples.
  template <class AckTag, class CommandTag>
  static AckWriter make(Participant& participant, std::string antenna) {
    static_assert(std::is_same_v<typename AckTag::Type, meridian::msg::CommandAck>);
    return AckWriter(participant.writer<AckTag>(), std::move(antenna), CommandTag::name);
  }
  /// Safe in the periodic path apart from the reason string's copy. A reason is cut to
  /// fields::kMaxReason characters.
  void send(std::int64_t tai_ns, std::uint64_t command_seq, meridian::msg::AckStatus status,
            const std::string& reason) {
    meridian::msg::CommandAck a;
    a.antenna(antenna_);
    a.tai_ns(tai_ns);
    a.seq(++seq_);
    a.command_topic(command_topic_);
    a.command_seq(command_seq);
    a.status(status);
    a.reason(fields::bounded(reason));
    writer_.write(a);
  }

 private:
  AckWriter(Writer<meridian::msg::CommandAck> w, std::string antenna, const char* command_topic)
      : writer_(w), antenna_(std::move(antenna)), command_topic_(command_topic) {}
  Writer<meridian::msg::CommandAck> writer_;
  std::string antenna_, command_topic_;
  std::uint64_t seq_ = 0;
};

}  // namespace meridian::dds
