// Recordings: decode, CSV export (recording.hpp).
#include "recording.hpp"

#include <fastdds/rtps/common/SerializedPayload.h>

#include <cstring>
#include <fstream>
#include <memory>
#include <stdexcept>

#include "csv/csv.hpp"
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
