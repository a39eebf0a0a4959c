// TAI nanosecond stamps (the wire's time base) and UTC conversion through ERFA's leap-second table.
#pragma once
#include <cstdint>
#include <string>

namespace meridian::time {

/// TAI in integer nanoseconds since 1970-01-01T00:00:00 TAI.
using TaiNs = std::int64_t;

constexpr TaiNs kNsPerSecond = 1'000'000'000;
/// The latest station time a message may carry (about 2200-01-01, TAI ns): times from the wire are checked
/// against [0, kLatestTai], so that their differences never overflow.
constexpr TaiNs kLatestTai = 7'258'118'400LL * kNsPerSecond;

/// TAI-UTC in seconds at a UTC instant given as Unix seconds (ERFA eraDat). Throws on dates ERFA
/// refuses. Not for the periodic path.
double tai_minus_utc_s(double unix_utc_s);

/// UTC (Unix seconds, leap seconds not counted, as the system clock gives) to TAI ns.
TaiNs tai_from_unix_utc(double unix_utc_s);

/// TAI ns to UTC Unix seconds.
double unix_utc_from_tai(TaiNs tai);

/// ISO 8601 UTC with milliseconds and Z, e.g. 2026-12-13T19:00:00.000Z.
std::string iso_utc(TaiNs tai);

/// Parses ISO 8601 UTC ("YYYY-MM-DDThh:mm:ss[.fff]Z") into TAI ns. Throws std::invalid_argument naming the
/// text.
TaiNs parse_iso_utc(const std::string& text);

inline double seconds(TaiNs ns) { return static_cast<double>(ns) * 1e-9; }
inline TaiNs nanoseconds(double s) { return static_cast<TaiNs>(s * 1e9 + (s >= 0 ? 0.5 : -0.5)); }

}  // namespace meridian::time
