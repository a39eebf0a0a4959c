// The station's alarm catalogue: every alarm code the monitor knows, its component, severity, what
// raises and clears it, the safety action it asks of the servo and the operator's text. The one place an
// alarm exists; docs/alarms.md is generated from it (meridian-monitor --catalogue).
#pragma once
#include <span>
#include <string>
#include <string_view>

namespace meridian::monitor {

/// Mirrors meridian::msg::Severity (idl/common.idl), same order.
enum class Severity : int { kInfo = 0, kWarning = 1, kSerious = 2, kCritical = 3 };
/// Mirrors meridian::msg::SafetyAction (idl/monitor.idl).
enum class Action : int { kNone = 0, kStandby = 1, kStow = 2 };

const char* severity_name(Severity s);
const char* action_name(Action a);

struct AlarmRule {
  const char* code;       // exact, or ending in ".*": the prefix and one or more segments ("pointing.*")
  const char* component;  // the part of the station at fault (components())
  Severity severity;
  Action action;
  const char* source;  // "monitor" for the monitor's own rules, else the service that reports it
  const char* raises;
  const char* clears;
  const char* text;   // what the operator is told: what is wrong, what to do
  double debounce_s;  // the monitor's rules: the condition holds this long before it is raised
  double clear_s;     // ... and is gone this long before it is cleared
};

std::span<const AlarmRule> catalogue();
/// The rule of a code ("hyd.supply_low.1" finds "hyd.supply_low.*"); nullptr when none.
const AlarmRule* find_rule(std::string_view code);

/// The components a diagnosis or an alarm names, with one line each.
struct Component {
  const char* name;
  const char* what;
};
std::span<const Component> components();

/// docs/alarms.md.
std::string catalogue_markdown();

}  // namespace meridian::monitor
