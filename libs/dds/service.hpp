// What every Meridian process shares: SIGINT/SIGTERM wired to a stop flag, and its ServiceState on the
// state class (meridian/system/state).
#pragma once
#include <atomic>
#include <string>

#include "commonPubSubTypes.h"
#include "dds/participant.hpp"
#include "systemPubSubTypes.h"
#include "time/clock.hpp"

namespace meridian::dds {

/// Installs handlers for SIGINT and SIGTERM that set the flag stop_requested() reads.
void install_stop_handlers();
bool stop_requested();
void request_stop();

class ServiceStateWriter {
 public:
  ServiceStateWriter(Participant& participant, const std::string& antenna, const std::string& service,
                     const meridian::time::Clock& clock);
  /// Publishes the state with its reason; repeats are suppressed unless force. Not for the periodic path
  /// when the state changes often; the loops call it only on transitions.
  void set(meridian::msg::ServiceStateKind state, const std::string& reason, bool force = false);
  meridian::msg::ServiceStateKind state() const { return last_.state(); }

 private:
  Writer<meridian::msg::ServiceState> writer_;
  const meridian::time::Clock& clock_;
  meridian::msg::ServiceState last_;
  bool written_ = false;
};

/// Acknowledges the commands of one topic (DESIGN: accepted, rejected with reason, done). Writes on
/// `ack_topic`, command class, numbering its own samples.
class AckWriter {
 public:
  AckWriter(Participant& participant, const std::string& ack_topic, std::string antenna,
            std::string command_topic)
      : writer_(participant.writer<meridian::msg::CommandAckPubSubType>(ack_topic, QosClass::kCommand)),
        antenna_(std::move(antenna)),
        command_topic_(std::move(command_topic)) {}
  void send(meridian::time::TaiNs tai, std::uint64_t command_seq, meridian::msg::AckStatus status,
            const std::string& reason) {
    meridian::msg::CommandAck a;
    a.antenna(antenna_);
    a.tai_ns(tai);
    a.seq(++seq_);
    a.command_topic(command_topic_);
    a.command_seq(command_seq);
    a.status(status);
    a.reason(reason);
    writer_.write(a);
  }

 private:
  Writer<meridian::msg::CommandAck> writer_;
  std::string antenna_, command_topic_;
  std::uint64_t seq_ = 0;
};

/// Topic names of the catalogue.
namespace topic {
inline constexpr const char* kClock = "meridian/clock";
inline constexpr const char* kEncoder = "meridian/hw/encoder";
inline constexpr const char* kReceiver = "meridian/hw/receiver";
inline constexpr const char* kHealth = "meridian/hw/health";
inline constexpr const char* kDrive = "meridian/hw/drive";
inline constexpr const char* kBurstRequest = "meridian/hw/burst_request";
inline constexpr const char* kBurst = "meridian/hw/burst";
inline constexpr const char* kServoStatus = "meridian/servo/status";
inline constexpr const char* kServoMode = "meridian/servo/mode";
inline constexpr const char* kServoAck = "meridian/servo/ack";
inline constexpr const char* kServiceState = "meridian/system/state";
inline constexpr const char* kSimCommand = "meridian/sim/command";
inline constexpr const char* kSimAck = "meridian/sim/ack";
inline constexpr const char* kSimTruth = "meridian/sim/truth";
inline constexpr const char* kPredictRequest = "meridian/predict/request";
inline constexpr const char* kPredictAck = "meridian/predict/ack";
inline constexpr const char* kPredictTable = "meridian/predict/table";
inline constexpr const char* kPointingCommand = "meridian/pointing/command";
inline constexpr const char* kPointingRequest = "meridian/pointing/request";
inline constexpr const char* kPointingAck = "meridian/pointing/ack";
inline constexpr const char* kPointingState = "meridian/pointing/state";
inline constexpr const char* kAlarm = "meridian/alarm";
inline constexpr const char* kTrackError = "meridian/autotrack/error";
inline constexpr const char* kAutotrackRequest = "meridian/autotrack/request";
inline constexpr const char* kAutotrackAck = "meridian/autotrack/ack";
inline constexpr const char* kAutotrackState = "meridian/autotrack/state";
inline constexpr const char* kCorrection = "meridian/augment/correction";
}  // namespace topic

}  // namespace meridian::dds
