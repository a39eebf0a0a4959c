// Checks of a command's fields where it enters a service, each refusal naming the field: a command topic
// is written by any participant of the domain, so every value is a stranger's until checked. Pure.
#pragma once
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <string>

namespace meridian::dds::fields {

/// Names, users, alarm codes, channels, sources, targets: at most this many characters.
inline constexpr std::size_t kMaxName = 256;
/// Texts carried whole (element sets, ENV files): at most this many bytes.
inline constexpr std::size_t kMaxText = 4u << 20;
/// A reason at most this long: what a refusal quotes of a peer's strings is cut to fit.
inline constexpr std::size_t kMaxReason = 512;

/// A number as %g writes it ("nan", "inf", "1e+300").
inline std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

/// A peer's string for a reason: quoted, and cut with its length when long.
inline std::string quoted(const std::string& s, std::size_t keep = 48) {
  // Appended, not "'" + s: GCC 12 at -O3 warns a false -Wrestrict on operator+(const char*, string&&).
  std::string q(1, '\'');
  if (s.size() <= keep) return q.append(s).append(1, '\'');
  return q.append(s, 0, keep).append("...' (").append(std::to_string(s.size())).append(" characters)");
}

/// "" or "FIELD: N characters, at most MAX".
inline std::string too_long(const char* field, const std::string& v, std::size_t max = kMaxName) {
  return v.size() <= max ? std::string()
                         : std::string(field) + ": " + std::to_string(v.size()) + " characters, at most " +
                               std::to_string(max);
}

/// "" or "FIELD is not finite (nan)".
inline std::string not_finite(const char* field, double v) {
  return std::isfinite(v) ? std::string() : std::string(field) + " is not finite (" + num(v) + ")";
}

/// "" or "FIELD = V UNIT is outside [LO, HI] UNIT" (a non-finite V is outside every range).
inline std::string outside(const char* field, double v, double lo, double hi, const char* unit) {
  if (!std::isfinite(v)) return not_finite(field, v);
  if (v >= lo && v <= hi) return "";
  return std::string(field) + " = " + num(v) + " " + unit + " is outside [" + num(lo) + ", " + num(hi) +
         "] " + unit;
}

/// "" or "FIELD N is not a WHAT" when N is not in [0, count).
inline std::string unknown_enum(const char* field, int v, int count, const char* what) {
  return v >= 0 && v < count ? std::string()
                             : std::string(field) + " " + std::to_string(v) + " is not " + what;
}

/// The first refusal of several, "" when every check passed.
template <class... S>
std::string first_of(const S&... why) {
  std::string out;
  ((out.empty() && !why.empty() ? (out = why, 0) : 0), ...);
  return out;
}

/// A reason cut to kMaxReason characters (what every ack writes).
inline std::string bounded(std::string reason) {
  if (reason.size() > kMaxReason) reason = reason.substr(0, kMaxReason - 3) + "...";
  return reason;
}

}  // namespace meridian::dds::fields
