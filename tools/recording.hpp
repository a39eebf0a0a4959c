// What the tools do with a recording (an MCAP file of meridian-recorder): decode its CDR payloads by the
// catalogue's types, export one CSV per topic, and read it for replay and the post-pass report.
#pragma once
#include <cstdint>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <vector>

#include "dds/catalogue.hpp"
#include "dds/participant.hpp"
#include "mcap/mcap.hpp"

namespace meridian::tools {

/// A payload (CDR with its encapsulation header) of `topic`'s catalogue type as JSON (every field, enums
/// by name). Throws std::runtime_error when the bytes do not decode.
nlohmann::json decode_payload(const meridian::dds::TopicInfo& topic, std::span<const std::uint8_t> bytes);

/// The CSV columns of a type: every field in IDL order, struct members as "a.b", fixed arrays as "a[i]"
/// (struct arrays "axis[0].angle_rad"); a sequence is one column holding its JSON text.
struct Column {
  std::string name;
  std::vector<std::string> path;  // member names and "[i]" steps into the JSON of a sample
  bool json_text = false;
};
std::vector<Column> columns_of(const std::string& type);

struct ExportResult {
  struct Topic {
    std::string topic;
    std::filesystem::path file;
    std::uint64_t rows = 0;
  };
  std::vector<Topic> topics;
  std::uint64_t messages = 0;
  std::string stopped;  // the recording was cut short: where the read stopped ("" when whole)
};

/// One RFC 4180 file per topic with messages, named after the topic ("meridian_servo_status.csv"):
/// time columns (log_utc and log_time_ns: reception; publish_time_ns: the writer's stamp; when the type has
/// tai_ns, tai_utc: that TAI stamp as UTC), then the type's columns. Throws McapError on a file that breaks
/// the specification and std::runtime_error on a payload that does not decode (naming topic and message).
ExportResult export_csv(const std::filesystem::path& mcap, const std::filesystem::path& dir,
                        const std::vector<std::string>& topics = {});

struct ReplayOptions {
  std::vector<std::string> topics;  // empty: every topic of the recording the catalogue knows
  double rate = 1.0;      // real time: speed factor of the recorded log times; 0: as fast as possible
  bool lockstep = false;  // on the recorded clock: each meridian/clock tick after the last one answered
  std::string answer_topic = "meridian/hw/drive";  // lockstep: the topic whose sample of tick k answers it
  double answer_guard_s = 10.0;  // lockstep: a tick unanswered this long is counted and passed
  double match_wait_s = 10.0;    // how long every writer waits for a reader before the first message
};

struct ReplayResult {
  std::uint64_t messages = 0;
  std::map<std::string, std::uint64_t> per_topic;
  std::uint64_t ticks = 0, unanswered = 0;  // lockstep
  std::uint64_t unacked = 0;  // lockstep: replayed commands whose ack did not come within the guard
  std::vector<std::uint64_t> unanswered_ticks;  // the first ten
  std::vector<std::string> unmatched;           // topics no reader took
  std::string stopped;                          // the recording was cut short there
};

/// Publishes a recording again on `participant` (which must open nothing typed), each payload as
/// recorded, in recorded order. Throws std::runtime_error on an unknown topic or a topic the recording
/// does not hold.
ReplayResult replay(meridian::dds::Participant& participant, const std::filesystem::path& mcap,
                    const ReplayOptions& options);

}  // namespace meridian::tools
