// UTC <-> TAI through ERFA's leap-second table.
#include "time/tai.hpp"

#include <gtest/gtest.h>

namespace mt = meridian::time;

TEST(Tai, LeapSecondTable) {
  // IERS: TAI-UTC = 36 s from 2015-07-01, 37 s from 2017-01-01 (no leap second since).
  EXPECT_DOUBLE_EQ(mt::tai_minus_utc_s(1483228800.0 - 1.0), 36.0);  // 2016-12-31T23:59:59Z
  EXPECT_DOUBLE_EQ(mt::tai_minus_utc_s(1483228800.0), 37.0);        // 2017-01-01T00:00:00Z
  EXPECT_DOUBLE_EQ(mt::tai_minus_utc_s(1735689600.0), 37.0);        // 2025-01-01
}

TEST(Tai, IsoRoundTrip) {
  const auto t = mt::parse_iso_utc("2026-12-13T19:00:00.250Z");
  EXPECT_EQ(mt::iso_utc(t), "2026-12-13T19:00:00.250Z");
  // 2026-12-13T19:00:00Z is Unix 1797188400; TAI is 37 s ahead.
  EXPECT_EQ(t, (1797188400LL + 37) * mt::kNsPerSecond + 250'000'000LL);
}

TEST(Tai, BadTimeNamesTheText) {
  try {
    mt::parse_iso_utc("2026-13-01T00:00:00Z");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("2026-13-01T00:00:00Z"), std::string::npos);
  }
}

TEST(Tai, YearsBeyondTheNanosecondRangeAreRefused) {
  // 64-bit TAI nanoseconds reach 1678..2262; a time from a file outside 1900..2200 is refused, not wrapped.
  for (const char* t : {"9999-01-01T00:00:00Z", "1043-01-01T00:00:00Z", "-999-01-01T00:00:00Z",
                        "2026-01-01T-1:00:00Z", "2026-01-01T00:-5:00Z", "2026-01-01T00:00:nanZ"}) {
    EXPECT_THROW(mt::parse_iso_utc(t), std::invalid_argument) << t;
  }
  EXPECT_EQ(mt::iso_utc(mt::parse_iso_utc("1972-06-01T00:00:00Z")), "1972-06-01T00:00:00.000Z");
  EXPECT_EQ(mt::iso_utc(mt::parse_iso_utc("2200-12-31T23:59:59Z")), "2200-12-31T23:59:59.000Z");
}
