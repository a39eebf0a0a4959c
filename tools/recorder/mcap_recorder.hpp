// The recorder's core: raw readers on the chosen topics, each sample's serialized payload as received
// into an MCAP file (schema encoding omgidl with the IDL text, message encoding cdr), rotated by size
// or age, with every writer's sequence gaps counted as missed samples.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "dds/catalogue.hpp"
#include "dds/participant.hpp"
#include "dds/raw.hpp"
#include "mcap/mcap.hpp"

namespace meridian::recorder {

struct Options {
  std::filesystem::path dir;
  std::string stem;  // file names: <stem>-<UTC start>-<index>.mcap
  std::vector<const meridian::dds::TopicInfo*> topics;
  std::uint64_t rotate_bytes = 0;  // 0: never
  double rotate_s = 0;             // 0: never
  std::size_t chunk_bytes = 512 * 1024;
  double flush_s = 1.0;
  std::string compression = "zstd";   // the chunks': "zstd", "lz4" or "" (none)
  meridian::mcap::Metadata metadata;  // written into every file (station, antenna, domain, host)
};

struct TopicCount {
  std::string topic;
  std::uint64_t received = 0;  // recorded
  std::uint64_t missed = 0;    // writer sequence numbers that never arrived
  // Stream topics: samples that repeated their writer's newest one byte for byte (the resend to a reader
  // that matched late, dds::LastSample), counted and not recorded again.
  std::uint64_t repeated = 0;
};

/// Whether the recorder is missing samples now: from a count of missed samples that grew until `quiet`
/// passes without it growing again. The count itself is kept by the Recorder.
class MissWatch {
 public:
  explicit MissWatch(std::chrono::steady_clock::duration quiet) : quiet_(quiet) {}
  /// The missed count as it stands at `now`.
  void update(std::uint64_t missed, std::chrono::steady_clock::time_point now) {
    if (missed > seen_) last_ = now;
    seen_ = missed;
  }
  bool missing(std::chrono::steady_clock::time_point now) const { return last_ && now - *last_ < quiet_; }
  /// Samples were missed once, and none for `quiet` since.
  bool recovered(std::chrono::steady_clock::time_point now) const { return last_ && !missing(now); }
  std::chrono::steady_clock::duration quiet() const { return quiet_; }

 private:
  std::chrono::steady_clock::duration quiet_;
  std::uint64_t seen_ = 0;
  std::optional<std::chrono::steady_clock::time_point> last_;
};

class Recorder {
 public:
  /// Opens the readers on `raw` (a participant that opens nothing typed) and the first file. Throws
  /// McapError or DdsError.
  Recorder(meridian::dds::Participant& raw, Options options);
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  /// Call about ten times a second: takes what the readers hold, writes the open chunk once it is
  /// flush_s old, rotates by age.
  void tick();
  /// Stops the readers, writes the counters into the file's metadata and closes it.
  void close();

  std::vector<TopicCount> counts() const;
  std::uint64_t received() const;
  std::uint64_t missed() const;
  std::vector<std::filesystem::path> files() const;
  /// What the chunks written so far hold (every file): their records, and the same as stored (compressed).
  struct Volume {
    std::uint64_t records_bytes = 0, stored_bytes = 0;
  };
  Volume volume() const;
  /// The readers, by topic (for the ServiceState's matched inputs).
  const std::vector<std::pair<const meridian::dds::TopicInfo*, eprosima::fastdds::dds::DataReader*>>&
  readers() const {
    return readers_;
  }

 private:
  struct Stream {
    const meridian::dds::TopicInfo* topic;
    std::uint16_t channel = 0;
    std::uint32_t sequence = 0;
    TopicCount count;
    struct FromWriter {
      std::uint64_t seq = 0;
      std::vector<std::uint8_t> bytes;  // its newest sample (stream topics only)
    };
    std::map<eprosima::fastrtps::rtps::GUID_t, FromWriter> writers;
  };
  void take_all();
  void open_file();
  void close_file();
  meridian::mcap::Metadata counters() const;

  meridian::dds::Participant& raw_;
  Options options_;
  meridian::dds::RawEndpoints endpoints_;
  mutable std::mutex mutex_;
  std::vector<Stream> streams_;
  std::vector<std::pair<const meridian::dds::TopicInfo*, eprosima::fastdds::dds::DataReader*>> readers_;
  std::unique_ptr<meridian::mcap::Writer> file_;
  std::vector<std::filesystem::path> files_;
  Volume closed_volume_;  // of the files closed before the open one
  std::chrono::steady_clock::time_point file_opened_{}, chunk_since_{};
  bool chunk_open_ = false;
  bool closed_ = false;
  std::string started_utc_;
};

}  // namespace meridian::recorder
