// The recorder's core (mcap_recorder.hpp).
#include "mcap_recorder.hpp"

#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <set>

#include "idl/type_info.hpp"

namespace meridian::recorder {

namespace fdds = eprosima::fastdds::dds;
namespace mc = meridian::mcap;
using steady = std::chrono::steady_clock;

namespace {

std::uint64_t ns_of(const eprosima::fastrtps::rtps::Time_t& t) {
  if (t.seconds() < 0) return 0;
  return static_cast<std::uint64_t>(t.seconds()) * 1000000000ull + t.nanosec();
}

std::uint64_t now_unix_ns() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                        std::chrono::system_clock::now().time_since_epoch())
                                        .count());
}

std::string utc_stamp() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y%m%dT%H%M%SZ", &tm);
  return buf;
}

}  // namespace

Recorder::Recorder(meridian::dds::Participant& raw, Options options)
    : raw_(raw), options_(std::move(options)), endpoints_(raw) {
  if (options_.topics.empty()) throw mc::McapError("the recorder was given no topic");
  std::filesystem::create_directories(options_.dir);
  started_utc_ = utc_stamp();
  for (const auto* t : options_.topics) {
    Stream s;
    s.topic = t;
    s.count.topic = t->name;
    streams_.push_back(std::move(s));
  }
  open_file();
  // Readers last: they take samples from their creation on, and tick() writes them.
  readers_.reserve(streams_.size());
  for (std::size_t i = 0; i < streams_.size(); ++i) {
    // Taken by tick(), not by a listener: the recorder's work then does not wake at the moment every
    // sample arrives, which is the moment the station's loop runs (the deep record history holds what
    // arrives between two ticks).
    auto* r = endpoints_.reader(*streams_[i].topic, nullptr);
    std::lock_guard lock(mutex_);
    readers_.emplace_back(streams_[i].topic, r);
  }
}

Recorder::~Recorder() {
  try {
    close();
  } catch (const std::exception&) {
  }
}

void Recorder::open_file() {
  const auto index = files_.size() + 1;
  char name[64];
  std::snprintf(name, sizeof name, "-%s-%03zu.mcap", started_utc_.c_str(), index);
  const auto path = options_.dir / (options_.stem + name);
  file_ = std::make_unique<mc::Writer>(
      path, mc::Writer::Options{options_.chunk_bytes, "", "meridian-recorder", options_.compression});
  files_.push_back(path);
  std::map<std::string, std::uint16_t> schemas;
  for (auto& s : streams_) {
    const std::string type = s.topic->type;
    auto it = schemas.find(type);
    if (it == schemas.end()) {
      const auto* info = meridian::idl::find_struct(type);
      if (!info) throw mc::McapError(std::string("no IDL description of ") + type);
      it = schemas.emplace(type, file_->add_schema(type, "omgidl", info->schema)).first;
    }
    s.channel = file_->add_channel(it->second, s.topic->name, "cdr",
                                   {{"dds_type", type},
                                    {"qos_class", meridian::dds::qos_name(s.topic->qos)},
                                    {"description", s.topic->description}});
    s.sequence = 0;
  }
  auto meta = options_.metadata;
  meta["file_index"] = std::to_string(index);
  meta["started_utc"] = started_utc_;
  meta["time"] =
      "log_time: reception, publish_time: the writer's source timestamp, both ns since 1970 UTC (the "
      "system clock); the payloads' tai_ns fields are TAI";
  file_->add_metadata("meridian.recording", meta);
  file_->flush();
  file_opened_ = steady::now();
  chunk_open_ = false;
}

mc::Metadata Recorder::counters() const {
  mc::Metadata m;
  std::uint64_t received = 0, missed = 0;
  for (const auto& s : streams_) {
    m["received." + s.count.topic] = std::to_string(s.count.received);
    m["missed." + s.count.topic] = std::to_string(s.count.missed);
    m["repeated." + s.count.topic] = std::to_string(s.count.repeated);
    received += s.count.received;
    missed += s.count.missed;
  }
  m["received"] = std::to_string(received);
  m["missed"] = std::to_string(missed);
  m["note"] =
      "counts since the recorder started, over all its files; missed: writer sequence numbers that never "
      "arrived (lost on the way, or overwritten in a keep-last writer before they were sent); repeated: a "
      "stream writer's newest sample sent again to a reader that matched late, not recorded twice";
  return m;
}

void Recorder::close_file() {
  if (!file_) return;
  file_->add_metadata("meridian.counters", counters());
  file_->close();
  closed_volume_.records_bytes += file_->chunk_records_bytes();
  closed_volume_.stored_bytes += file_->bytes();
  file_.reset();
}

Recorder::Volume Recorder::volume() const {
  std::lock_guard lock(mutex_);
  Volume v = closed_volume_;
  if (file_) {
    v.records_bytes += file_->chunk_records_bytes();
    v.stored_bytes += file_->bytes();
  }
  return v;
}

void Recorder::take_all() {
  std::lock_guard lock(mutex_);
  if (closed_ || !file_) return;
  // Every reader's samples, then written in the order they arrived (reception time), not reader by reader.
  struct Taken {
    std::size_t stream;
    std::uint64_t log_time, publish_time;
    std::vector<std::uint8_t> bytes;
  };
  std::vector<Taken> taken;
  for (std::size_t index = 0; index < readers_.size(); ++index) {
    auto& s = streams_[index];
    fdds::DataReader* r = readers_[index].second;
    const bool stream = s.topic->qos == meridian::dds::QosClass::kControl ||
                        s.topic->qos == meridian::dds::QosClass::kTelemetry;
    meridian::dds::RawSample sample;
    fdds::SampleInfo info;
    while (r->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      const auto& id = info.sample_identity;
      const std::uint64_t seq = id.sequence_number().to64long();
      auto [it, first] = s.writers.try_emplace(id.writer_guid());
      auto& w = it->second;
      if (!first && seq > w.seq + 1) s.count.missed += seq - w.seq - 1;
      if (first || seq > w.seq) w.seq = seq;
      if (stream) {
        // A stream writer sends its newest sample again when a reader matches late: the same tick and
        // stamp, already recorded.
        if (!first && sample.bytes == w.bytes) {
          ++s.count.repeated;
          continue;
        }
        w.bytes = sample.bytes;
      }
      ++s.count.received;
      std::uint64_t log_time = ns_of(info.reception_timestamp);
      if (log_time == 0) log_time = now_unix_ns();
      taken.push_back({index, log_time, ns_of(info.source_timestamp), std::move(sample.bytes)});
      sample.bytes = {};
    }
  }
  std::stable_sort(taken.begin(), taken.end(),
                   [](const Taken& x, const Taken& y) { return x.log_time < y.log_time; });
  for (auto& t : taken) {
    if (options_.rotate_bytes > 0 && file_->bytes() + file_->pending_bytes() >= options_.rotate_bytes) {
      close_file();
      open_file();
    }
    auto& s = streams_[t.stream];
    file_->write({s.channel, ++s.sequence, t.log_time, t.publish_time, t.bytes});
    if (!chunk_open_) {
      chunk_open_ = true;
      chunk_since_ = steady::now();
    }
  }
}

void Recorder::tick() {
  take_all();
  std::lock_guard lock(mutex_);
  if (closed_ || !file_) return;
  const auto now = steady::now();
  if (options_.rotate_s > 0 && now - file_opened_ >= std::chrono::duration<double>(options_.rotate_s)) {
    close_file();
    open_file();
    return;
  }
  if (chunk_open_ && now - chunk_since_ >= std::chrono::duration<double>(options_.flush_s)) {
    file_->flush();
    chunk_open_ = false;
  }
  if (file_->pending_bytes() == 0) chunk_open_ = false;
}

void Recorder::close() {
  {
    std::lock_guard lock(mutex_);
    if (closed_) return;
  }
  // Whatever the readers hold, then the file.
  take_all();
  std::lock_guard lock(mutex_);
  closed_ = true;
  for (auto& [topic, r] : readers_) raw_.raw_subscriber()->delete_datareader(r);
  readers_.clear();
  close_file();
}

std::vector<TopicCount> Recorder::counts() const {
  std::lock_guard lock(mutex_);
  std::vector<TopicCount> out;
  for (const auto& s : streams_) out.push_back(s.count);
  return out;
}

std::uint64_t Recorder::received() const {
  std::lock_guard lock(mutex_);
  std::uint64_t n = 0;
  for (const auto& s : streams_) n += s.count.received;
  return n;
}

std::uint64_t Recorder::missed() const {
  std::lock_guard lock(mutex_);
  std::uint64_t n = 0;
  for (const auto& s : streams_) n += s.count.missed;
  return n;
}

std::vector<std::filesystem::path> Recorder::files() const {
  std::lock_guard lock(mutex_);
  return files_;
}

}  // namespace meridian::recorder
