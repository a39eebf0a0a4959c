#include "alarm_book.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "dds/fields.hpp"

namespace meridian::monitor {

using meridian::time::nanoseconds;

const char* phase_name(Phase p) {
  switch (p) {
    case Phase::kNormal:
      return "NORMAL";
    case Phase::kActive:
      return "ACTIVE";
    case Phase::kAcked:
      return "ACKED";
    case Phase::kLatched:
      return "LATCHED";
  }
  return "?";
}

Record& AlarmBook::record(const std::string& code, TaiNs now) {
  auto it = records_.find(code);
  if (it != records_.end()) return it->second;
  Record r;
  r.code = code;
  r.changed = now;
  if (const auto* rule = find_rule(code)) {
    r.component = rule->component;
    r.action = rule->action;
    r.severity = r.highest = rule->severity;
  } else {
    r.component = "unlisted";
  }
  return records_.emplace(code, std::move(r)).first->second;
}

void AlarmBook::touch(Record& r, TaiNs now) {
  r.changed = now;
  if (std::find(changed_.begin(), changed_.end(), r.code) == changed_.end()) changed_.push_back(r.code);
}

void AlarmBook::event(const Record& r, const char* kind, TaiNs t, const std::string& user,
                      const std::string& text) {
  events_.push_back({t, r.code, kind, r.severity, user, text});
}

void AlarmBook::raise(Record& r, Severity severity, const std::string& text, const std::string& source,
                      TaiNs now) {
  if (const auto* rule = find_rule(r.code)) severity = std::max(severity, rule->severity);
  const bool was_normal = r.phase == Phase::kNormal;
  r.active = true;
  r.severity = severity;
  r.highest = was_normal ? severity : std::max(r.highest, severity);
  r.text = text;
  r.source = source;
  r.raised = now;
  r.cleared = 0;
  ++r.raises;
  r.phase = Phase::kActive;  // a new raise needs a new acknowledgement
  r.acknowledged_by.clear();
  r.acknowledged = 0;
  r.action_result.clear();
  touch(r, now);
  event(r, "raised", now, "", text);
  if (r.action != Action::kNone) actions_.push_back({r.code, r.action, now});
}

void AlarmBook::clear(Record& r, const std::string& text, TaiNs now) {
  r.active = false;
  r.cleared = now;
  if (!text.empty()) r.text = text;
  touch(r, now);
  event(r, "cleared", now, "", text);
  if (r.phase == Phase::kAcked) {
    r.phase = Phase::kNormal;
    event(r, "normal", now, "", "cleared after its acknowledgement");
  } else {
    r.phase = Phase::kLatched;
  }
}

void AlarmBook::observe(const std::string& code, bool holds, Severity severity, const std::string& text,
                        TaiNs now, double debounce_s, double clear_s) {
  const auto* rule = find_rule(code);
  if (debounce_s < 0) debounce_s = rule ? rule->debounce_s : 0.0;
  if (clear_s < 0) clear_s = rule ? rule->clear_s : 0.0;
  auto& p = pending_[code];
  if (!p.set || p.holds != holds) {
    p.set = true;
    p.holds = holds;
    p.since = now;
  }
  const auto it = records_.find(code);
  const bool is_active = it != records_.end() && it->second.active;
  if (holds && !is_active && now - p.since >= nanoseconds(debounce_s)) {
    raise(record(code, now), severity, text, "meridian-monitor", now);
  } else if (holds && is_active && severity > it->second.severity) {
    auto& r = it->second;
    r.severity = severity;
    r.highest = std::max(r.highest, severity);
    r.text = text;
    touch(r, now);
    event(r, "severity", now, "", text);
  } else if (!holds && is_active && now - p.since >= nanoseconds(clear_s)) {
    clear(it->second, "", now);
  }
}

void AlarmBook::report(const std::string& code, bool active, Severity severity, const std::string& text,
                       const std::string& source, TaiNs now) {
  const auto it = records_.find(code);
  const bool is_active = it != records_.end() && it->second.active;
  if (active) {
    auto& r = record(code, now);
    if (!is_active) {
      raise(r, severity, text, source, now);
    } else if (text != r.text || severity > r.severity) {
      // Still active with new words (a plan's new stretch, a new cause): the record follows.
      r.severity = std::max(severity, r.severity);
      r.highest = std::max(r.highest, r.severity);
      r.text = text;
      touch(r, now);
      event(r, "severity", now, "", text);
    }
  } else if (is_active) {
    clear(it->second, text, now);
  }
}

std::optional<std::string> AlarmBook::acknowledge(const std::string& code, const std::string& user,
                                                  TaiNs now) {
  if (user.empty()) return "an acknowledgement needs a user (--user NAME)";
  const auto it = records_.find(code);
  if (it == records_.end()) return "no alarm '" + code + "' on record";
  auto& r = it->second;
  if (r.phase == Phase::kNormal) return "alarm '" + code + "' is not raised: nothing to acknowledge";
  if (r.phase == Phase::kAcked)
    return "alarm '" + code + "' was acknowledged already by " + r.acknowledged_by +
           "; it leaves when it clears";
  r.acknowledged_by = user;
  r.acknowledged = now;
  r.highest = r.severity;
  event(r, "acknowledged", now, user,
        r.active ? "acknowledged while active" : "acknowledged after it cleared");
  if (r.phase == Phase::kLatched) {
    r.phase = Phase::kNormal;
    event(r, "normal", now, user, "acknowledged and clear");
  } else {
    r.phase = Phase::kAcked;
  }
  touch(r, now);
  return std::nullopt;
}

std::optional<std::string> AlarmBook::mute(const std::string& code, const std::string& user,
                                           const std::string& why, double duration_s, TaiNs now) {
  if (user.empty()) return "a mute needs a user (--user NAME)";
  if (why.empty()) return "a mute needs a reason (--why TEXT)";
  if (!std::isfinite(duration_s) || duration_s <= 0 || duration_s > 7 * 86400.0)
    return "duration_s = " + meridian::dds::fields::num(duration_s) +
           " s: a mute lasts more than 0 s and at most 7 days (604800 s)";
  if (records_.find(code) == records_.end() && !find_rule(code))
    return "no alarm '" + code + "' on record or in the catalogue";
  auto& r = record(code, now);
  r.muted_until = now + nanoseconds(duration_s);
  r.muted_by = user;
  r.mute_why = why;
  touch(r, now);
  event(r, "muted", now, user,
        why + " (for " + std::to_string(static_cast<long long>(std::lround(duration_s))) + " s)");
  return std::nullopt;
}

std::optional<std::string> AlarmBook::unmute(const std::string& code, const std::string& user, TaiNs now) {
  if (user.empty()) return "an unmute needs a user (--user NAME)";
  const auto it = records_.find(code);
  if (it == records_.end() || it->second.muted_until == 0) return "alarm '" + code + "' is not muted";
  auto& r = it->second;
  r.muted_until = 0;
  r.muted_by.clear();
  r.mute_why.clear();
  touch(r, now);
  event(r, "unmuted", now, user, "");
  return std::nullopt;
}

void AlarmBook::tick(TaiNs now) {
  for (auto& [code, r] : records_) {
    if (r.muted_until != 0 && now >= r.muted_until) {
      event(r, "mute_expired", now, r.muted_by, r.mute_why);
      r.muted_until = 0;
      r.muted_by.clear();
      r.mute_why.clear();
      touch(r, now);
    }
  }
}

void AlarmBook::action_result(const std::string& code, const std::string& result, TaiNs now) {
  const auto it = records_.find(code);
  if (it == records_.end()) return;
  it->second.action_result = result;
  touch(it->second, now);
  event(it->second, "action", now, "", result);
}

void AlarmBook::restore(const Record& r) {
  records_[r.code] = r;
  // A restored active condition stays until the rule sees it gone for its clear time.
  if (r.active) pending_[r.code] = {true, true, r.raised};
}

bool AlarmBook::active(const std::string& code) const {
  const auto it = records_.find(code);
  return it != records_.end() && it->second.active;
}

const Record* AlarmBook::find(const std::string& code) const {
  const auto it = records_.find(code);
  return it == records_.end() ? nullptr : &it->second;
}

std::vector<std::string> AlarmBook::take_changed() { return std::exchange(changed_, {}); }
std::vector<Event> AlarmBook::take_events() { return std::exchange(events_, {}); }
std::vector<ActionRequest> AlarmBook::take_actions() { return std::exchange(actions_, {}); }

}  // namespace meridian::monitor
