// UTC <-> TAI through ERFA.
#include "time/tai.hpp"

#include <erfa.h>

#include <cmath>
#include <cstdio>
#include <ctime>
#include <stdexcept>

namespace meridian::time {

namespace {
void civil_from_unix(double unix_s, int& y, int& mo, int& d, double& frac) {
  const double day = std::floor(unix_s / 86400.0);
  frac = (unix_s - day * 86400.0) / 86400.0;
  const std::time_t whole = static_cast<std::time_t>(day * 86400.0);
  std::tm tm{};
  gmtime_r(&whole, &tm);
  y = tm.tm_year + 1900;
  mo = tm.tm_mon + 1;
  d = tm.tm_mday;
}
}  // namespace

double tai_minus_utc_s(double unix_utc_s) {
  int y = 0, mo = 0, d = 0;
  double frac = 0.0;
  civil_from_unix(unix_utc_s, y, mo, d, frac);
  double dat = 0.0;
  const int status = eraDat(y, mo, d, frac, &dat);
  if (status < 0) throw std::invalid_argument("ERFA eraDat refused the date " + std::to_string(y));
  return dat;  // status 1 ("dubious year") still returns the last known value
}

TaiNs tai_from_unix_utc(double unix_utc_s) { return nanoseconds(unix_utc_s + tai_minus_utc_s(unix_utc_s)); }

double unix_utc_from_tai(TaiNs tai) {
  const double t = seconds(tai);
  // TAI-UTC changes by whole seconds only at leap seconds; two passes settle it.
  double utc = t - tai_minus_utc_s(t - 37.0);
  utc = t - tai_minus_utc_s(utc);
  return utc;
}

std::string iso_utc(TaiNs tai) {
  const double utc = unix_utc_from_tai(tai);
  const double whole = std::floor(utc);
  int ms = static_cast<int>(std::lround((utc - whole) * 1000.0));
  std::time_t s = static_cast<std::time_t>(whole);
  if (ms == 1000) {
    ms = 0;
    ++s;
  }
  std::tm tm{};
  gmtime_r(&s, &tm);
  char buf[96];
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900, tm.tm_mon + 1,
                tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, ms);
  return buf;
}

TaiNs parse_iso_utc(const std::string& text) {
  int y = 0, mo = 0, d = 0, h = 0, mi = 0;
  double sec = 0.0;
  char z = 0;
  const int n = std::sscanf(text.c_str(), "%4d-%2d-%2dT%2d:%2d:%lf%c", &y, &mo, &d, &h, &mi, &sec, &z);
  if (n < 6 || (n == 7 && z != 'Z') || mo < 1 || mo > 12 || d < 1 || d > 31 || h < 0 || h > 23 || mi < 0 ||
      mi > 59 || !(sec >= 0 && sec < 61.0)) {
    throw std::invalid_argument("not an ISO 8601 UTC time (YYYY-MM-DDThh:mm:ss.fffZ): '" + text + "'");
  }
  // TAI nanoseconds in 64 bits reach 1678..2262: a station's times lie well inside.
  if (y < 1900 || y > 2200)
    throw std::invalid_argument("year " + std::to_string(y) + " is outside 1900..2200: '" + text + "'");
  std::tm tm{};
  tm.tm_year = y - 1900;
  tm.tm_mon = mo - 1;
  tm.tm_mday = d;
  tm.tm_hour = h;
  tm.tm_min = mi;
  tm.tm_sec = 0;
  // Whole and fractional seconds apart: a double of Unix seconds carries only ~0.2 us.
  const double whole = std::floor(sec);
  const auto unix_whole = static_cast<std::int64_t>(timegm(&tm)) + static_cast<std::int64_t>(whole);
  const auto dat = static_cast<std::int64_t>(std::lround(tai_minus_utc_s(static_cast<double>(unix_whole))));
  return (unix_whole + dat) * kNsPerSecond + static_cast<TaiNs>(std::llround((sec - whole) * 1e9));
}

}  // namespace meridian::time
