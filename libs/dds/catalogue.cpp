// The catalogue's tables, expanded from the one list in catalogue.hpp.
#include "dds/catalogue.hpp"

namespace meridian::dds {

namespace {
const ProcessInfo kProcesses[] = {
#define MERIDIAN_X(id, bin, folder, role) {Process::k##id, bin, folder, role},
    MERIDIAN_PROCESSES(MERIDIAN_X)
#undef MERIDIAN_X
};

const TopicInfo kTopics[] = {
#define MERIDIAN_X(tag, name, type, qos, writers, readers, desc) \
  {TopicId::k##tag, #tag, name, "meridian::msg::" #type, QosClass::qos, writers, readers, desc},
    MERIDIAN_TOPICS(MERIDIAN_X)
#undef MERIDIAN_X
};
static_assert(std::size(kTopics) == static_cast<std::size_t>(TopicId::kCount));
static_assert(std::size(kProcesses) == static_cast<std::size_t>(Process::kCount));
static_assert(static_cast<unsigned>(Process::kCount) <= 32, "ProcessSet is 32 bits");
}  // namespace

const char* qos_name(QosClass qos) {
  switch (qos) {
    case QosClass::kControl:
      return "control";
    case QosClass::kTelemetry:
      return "telemetry";
    case QosClass::kState:
      return "state";
    case QosClass::kCommand:
      return "command";
  }
  return "?";
}

std::span<const ProcessInfo> processes() { return kProcesses; }
const ProcessInfo& process_info(Process p) { return kProcesses[static_cast<std::size_t>(p)]; }
const ProcessInfo* find_process(std::string_view binary) {
  for (const auto& p : kProcesses)
    if (binary == p.binary) return &p;
  return nullptr;
}

std::span<const TopicInfo> topics() { return kTopics; }
const TopicInfo& topic_info(TopicId id) { return kTopics[static_cast<std::size_t>(id)]; }
const TopicInfo* find_topic(std::string_view name) {
  for (const auto& t : kTopics)
    if (name == t.name) return &t;
  return nullptr;
}

}  // namespace meridian::dds
