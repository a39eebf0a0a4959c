// RFC 4180: what needs quoting is quoted, and what is written reads back the same.
#include "csv/csv.hpp"

#include <gtest/gtest.h>

#include <sstream>

namespace mc = meridian::csv;

TEST(Csv, PlainFieldsAreNotQuoted) {
  EXPECT_EQ(mc::field("ISS"), "ISS");
  EXPECT_EQ(mc::field(""), "");
}

TEST(Csv, CommasQuotesAndLineBreaksAreQuoted) {
  EXPECT_EQ(mc::field("NOAA 19, spare"), "\"NOAA 19, spare\"");
  EXPECT_EQ(mc::field("say \"hi\""), "\"say \"\"hi\"\"\"");
  EXPECT_EQ(mc::field("two\nlines"), "\"two\nlines\"");
  EXPECT_EQ(mc::field("cr\r"), "\"cr\r\"");
}

TEST(Csv, RowsEndInCrLfAndReadBackWhole) {
  std::ostringstream out;
  mc::Writer w(out);
  w.row({"tick", "target", "value"});
  w << std::uint64_t{7} << "A, \"quoted\"\nname" << 0.1;
  w.end();
  w << std::uint64_t{8} << "" << true;
  w.end();
  EXPECT_EQ(out.str().substr(0, 19), "tick,target,value\r\n");
  std::istringstream in(out.str());
  const auto t = mc::read_table(in);
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.str(0, "target"), "A, \"quoted\"\nname");
  EXPECT_EQ(t.num(0, "value"), 0.1);
  EXPECT_EQ(t.str(1, "target"), "");
  EXPECT_EQ(t.str(1, "value"), "1");
}

TEST(Csv, ReaderAcceptsLfAndAFinalLineWithoutEnd) {
  std::istringstream in("a,b\n1,2\n3,\"x,y\"");
  const auto t = mc::read_table(in);
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.str(1, "b"), "x,y");
}

TEST(Csv, DoublesKeepTwelveSignificantDigits) {
  std::ostringstream out;
  mc::Writer w(out);
  w << 0.123456789012345 << -1e-300;
  w.end();
  EXPECT_EQ(out.str(), "0.123456789012,-1e-300\r\n");
}
