// The one thin DDS helper: a participant whose readers and writers are opened by topic tag from the
// catalogue (dds/catalogue.hpp), taking type and QoS profile from it, never from code.
#pragma once
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "dds/catalogue.hpp"

namespace meridian::dds {

namespace fdds = eprosima::fastdds::dds;
using ReturnCode_t = eprosima::fastrtps::types::ReturnCode_t;

/// Reader history: the class's own, or the deep record profiles (record_control, record_telemetry) a
/// recorder uses so that no sample of a lockstep run is overwritten before it is taken. State and command
/// readers keep their class's profile either way.
enum class ReaderDepth : std::uint8_t { kClass = 0, kRecord = 1 };

/// Profile names in deploy/profiles/meridian.xml.
const char* writer_profile(QosClass qos);
const char* reader_profile(QosClass qos, ReaderDepth depth);

/// Largest domain id Fast DDS accepts with the default port parameters (port base 7400, domain gain 250:
/// the user unicast port of domain 232 is the last below 65536). Fast DDS aborts the process inside
/// participant creation beyond it, so it is checked first.
inline constexpr std::uint32_t kMaxDomain = 232;

class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Writes refused by DDS, per participant, with a throttled log line naming the topic.
struct WriteFailures {
  std::atomic<std::uint64_t> count{0};
  void record(const char* topic);
};

/// The newest sample of a stream writer (control and telemetry classes), sent again to readers that
/// match after it was written. These classes are volatile, so a reader that matches a moment late (a
/// process restarted into a running station) would otherwise miss the sample of the tick everyone is
/// waiting on; readers check stamps and ticks, so a repeat of the newest sample is harmless.
class LastSampleBase {
 public:
  virtual ~LastSampleBase() = default;
  virtual void resend_if_new_readers() = 0;
  virtual void forget() = 0;
};

template <class T>
class LastSample final : public LastSampleBase {
 public:
  explicit LastSample(fdds::DataWriter* w) : w_(w) {}
  void store(const T& sample) {
    std::lock_guard lock(mutex_);
    last_ = sample;
  }
  void resend_if_new_readers() override {
    fdds::PublicationMatchedStatus st;
    if (w_->get_publication_matched_status(st) != ReturnCode_t::RETCODE_OK) return;
    // Every match counts, not how many are matched now: a reader replaced between two looks (a process
    // killed and started again) leaves the current count as it was, and would miss the newest sample.
    const auto matched = static_cast<std::size_t>(std::max(0, st.total_count));
    std::lock_guard lock(mutex_);
    if (matched > seen_ && last_) w_->write(&*last_);
    seen_ = matched;
  }
  void forget() override {
    std::lock_guard lock(mutex_);
    last_.reset();
  }

 private:
  fdds::DataWriter* w_;
  std::mutex mutex_;
  std::optional<T> last_;
  std::size_t seen_ = 0;
};

template <class T>
class Writer {
 public:
  Writer() = default;
  Writer(fdds::DataWriter* w, WriteFailures* failures, const char* topic,
         std::shared_ptr<LastSample<T>> last = nullptr)
      : w_(w), failures_(failures), topic_(topic), last_(std::move(last)) {}
  /// Publishes one sample; false (counted, logged throttled) when DDS refused it, or could not serialize
  /// it (a string beyond the type's bound throws inside Fast CDR: that sample is not sent). Safe in the
  /// periodic path (a stream writer keeps a copy of its newest sample for late readers).
  bool write(T& sample) {
    if (last_) last_->store(sample);
    try {
      if (w_ && w_->write(&sample)) return true;
    } catch (const std::exception&) {
      // counted below as a refused write
    }
    if (failures_) failures_->record(topic_);
    return false;
  }
  fdds::DataWriter* raw() const { return w_; }
  const char* topic() const { return topic_; }
  /// Number of matched readers.
  std::size_t matched() const {
    fdds::PublicationMatchedStatus st;
    return (w_ && w_->get_publication_matched_status(st) == ReturnCode_t::RETCODE_OK)
               ? static_cast<std::size_t>(st.current_count)
               : 0;
  }

 private:
  fdds::DataWriter* w_ = nullptr;
  WriteFailures* failures_ = nullptr;
  const char* topic_ = "";
  std::shared_ptr<LastSample<T>> last_;
};

/// The command class is never replayed, so a sender whose command found no ack writes it again (a
/// reader that matched after the first write never saw it). A command reader hands each (writer, seq)
/// over once: the repeats of the last 64 commands are dropped and counted.
class CommandRepeats {
 public:
  /// True the first time this writer's `seq` is seen.
  bool first(const fdds::InstanceHandle_t& writer, std::uint64_t seq);
  std::uint64_t dropped() const { return dropped_; }

 private:
  struct Seen {
    fdds::InstanceHandle_t writer;
    std::uint64_t seq = 0;
  };
  std::vector<Seen> seen_;  // a ring of the newest kDepth
  std::size_t next_ = 0;
  std::uint64_t dropped_ = 0;
  static constexpr std::size_t kDepth = 64;
};

template <class T>
class Reader {
 public:
  Reader() = default;
  Reader(fdds::DataReader* r, const char* topic, std::shared_ptr<CommandRepeats> repeats = nullptr)
      : r_(r), topic_(topic), repeats_(std::move(repeats)) {}
  /// Takes the next valid sample; false when none is waiting. Safe in the periodic path.
  bool take(T& sample) {
    fdds::InstanceHandle_t writer;
    return take(sample, writer);
  }
  /// Takes the next valid sample and the handle of the writer that wrote it.
  bool take(T& sample, fdds::InstanceHandle_t& writer) {
    fdds::SampleInfo info;
    while (r_ && r_->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      if constexpr (requires { sample.seq(); }) {
        if (repeats_ && !repeats_->first(info.publication_handle, sample.seq())) continue;
      }
      writer = info.publication_handle;
      return true;
    }
    return false;
  }
  /// Repeated commands dropped (command-class readers; 0 for the others).
  std::uint64_t repeats_dropped() const { return repeats_ ? repeats_->dropped() : 0; }
  /// Blocks up to timeout for unread data (tools only; loops wait on a node::Waiter).
  bool wait(std::chrono::nanoseconds timeout) {
    if (!r_) return false;
    const auto s = std::chrono::duration_cast<std::chrono::seconds>(timeout);
    const auto ns = timeout - s;
    return r_->wait_for_unread_message(eprosima::fastrtps::Duration_t(
        static_cast<std::int32_t>(s.count()), static_cast<std::uint32_t>(ns.count())));
  }
  fdds::DataReader* raw() const { return r_; }
  const char* topic() const { return topic_; }
  /// Number of matched writers.
  std::size_t matched() const {
    fdds::SubscriptionMatchedStatus st;
    return (r_ && r_->get_subscription_matched_status(st) == ReturnCode_t::RETCODE_OK)
               ? static_cast<std::size_t>(st.current_count)
               : 0;
  }
  /// Matched writers not known to be dead: a writer that has not asserted its liveliness yet counts (it
  /// has just matched); one that missed its lease (a killed or frozen process) does not.
  std::size_t alive_writers() const {
    fdds::LivelinessChangedStatus st;
    if (!r_ || r_->get_liveliness_changed_status(st) != ReturnCode_t::RETCODE_OK) return 0;
    const std::size_t m = matched();
    const auto dead = static_cast<std::size_t>(std::max(0, st.not_alive_count));
    return m > dead ? m - dead : 0;
  }

 private:
  fdds::DataReader* r_ = nullptr;
  const char* topic_ = "";
  std::shared_ptr<CommandRepeats> repeats_;
};

/// A domain participant created from the profile file. Throws DdsError at start-up.
class Participant {
 public:
  /// `name` identifies the process in discovery. The domain must be within [0, kMaxDomain].
  /// `host_profile` (XML text) and `host_profile_name`, when given, are the per-host participant profile
  /// the station file generates (config/deployment.hpp): its discovery protocol, servers and locators
  /// and its transports replace the profile file's; everything else stays the profile file's.
  /// `properties`, when given, are added to the participant's (DDS Security's plugins and files,
  /// security/security.hpp).
  using Properties = std::vector<std::pair<std::string, std::string>>;
  /// `listener`, when given, hears discovery from the participant's creation on (meridianctl topics).
  /// `antenna`, when given, keeps the participant's traffic within that antenna's DDS partition: its
  /// readers match only writers of that partition (and station-wide ones), its writers that partition and
  /// the default one (an outside reader with default QoS still hears them). Without it the participant is
  /// station-wide: it reads and writes every partition ("*").
  Participant(const std::string& profiles_xml, std::uint32_t domain, const std::string& name,
              const std::string& host_profile_name = "", const std::string& host_profile = "",
              const Properties& properties = {}, fdds::DomainParticipantListener* listener = nullptr,
              const std::string& antenna = "");
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  template <class Tag>
  Writer<typename Tag::Type> writer() {
    fdds::DataWriter* w = make_writer(topic_for<Tag>(), Tag::qos);
    std::shared_ptr<LastSample<typename Tag::Type>> last;
    if (Tag::qos == QosClass::kControl || Tag::qos == QosClass::kTelemetry) {
      last = std::make_shared<LastSample<typename Tag::Type>>(w);
      std::lock_guard lock(last_mutex_);
      last_samples_.push_back(last);
    }
    return Writer<typename Tag::Type>(w, &failures_, Tag::name, last);
  }
  /// Sends each stream writer's newest sample again to readers matched since it was written. Call from
  /// the loop thread between its waits (node::Waiter does); cheap when nothing matched.
  void resend_to_late_readers() {
    std::lock_guard lock(last_mutex_);
    for (auto& l : last_samples_) l->resend_if_new_readers();
  }
  /// Drops every stream writer's kept sample: a process that stops speaking for its antenna (a servo
  /// standing by for another) must not send its last, stale sample to readers that match later.
  void forget_last_samples() {
    std::lock_guard lock(last_mutex_);
    for (auto& l : last_samples_) l->forget();
  }
  template <class Tag>
  Reader<typename Tag::Type> reader(ReaderDepth depth = ReaderDepth::kClass) {
    fdds::DataReader* r = make_reader(topic_for<Tag>(), Tag::qos, depth);
    if (Tag::qos == QosClass::kControl || Tag::qos == QosClass::kTelemetry) {
      std::lock_guard lock(last_mutex_);
      stream_readers_.emplace_back(Tag::name, r);
    }
    return Reader<typename Tag::Type>(
        r, Tag::name, Tag::qos == QosClass::kCommand ? std::make_shared<CommandRepeats>() : nullptr);
  }
  /// The stream topics (control, telemetry) this participant reads that have at least one matched writer,
  /// in the order the readers were made. Not for the periodic path's every tick (one status call each).
  std::vector<std::string> matched_inputs() const;
  /// Counts a stream reader of another participant of this process among matched_inputs() (the
  /// recorder's raw readers, on a participant of their own); remove it before that participant goes.
  void add_stream_reader(const char* topic, fdds::DataReader* r) {
    std::lock_guard lock(last_mutex_);
    stream_readers_.emplace_back(topic, r);
  }
  void remove_stream_reader(fdds::DataReader* r) {
    std::lock_guard lock(last_mutex_);
    std::erase_if(stream_readers_, [r](const auto& e) { return e.second == r; });
  }
  std::uint32_t domain() const { return domain_; }
  fdds::DomainParticipant* raw() const { return participant_; }
  fdds::Publisher* raw_publisher() const { return publisher_; }
  fdds::Subscriber* raw_subscriber() const { return subscriber_; }
  std::uint64_t write_failures() const { return failures_.count.load(); }
  /// True when the participant runs with DDS Security.
  bool secure() const { return secure_; }

 private:
  template <class Tag>
  fdds::Topic* topic_for() {
    auto it = topics_.find(Tag::name);
    if (it != topics_.end()) return it->second;
    fdds::TypeSupport type(new typename Tag::PubSub());
    if (type.register_type(participant_) != ReturnCode_t::RETCODE_OK &&
        participant_->find_type(type.get_type_name()).empty()) {
      throw DdsError("cannot register type " + type.get_type_name());
    }
    fdds::Topic* topic = participant_->create_topic(Tag::name, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    if (!topic) throw DdsError(std::string("cannot create topic ") + Tag::name);
    topics_[Tag::name] = topic;
    return topic;
  }
  fdds::DataWriter* make_writer(fdds::Topic* topic, QosClass qos);
  fdds::DataReader* make_reader(fdds::Topic* topic, QosClass qos, ReaderDepth depth);

  std::uint32_t domain_;
  bool secure_ = false;
  fdds::DomainParticipant* participant_ = nullptr;
  fdds::Publisher* publisher_ = nullptr;
  fdds::Subscriber* subscriber_ = nullptr;
  std::map<std::string, fdds::Topic*> topics_;
  WriteFailures failures_;
  mutable std::mutex last_mutex_;
  std::vector<std::shared_ptr<LastSampleBase>> last_samples_;
  std::vector<std::pair<const char*, fdds::DataReader*>> stream_readers_;
};

}  // namespace meridian::dds
