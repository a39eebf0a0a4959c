// The topic catalogue: the one place a topic exists. Each line gives its name, IDL type, QoS class, the
// processes that write and read it, and what it carries. Participant::writer<topic::X>() and
// reader<topic::X>() take the type and the QoS profile from here, so a topic cannot be opened with
// another type or class; docs/topics.md, meridianctl echo and the recorders are generated from it.
#pragma once
#include <cstdint>
#include <span>
#include <string_view>

#include "clockPubSubTypes.h"
#include "commonPubSubTypes.h"
#include "hardwarePubSubTypes.h"
#include "monitorPubSubTypes.h"
#include "pointingPubSubTypes.h"
#include "predictPubSubTypes.h"
#include "servoPubSubTypes.h"
#include "simPubSubTypes.h"
#include "systemPubSubTypes.h"
#include "trackPubSubTypes.h"

namespace meridian::dds {

/// QoS classes (docs/architecture.md "Topics and QoS"); each names a data_writer and a data_reader
/// profile of deploy/profiles/meridian.xml.
enum class QosClass : std::uint8_t { kControl = 0, kTelemetry = 1, kState = 2, kCommand = 3 };
const char* qos_name(QosClass qos);

/// The station's processes, as writers and readers of topics: X(identifier, binary, folder, role).
#define MERIDIAN_PROCESSES(X)                                                                             \
  X(Sim, "meridian-sim", "sim",                                                                           \
    "simulated antenna and receiver behind the hardware protocol; lockstep time master")                  \
  X(Gateway, "meridian-gateway", "gateway", "the only process that talks to hardware")                    \
  X(Servo, "meridian-servo", "services/servo", "position loop, operating modes and safety")               \
  X(Predict, "meridian-predict", "services/predict", "predict tables for the station's targets")          \
  X(Pointing, "meridian-pointing", "services/pointing", "pass plan and one axis command per tick")        \
  X(Autotrack, "meridian-autotrack", "services/autotrack", "receiver volts to track errors; acquisition") \
  X(Augment, "meridian-augment", "services/augment", "program-track correction from the track error")     \
  X(Monitor, "meridian-monitor", "services/monitor", "alarms, health limits, liveness, initialization")   \
  X(Scenario, "meridian-scenario", "tools", "scripted runs and their records")                            \
  X(Ctl, "meridianctl", "tools", "the operator's command line")                                           \
  X(Launcher, "meridian-launcher", "tools/launcher",                                                      \
    "one per machine: starts, supervises and stops the processes placed on it")                           \
  X(Discovery, "meridian-discovery", "tools/launcher",                                                    \
    "a DDS discovery server of a station across machines (primary or backup)")                            \
  X(Recorder, "meridian-recorder", "tools/recorder",                                                      \
    "records topics as received into MCAP files (every topic unless told which)")                         \
  X(Web, "meridian-web", "tools/web",                                                                     \
    "the operator console: the page, every topic over WebSocket (Foxglove protocol), the page's commands")

enum class Process : std::uint8_t {
#define MERIDIAN_X(id, bin, folder, role) k##id,
  MERIDIAN_PROCESSES(MERIDIAN_X)
#undef MERIDIAN_X
      kCount
};

using ProcessSet = std::uint32_t;
namespace proc {
#define MERIDIAN_X(id, bin, folder, role) \
  inline constexpr ProcessSet id = ProcessSet{1} << static_cast<unsigned>(Process::k##id);
MERIDIAN_PROCESSES(MERIDIAN_X)
#undef MERIDIAN_X
inline constexpr ProcessSet All = (ProcessSet{1} << static_cast<unsigned>(Process::kCount)) - 1;
/// Every process of a station that runs a loop (not the tools).
inline constexpr ProcessSet Services =
    Sim | Gateway | Servo | Predict | Pointing | Autotrack | Augment | Monitor;
}  // namespace proc

struct ProcessInfo {
  Process id;
  const char* binary;
  const char* folder;
  const char* role;
};
std::span<const ProcessInfo> processes();
const ProcessInfo& process_info(Process p);
/// By binary name; nullptr when unknown.
const ProcessInfo* find_process(std::string_view binary);

// X(tag, name, IDL type, QoS class, writers, readers, description)
#define MERIDIAN_TOPICS(X)                                                                                  \
  X(Clock, "meridian/clock", ClockTick, kControl, proc::Sim,                                                \
    proc::Servo | proc::Pointing | proc::Autotrack | proc::Augment | proc::Monitor | proc::Scenario,        \
    "lockstep station clock: tick k and its TAI stamp, the sim being the time master")                      \
  X(Encoder, "meridian/hw/encoder", Encoder, kControl, proc::Gateway,                                       \
    proc::Servo | proc::Pointing | proc::Autotrack | proc::Augment | proc::Monitor,                         \
    "per axis encoder angle, tach, limit switches, brake, valve current, one per hardware frame")           \
  X(Receiver, "meridian/hw/receiver", Receiver, kControl, proc::Gateway, proc::Autotrack | proc::Monitor,   \
    "receiver error volts, AGC and lock, one per hardware frame")                                           \
  X(Health, "meridian/hw/health", Health, kTelemetry, proc::Gateway, proc::Monitor,                         \
    "slow health channels (supplies, pressures, flows, temperatures), interlocks, breakers, link")          \
  X(Drive, "meridian/hw/drive", DriveCommand, kControl, proc::Servo, proc::Gateway | proc::Sim,             \
    "valve drive, brake release and enable per axis for the hardware tick it answers (the sim reads "       \
    "only its liveliness, in lockstep)")                                                                    \
  X(BurstRequest, "meridian/hw/burst_request", BurstRequest, kCommand, proc::Ctl | proc::Monitor,           \
    proc::Gateway, "a burst of raw samples of one hardware channel at a given rate")                        \
  X(Burst, "meridian/hw/burst", RawBurst, kCommand, proc::Gateway, proc::Ctl | proc::Monitor,               \
    "the raw samples answering a burst request, or why it was refused")                                     \
  X(ServoStatus, "meridian/servo/status", ServoStatus, kTelemetry, proc::Servo,                             \
    proc::Augment | proc::Scenario | proc::Monitor,                                                         \
    "servo mode with its cause, per axis command, angle, error and drive, loop timing")                     \
  X(ServoMode, "meridian/servo/mode", ModeCommand, kCommand,                                                \
    proc::Ctl | proc::Web | proc::Scenario | proc::Autotrack | proc::Monitor, proc::Servo,                  \
    "operating mode commands, now or at a station time")                                                    \
  X(ServoAck, "meridian/servo/ack", CommandAck, kCommand, proc::Servo,                                      \
    proc::Ctl | proc::Scenario | proc::Monitor, "acknowledgements of mode commands")                        \
  X(ServiceState, "meridian/system/state", ServiceState, kState, proc::All,                                 \
    proc::Ctl | proc::Scenario | proc::Gateway | proc::Servo | proc::Monitor | proc::Launcher,              \
    "each process's lifecycle state with its reason, host, pid and start (one gateway, one servo per "      \
    "antenna)")                                                                                             \
  X(LoopStats, "meridian/system/loop_stats", LoopStats, kTelemetry,                                         \
    proc::Services | proc::Launcher | proc::Discovery | proc::Recorder | proc::Web,                         \
    proc::Ctl | proc::Monitor,                                                                              \
    "each process's loop: iterations, compute time, jitter, overruns, late inputs, lockstep waits, write "  \
    "failures")                                                                                             \
  X(SimCommand, "meridian/sim/command", SimCommand, kCommand, proc::Scenario | proc::Ctl, proc::Sim,        \
    "start, hold at a station time, resume or stop the simulated station; inject a fault into its plant")   \
  X(SimAck, "meridian/sim/ack", CommandAck, kCommand, proc::Sim, proc::Scenario | proc::Ctl,                \
    "acknowledgements of sim commands")                                                                     \
  X(SimTruth, "meridian/sim/truth", SimTruth, kControl, proc::Sim, proc::Scenario,                          \
    "what only the sim knows: true axis states, watchdog, true target and RF axis, receiver noise")         \
  X(PredictRequest, "meridian/predict/request", TargetRequest, kCommand,                                    \
    proc::Ctl | proc::Web | proc::Scenario, proc::Predict,                                                  \
    "target requests: element sets, ENV vectors, stars, Sun, Moon, fixed positions")                        \
  X(PredictAck, "meridian/predict/ack", CommandAck, kCommand, proc::Predict, proc::Ctl | proc::Scenario,    \
    "acknowledgements of target requests")                                                                  \
  X(PredictTable, "meridian/predict/table", PredictTable, kState, proc::Predict, proc::Pointing,            \
    "the active target's predict table at 1 s (az/el, X/Y, range, range rate)")                             \
  X(PointingCommand, "meridian/pointing/command", AxisCommand, kControl, proc::Pointing,                    \
    proc::Servo | proc::Augment | proc::Scenario,                                                           \
    "axis position, velocity and acceleration demands, one per servo tick")                                 \
  X(PointingRequest, "meridian/pointing/request", PointingRequest, kCommand,                                \
    proc::Ctl | proc::Web | proc::Scenario | proc::Autotrack, proc::Pointing,                               \
    "follow, release, time and position biases, spiral scan")                                               \
  X(PointingAck, "meridian/pointing/ack", CommandAck, kCommand, proc::Pointing, proc::Ctl | proc::Scenario, \
    "acknowledgements of pointing requests")                                                                \
  X(PointingState, "meridian/pointing/state", PointingState, kState, proc::Pointing,                        \
    proc::Ctl | proc::Scenario | proc::Predict,                                                             \
    "the active plan: target, strategy, announcements, biases, scan, and the request behind it")            \
  X(Alarm, "meridian/alarm", Alarm, kState,                                                                 \
    proc::Pointing | proc::Autotrack | proc::Servo | proc::Gateway | proc::Launcher,                        \
    proc::Monitor | proc::Ctl,                                                                              \
    "conditions raised and cleared by the services, one instance per antenna and code")                     \
  X(TrackError, "meridian/autotrack/error", TrackError, kControl, proc::Autotrack,                          \
    proc::Servo | proc::Augment, "angular track error from the receiver, one per receiver sample")          \
  X(AutotrackRequest, "meridian/autotrack/request", AcquireRequest, kCommand,                               \
    proc::Ctl | proc::Web | proc::Scenario, proc::Autotrack,                                                \
    "acquisition by spiral scan, then AUTOTRACK or AUGMENT")                                                \
  X(AutotrackAck, "meridian/autotrack/ack", CommandAck, kCommand, proc::Autotrack,                          \
    proc::Ctl | proc::Scenario, "acknowledgements of acquisition requests")                                 \
  X(AutotrackState, "meridian/autotrack/state", AutotrackState, kState, proc::Autotrack,                    \
    proc::Ctl | proc::Scenario, "acquisition phase, signal and AGC")                                        \
  X(Correction, "meridian/augment/correction", Correction, kControl, proc::Augment, proc::Servo,            \
    "program-track correction added to the pointing command in AUGMENT, one per track error")               \
  X(AugmentEstimate, "meridian/augment/estimate", PredictErrorEstimate, kState, proc::Augment,              \
    proc::Ctl | proc::Scenario,                                                                             \
    "the predict-error estimate: time bias, RF-axis misalignment, residual, each with its sigma")           \
  X(AlarmState, "meridian/monitor/alarm", AlarmState, kState, proc::Monitor, proc::Ctl | proc::Scenario,    \
    "the monitor's alarm records: phase, severity, raise and clear, acknowledgement, mute, safety action")  \
  X(MonitorRequest, "meridian/monitor/request", MonitorRequest, kCommand,                                   \
    proc::Ctl | proc::Web | proc::Scenario, proc::Monitor,                                                  \
    "acknowledge, mute or unmute an alarm; run the initialization")                                         \
  X(MonitorAck, "meridian/monitor/ack", CommandAck, kCommand, proc::Monitor, proc::Ctl | proc::Scenario,    \
    "acknowledgements of monitor requests")                                                                 \
  X(StationReadiness, "meridian/monitor/readiness", StationReadiness, kState, proc::Monitor,                \
    proc::Ctl | proc::Scenario, "READY or NOT_READY with the initialization's checks")                      \
  X(MonitorPace, "meridian/monitor/pace", MonitorPace, kControl, proc::Monitor, proc::Servo,                \
    "lockstep: the newest frame the monitor judged and its newest servo command; the servo waits for "      \
    "each while a readiness verification runs")

enum class TopicId : std::uint8_t {
#define MERIDIAN_X(tag, name, type, qos, writers, readers, desc) k##tag,
  MERIDIAN_TOPICS(MERIDIAN_X)
#undef MERIDIAN_X
      kCount
};

struct TopicInfo {
  TopicId id;
  const char* tag;
  const char* name;
  const char* type;  // scoped IDL type, e.g. "meridian::msg::Encoder"
  QosClass qos;
  ProcessSet writers;
  ProcessSet readers;  // the station's own readers; tools (the scenario runner, the recorder) may read any
  const char* description;
};

/// Compile-time tags, one per topic: topic::Encoder::Type is meridian::msg::Encoder, and so on.
namespace topic {
#define MERIDIAN_X(tag_, name_, type_, qos_, writers_, readers_, desc_) \
  struct tag_ {                                                         \
    using Type = meridian::msg::type_;                                  \
    using PubSub = meridian::msg::type_##PubSubType;                    \
    static constexpr TopicId id = TopicId::k##tag_;                     \
    static constexpr const char* name = name_;                          \
    static constexpr QosClass qos = QosClass::qos_;                     \
  };
MERIDIAN_TOPICS(MERIDIAN_X)
#undef MERIDIAN_X
}  // namespace topic

std::span<const TopicInfo> topics();
const TopicInfo& topic_info(TopicId id);
/// By name; nullptr when the catalogue has no such topic.
const TopicInfo* find_topic(std::string_view name);

/// Calls f(topic::Tag{}) for every topic of the catalogue, in catalogue order.
template <class F>
void for_each_topic(F&& f) {
#define MERIDIAN_X(tag, name, type, qos, writers, readers, desc) f(topic::tag{});
  MERIDIAN_TOPICS(MERIDIAN_X)
#undef MERIDIAN_X
}

/// Calls f(topic::Tag{}) for the topic named `name`; false when there is none.
template <class F>
bool visit_topic(std::string_view name, F&& f) {
  bool found = false;
  for_each_topic([&](auto t) {
    if (!found && name == decltype(t)::name) {
      found = true;
      f(t);
    }
  });
  return found;
}

}  // namespace meridian::dds
