// Recordings: decode, CSV export (recording.hpp).
#include "recording.hpp"

#include <fastdds/rtps/common/SerializedPayload.h>

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <fstream>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <stdexcept>
#include <thread>

#include "csv/csv.hpp"
#include "dds/raw.hpp"
#include "idl/type_info.hpp"
#include "idl_json.hpp"
#include "time/tai.hpp"

namespace meridian::tools {

namespace md = meridian::dds;
namespace mc = meridian::mcap;
using nlohmann::json;

json decode_payload(const md::TopicInfo& topic, std::span<const std::uint8_t> bytes) {
  json out;
  bool ok = false;
  md::visit_topic(topic.name, [&](auto t) {
    using Tag = decltype(t);
    typename Tag::PubSub type;
    typename Tag::Type value;
    eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(bytes.size()));
    if (!bytes.empty()) std::memcpy(payload.data, bytes.data(), bytes.size());
    payload.length = static_cast<std::uint32_t>(bytes.size());
    try {
      ok = bytes.size() >= 4 && type.deserialize(&payload, &value);
    } catch (const std::exception&) {
      ok = false;
    }
    if (ok) out = value;
  });
  if (!ok)
    throw std::runtime_error(std::string(topic.name) + ": a payload of " + std::to_string(bytes.size()) +
                             " bytes does not decode as " + topic.type);
  return out;
}

namespace {

void add_columns(const meridian::idl::StructInfo& s, const std::string& prefix, std::vector<std::string> path,
                 std::vector<Column>& out, int depth) {
  if (depth > 8) throw std::runtime_error(std::string("type nesting too deep at ") + s.name);
  for (const auto& f : s.field_span()) {
    const std::string name = prefix + f.name;
    auto p = path;
    p.emplace_back(f.name);
    const auto* nested =
        f.kind == meridian::idl::FieldKind::kStruct ? meridian::idl::find_struct(f.type) : nullptr;
    if (f.sequence) {
      out.push_back({name, p, true});
    } else if (f.array > 0) {
      for (unsigned i = 0; i < f.array; ++i) {
        std::string index =
            std::to_string(i);  // "[i]", built without operator+ on a literal (GCC 12 -Wrestrict)
        index.insert(index.begin(), '[');
        index.push_back(']');
        auto pi = p;
        pi.push_back(index);
        const std::string ni = name + index;
        if (nested)
          add_columns(*nested, ni + ".", pi, out, depth + 1);
        else
          out.push_back({ni, pi, false});
      }
    } else if (nested) {
      add_columns(*nested, name + ".", p, out, depth + 1);
    } else {
      out.push_back({name, p, false});
    }
  }
}

const json* at_path(const json& j, const std::vector<std::string>& path) {
  const json* cur = &j;
  for (const auto& step : path) {
    if (!step.empty() && step.front() == '[') {
      const auto i = std::stoul(step.substr(1));
      if (!cur->is_array() || i >= cur->size()) return nullptr;
      cur = &(*cur)[i];
    } else {
      if (!cur->is_object() || !cur->contains(step)) return nullptr;
      cur = &(*cur)[step];
    }
  }
  return cur;
}

std::string cell(const json* v, bool json_text) {
  if (!v || v->is_null()) return "";
  if (json_text) return v->dump();
  if (v->is_string()) return v->get<std::string>();
  if (v->is_boolean()) return v->get<bool>() ? "true" : "false";
  return v->dump();  // numbers: shortest text that reads back to the same value
}

std::string iso_of_unix_ns(std::uint64_t ns) {
  return meridian::time::iso_utc(meridian::time::tai_from_unix_utc(static_cast<double>(ns) * 1e-9));
}

}  // namespace

std::vector<Column> columns_of(const std::string& type) {
  const auto* s = meridian::idl::find_struct(type);
  if (!s) throw std::runtime_error("no IDL description of " + type);
  std::vector<Column> out;
  add_columns(*s, "", {}, out, 0);
  return out;
}

ExportResult export_csv(const std::filesystem::path& mcap, const std::filesystem::path& dir,
                        const std::vector<std::string>& topics) {
  struct Out {
    const md::TopicInfo* topic = nullptr;
    std::vector<Column> columns;
    bool has_tai = false;
    std::unique_ptr<std::ofstream> file;
    std::unique_ptr<meridian::csv::Writer> csv;
    ExportResult::Topic result;
  };
  std::map<std::uint16_t, Out> outs;
  std::filesystem::create_directories(dir);
  ExportResult result;
  auto want = [&](const std::string& t) {
    if (topics.empty()) return true;
    for (const auto& w : topics)
      if (w == t) return true;
    return false;
  };
  for (const auto& w : topics)
    if (!md::find_topic(w)) throw std::runtime_error("no topic '" + w + "' in the catalogue");
  const auto summary = mc::read(mcap, [&](const mc::Channel& ch, const mc::Message& m) {
    auto it = outs.find(ch.id);
    if (it == outs.end()) {
      Out o;
      o.topic = md::find_topic(ch.topic);
      if (o.topic && want(ch.topic)) {
        o.columns = columns_of(o.topic->type);
        for (const auto& c : o.columns) o.has_tai = o.has_tai || c.name == "tai_ns";
        std::string file = ch.topic;
        for (auto& c : file)
          if (c == '/') c = '_';
        o.result.topic = ch.topic;
        o.result.file = dir / (file + ".csv");
        o.file = std::make_unique<std::ofstream>(o.result.file, std::ios::binary | std::ios::trunc);
        if (!*o.file) throw std::runtime_error(o.result.file.string() + ": cannot create");
        o.csv = std::make_unique<meridian::csv::Writer>(*o.file);
        std::vector<std::string> header = {"log_utc", "log_time_ns", "publish_time_ns"};
        if (o.has_tai) header.emplace_back("tai_utc");
        for (const auto& c : o.columns) header.push_back(c.name);
        o.csv->row(header);
      }
      it = outs.emplace(ch.id, std::move(o)).first;
    }
    auto& o = it->second;
    if (!o.csv) return;  // a topic not asked for, or not of this catalogue
    json v;
    try {
      v = decode_payload(*o.topic, m.data);
    } catch (const std::exception& e) {
      throw std::runtime_error(mcap.string() + ": message " + std::to_string(m.sequence) + " of " + ch.topic +
                               ": " + e.what());
    }
    std::vector<std::string> row = {iso_of_unix_ns(m.log_time), std::to_string(m.log_time),
                                    std::to_string(m.publish_time)};
    if (o.has_tai) {
      const json* tai = at_path(v, {"tai_ns"});
      row.push_back(tai && tai->is_number_integer() ? meridian::time::iso_utc(tai->get<std::int64_t>()) : "");
    }
    for (const auto& c : o.columns) row.push_back(cell(at_path(v, c.path), c.json_text));
    o.csv->row(row);
    ++o.result.rows;
    ++result.messages;
  });
  for (auto& [id, o] : outs)
    if (o.csv) {
      o.file->close();
      result.topics.push_back(o.result);
    }
  result.stopped = summary.stopped;
  return result;
}

}  // namespace meridian::tools

// --- replay ----------------------------------------------------------------------------------------------

namespace meridian::tools {

namespace {

/// What a reader's samples told so far, decoded from the catalogue's type and noted into `State` under a
/// lock; a replay waits on it until a condition of the state holds.
template <class State>
class Awaited final : public eprosima::fastdds::dds::DataReaderListener {
 public:
  using Note = void (*)(State&, const json&);
  Awaited(const md::TopicInfo& topic, Note note) : topic_(topic), note_(note) {}
  void on_data_available(eprosima::fastdds::dds::DataReader* r) override {
    md::RawSample s;
    eprosima::fastdds::dds::SampleInfo info;
    while (r->take_next_sample(&s, &info) == md::ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      try {
        const json v = decode_payload(topic_, s.bytes);
        std::lock_guard lock(mutex_);
        note_(state_, v);
      } catch (const std::exception&) {
      }
      cv_.notify_all();
    }
  }
  /// Waits until `ready(state)`; false after `guard`.
  template <class Ready>
  bool wait(std::chrono::duration<double> guard, Ready ready) {
    std::unique_lock lock(mutex_);
    return cv_.wait_for(lock, guard, [&] { return ready(state_); });
  }

 private:
  const md::TopicInfo& topic_;
  Note note_;
  std::mutex mutex_;
  std::condition_variable cv_;
  State state_{};
};

/// The newest tick of the answer topic seen so far.
struct AnsweredTicks {
  std::uint64_t newest = 0;
  bool any = false;
};
using Answers = Awaited<AnsweredTicks>;
void note_answer(AnsweredTicks& s, const json& v) {
  s.newest = std::max(s.newest, v.value("tick", std::uint64_t{0}));
  s.any = true;
}

/// The command sequence numbers an ack topic has answered.
using Acks = Awaited<std::set<std::uint64_t>>;
void note_ack(std::set<std::uint64_t>& seen, const json& v) {
  seen.insert(v.value("command_seq", std::uint64_t{0}));
}

/// The ack topic of a command topic ("meridian/servo/mode" -> "meridian/servo/ack"), or nullptr.
const md::TopicInfo* ack_topic_of(const md::TopicInfo& command) {
  const std::string name = command.name;
  const auto slash = name.rfind('/');
  if (command.qos != md::QosClass::kCommand || slash == std::string::npos) return nullptr;
  const auto* t = md::find_topic(name.substr(0, slash) + "/ack");
  return t && t != &command && std::string(t->type) == "meridian::msg::CommandAck" ? t : nullptr;
}

std::size_t matched(eprosima::fastdds::dds::DataWriter* w) {
  eprosima::fastdds::dds::PublicationMatchedStatus st;
  return w->get_publication_matched_status(st) == md::ReturnCode_t::RETCODE_OK
             ? static_cast<std::size_t>(st.current_count)
             : 0;
}

}  // namespace

ReplayResult replay(md::Participant& participant, const std::filesystem::path& mcap, const ReplayOptions& o) {
  struct Item {
    const md::TopicInfo* topic;
    std::vector<std::uint8_t> bytes;
    std::uint64_t log_time;
    bool marker = false;  // lockstep: the recorded answer of a tick (not replayed; the wait for the new one)
    std::uint64_t tick = 0;
  };
  for (const auto& t : o.topics)
    if (!md::find_topic(t)) throw std::runtime_error("no topic '" + t + "' in the catalogue");
  auto want = [&](const std::string& t) {
    return o.topics.empty() || std::find(o.topics.begin(), o.topics.end(), t) != o.topics.end();
  };
  const md::TopicInfo* clock = md::find_topic(md::topic::Clock::name);
  const md::TopicInfo* answer = o.lockstep ? md::find_topic(o.answer_topic) : nullptr;
  if (o.lockstep && !answer) throw std::runtime_error("no topic '" + o.answer_topic + "' in the catalogue");
  if (answer && want(answer->name) && !o.topics.empty())
    throw std::runtime_error(o.answer_topic + " is the answer: it cannot be replayed too");
  std::vector<Item> items;
  ReplayResult result;
  const auto summary = mc::read(mcap, [&](const mc::Channel& ch, const mc::Message& m) {
    const auto* t = md::find_topic(ch.topic);
    if (!t) return;
    if (t == answer) {
      Item it{t, {}, m.log_time, true, decode_payload(*t, m.data).value("tick", std::uint64_t{0})};
      items.push_back(std::move(it));
      return;
    }
    if (!want(ch.topic)) return;
    items.push_back({t, std::vector<std::uint8_t>(m.data.begin(), m.data.end()), m.log_time});
  });
  result.stopped = summary.stopped;
  // Reception order (a recorder writes what it took of each reader in one go, sorted by reception, and
  // takes every few tenths of a second: across two takes the order may not hold).
  std::stable_sort(items.begin(), items.end(),
                   [](const Item& x, const Item& y) { return x.log_time < y.log_time; });
  std::map<const md::TopicInfo*, eprosima::fastdds::dds::DataWriter*> writers;
  for (const auto& it : items)
    if (!it.marker) writers.emplace(it.topic, nullptr);
  for (const auto& t : o.topics)
    if (!writers.count(md::find_topic(t)))
      throw std::runtime_error(mcap.string() + " holds no message of " + t);
  if (o.lockstep && !writers.count(clock))
    throw std::runtime_error("lockstep replay needs meridian/clock among the topics");
  md::RawEndpoints raw(participant);
  for (auto& [t, w] : writers) w = raw.writer(*t);
  std::unique_ptr<Answers> answers;
  eprosima::fastdds::dds::DataReader* answer_reader = nullptr;
  // Lockstep: a replayed command is waited for until its ack arrives, before the next sample: the
  // command reaches the process before the inputs that follow it, as when it was recorded (two
  // writers' samples are not ordered on the wire). Not for an ack topic that is replayed too.
  std::map<const md::TopicInfo*, std::pair<std::unique_ptr<Acks>, eprosima::fastdds::dds::DataReader*>> acks;
  if (o.lockstep)
    for (const auto& [t, w] : writers)
      if (const auto* a = ack_topic_of(*t); a && !writers.count(a) && !acks.count(t)) {
        auto listener = std::make_unique<Acks>(*a, note_ack);
        auto* reader = raw.reader(*a, listener.get());
        acks[t] = {std::move(listener), reader};
      }
  if (o.lockstep) {
    answers = std::make_unique<Answers>(*answer, note_answer);
    answer_reader = raw.reader(*answer, answers.get());
    // On the recorded clock each tick goes: its clock sample, the inputs the recorded answer came after,
    // the wait for the new answer, then what the recording holds after the answer. The recording has
    // samples in the order they reached the recorder, which is not always the order they were written in
    // (a repaired sample arrives late, after the next tick's clock): once time has started, a sample of an
    // earlier tick goes back to that tick, before its answer.
    struct Keyed {
      std::int64_t group;
      int phase;  // 0 clock, 1 before the answer, 2 the answer, 3 after it
      std::size_t order;
    };
    std::vector<Keyed> keys;
    std::int64_t group = -1;
    bool answered = false;
    std::set<std::pair<const md::TopicInfo*, std::int64_t>> seen;
    for (std::size_t i = 0; i < items.size(); ++i) {
      auto& it = items[i];
      if (it.marker) {
        keys.push_back({static_cast<std::int64_t>(it.tick), 2, i});
        if (static_cast<std::int64_t>(it.tick) == group) answered = true;
        continue;
      }
      if (it.topic == clock) {
        group = static_cast<std::int64_t>(decode_payload(*clock, it.bytes).value("tick", std::uint64_t{0}));
        answered = false;
        keys.push_back({group, 0, i});
        continue;
      }
      // A sample that names its tick is that tick's input (the first of its topic for that tick); one
      // without (commands, state), or a repeat (the gateway's "unavailable" frame after the link went),
      // keeps its place before or after the answer.
      Keyed k{group, answered ? 3 : 1, i};
      if (group >= 0) {
        const json v = decode_payload(*it.topic, it.bytes);
        if (v.contains("tick") && v["tick"].is_number_unsigned()) {
          const auto t = static_cast<std::int64_t>(v["tick"].get<std::uint64_t>());
          if (seen.insert({it.topic, t}).second) k = {t, 1, i};
        }
      }
      keys.push_back(k);
    }
    std::stable_sort(keys.begin(), keys.end(), [](const Keyed& x, const Keyed& y) {
      return x.group != y.group ? x.group < y.group : x.phase < y.phase;
    });
    std::vector<Item> ordered;
    ordered.reserve(items.size());
    for (const auto& k : keys) ordered.push_back(std::move(items[k.order]));
    items = std::move(ordered);
  }
  // Every writer matched before the first message (the command class is never replayed to a late reader).
  const auto match_by = std::chrono::steady_clock::now() + std::chrono::duration<double>(o.match_wait_s);
  auto all_matched = [&] {
    for (const auto& [t, w] : writers)
      if (matched(w) == 0) return false;
    return true;
  };
  while (!all_matched() && std::chrono::steady_clock::now() < match_by)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  for (const auto& [t, w] : writers)
    if (matched(w) == 0) result.unmatched.emplace_back(t->name);
  // A writer that has matched a reader does not mean the reader has matched the writer, and a reader drops
  // what comes before: the first samples of a replay at the recorded pace (best-effort frames, stamped
  // many station seconds a wall second) were lost to a monitor 0.1 s late, its alarms raised 1.1 station
  // seconds late. Discovery settles both ways first, in every mode.
  std::this_thread::sleep_for(std::chrono::seconds(1));

  const auto guard = std::chrono::duration<double>(o.answer_guard_s);
  auto await_answer = [&](std::uint64_t tick) {
    if (answers->wait(guard, [tick](const AnsweredTicks& a) { return a.any && a.newest >= tick; })) return;
    ++result.unanswered;
    if (result.unanswered_ticks.size() < 10) result.unanswered_ticks.push_back(tick);
  };
  const auto start = std::chrono::steady_clock::now();
  std::uint64_t first = 0;
  for (const auto& it : items)
    if (!it.marker) {
      first = it.log_time;
      break;
    }
  std::optional<std::uint64_t> tick, awaited;  // the current tick; the last whose answer was waited for
  for (auto& it : items) {
    if (it.marker) {
      if (tick && it.tick == *tick && awaited != tick) {
        await_answer(*tick);
        awaited = tick;
      }
      continue;
    }
    if (o.lockstep && it.topic == clock) {
      // A tick whose answer the recording lacks is waited for before the next clock.
      if (tick && awaited != tick) {
        await_answer(*tick);
        awaited = tick;
      }
      tick = decode_payload(*clock, it.bytes).value("tick", std::uint64_t{0});
      ++result.ticks;
    } else if (!o.lockstep && o.rate > 0 && it.log_time > first) {
      const auto at = start + std::chrono::nanoseconds(static_cast<std::int64_t>(
                                  static_cast<double>(it.log_time - first) / o.rate));
      std::this_thread::sleep_until(at);
    }
    const auto ack = acks.find(it.topic);
    const std::uint64_t seq =
        ack == acks.end() ? 0 : decode_payload(*it.topic, it.bytes).value("seq", std::uint64_t{0});
    md::RawSample s{std::move(it.bytes)};
    if (writers[it.topic]->write(&s)) {
      ++result.messages;
      ++result.per_topic[it.topic->name];
      if (ack != acks.end() && !ack->second.first->wait(guard, [seq](const std::set<std::uint64_t>& seen) {
            return seen.count(seq) > 0;
          }))
        ++result.unacked;
    }
  }
  if (o.lockstep && tick && awaited != tick) await_answer(*tick);
  // Reliable writers: what was written is delivered before the writers go.
  for (auto& [t, w] : writers) w->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(5, 0));
  if (answer_reader) {
    answer_reader->set_listener(nullptr);
    participant.raw_subscriber()->delete_datareader(answer_reader);
  }
  for (auto& [t, a] : acks) {
    a.second->set_listener(nullptr);
    participant.raw_subscriber()->delete_datareader(a.second);
  }
  for (auto& [t, w] : writers) participant.raw_publisher()->delete_datawriter(w);
  return result;
}

}  // namespace meridian::tools
