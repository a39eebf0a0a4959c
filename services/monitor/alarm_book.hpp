// The monitor's alarm records: debounce, latching, acknowledgement, mute and the safety actions to ask.
// Pure (no DDS, no database, no clock): times are given; the node publishes and stores what changed.
#pragma once
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "alarm_catalogue.hpp"
#include "time/tai.hpp"

namespace meridian::monitor {

using meridian::time::TaiNs;

/// Mirrors meridian::msg::AlarmPhase.
enum class Phase : int { kNormal = 0, kActive = 1, kAcked = 2, kLatched = 3 };
const char* phase_name(Phase p);

struct Record {
  std::string code;
  std::string component;
  Phase phase = Phase::kNormal;
  bool active = false;
  Severity severity = Severity::kInfo;
  Severity highest = Severity::kInfo;
  std::string text;
  std::string source;
  TaiNs changed = 0;
  TaiNs raised = 0;
  TaiNs cleared = 0;
  std::uint32_t raises = 0;
  std::string acknowledged_by;
  TaiNs acknowledged = 0;
  TaiNs muted_until = 0;
  std::string muted_by;
  std::string mute_why;
  Action action = Action::kNone;
  std::string action_result;
};

/// One row of the history: what happened to an alarm, when, by whom.
struct Event {
  TaiNs t = 0;
  std::string code;
  std::string kind;  // raised, cleared, acknowledged, muted, unmuted, mute_expired, normal, action, severity
  Severity severity = Severity::kInfo;
  std::string user;
  std::string text;
};

/// A safety action the node is to ask of the servo for an alarm just raised.
struct ActionRequest {
  std::string code;
  Action action = Action::kNone;
  TaiNs raised = 0;  // the stamp the alarm was raised at (its frame's, for a rule judged on a frame)
};

class AlarmBook {
 public:
  /// A rule the monitor evaluates: `holds` is the condition now (the caller applied the hysteresis band
  /// with active(code)); raised after it held for the rule's debounce, cleared after it was gone for its
  /// clear time. `debounce_s`/`clear_s` < 0: the catalogue's.
  void observe(const std::string& code, bool holds, Severity severity, const std::string& text, TaiNs now,
               double debounce_s = -1, double clear_s = -1);
  /// A condition a service reported (already debounced by it): raised or cleared at once.
  void report(const std::string& code, bool active, Severity severity, const std::string& text,
              const std::string& source, TaiNs now);
  /// Operator requests; a refusal's reason, or nullopt when done.
  std::optional<std::string> acknowledge(const std::string& code, const std::string& user, TaiNs now);
  std::optional<std::string> mute(const std::string& code, const std::string& user, const std::string& why,
                                  double duration_s, TaiNs now);
  std::optional<std::string> unmute(const std::string& code, const std::string& user, TaiNs now);
  /// Mute expiry.
  void tick(TaiNs now);
  /// What the servo answered to an alarm's safety action.
  void action_result(const std::string& code, const std::string& result, TaiNs now);

  /// Records as the database had them (a restarted monitor); not published as changes.
  void restore(const Record& r);
  bool active(const std::string& code) const;
  const Record* find(const std::string& code) const;
  const std::map<std::string, Record>& records() const { return records_; }

  /// Codes whose record changed since the last call, the history rows to store and the actions to ask.
  std::vector<std::string> take_changed();
  std::vector<Event> take_events();
  std::vector<ActionRequest> take_actions();

 private:
  struct Pending {
    bool set = false;
    bool holds = false;
    TaiNs since = 0;
  };
  Record& record(const std::string& code, TaiNs now);
  void raise(Record& r, Severity severity, const std::string& text, const std::string& source, TaiNs now);
  void clear(Record& r, const std::string& text, TaiNs now);
  void event(const Record& r, const char* kind, TaiNs t, const std::string& user, const std::string& text);
  void touch(Record& r, TaiNs now);

  std::map<std::string, Record> records_;
  std::map<std::string, Pending> pending_;
  std::vector<std::string> changed_;
  std::vector<Event> events_;
  std::vector<ActionRequest> actions_;
};

}  // namespace meridian::monitor
