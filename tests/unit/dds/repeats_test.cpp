// A command written again (its ack was late) reaches the executor once per writer and seq; a peer's string
// quoted in a refusal is cut to a bounded length.
#include <gtest/gtest.h>

#include "dds/fields.hpp"
#include "dds/participant.hpp"

namespace {

using meridian::dds::CommandRepeats;
namespace fdds = eprosima::fastdds::dds;

fdds::InstanceHandle_t handle(std::uint8_t n) {
  fdds::InstanceHandle_t h;
  h.value[0] = n;
  h.value[15] = 1;
  return h;
}

TEST(CommandRepeats, EachWriterAndSeqPassesOnce) {
  CommandRepeats r;
  EXPECT_TRUE(r.first(handle(1), 100));
  EXPECT_FALSE(r.first(handle(1), 100));
  EXPECT_FALSE(r.first(handle(1), 100));
  // The same seq from another writer (another meridianctl) is another command.
  EXPECT_TRUE(r.first(handle(2), 100));
  EXPECT_TRUE(r.first(handle(1), 101));
  EXPECT_EQ(r.dropped(), 2u);
}

TEST(CommandRepeats, RemembersTheNewestSixtyFour) {
  CommandRepeats r;
  for (std::uint64_t s = 0; s < 64; ++s) ASSERT_TRUE(r.first(handle(1), s));
  EXPECT_FALSE(r.first(handle(1), 0));
  EXPECT_FALSE(r.first(handle(1), 63));
  EXPECT_TRUE(r.first(handle(1), 64));  // evicts seq 0
  EXPECT_TRUE(r.first(handle(1), 0));   // forgotten, so new again (evicts 1)
  EXPECT_FALSE(r.first(handle(1), 64));
  EXPECT_TRUE(r.first(handle(1), 1));
}

}  // namespace

TEST(Fields, AQuotedPeerStringIsWholeWhenShortAndCutWithItsLengthWhenLong) {
  namespace f = meridian::dds::fields;
  EXPECT_EQ(f::quoted(""), "''");
  EXPECT_EQ(f::quoted("abc"), "'abc'");
  EXPECT_EQ(f::quoted("abcd", 4), "'abcd'");
  EXPECT_EQ(f::quoted("abcdef", 4), "'abcd...' (6 characters)");
  const std::string hostile(100000, 'x');
  const std::string q = f::quoted(hostile);
  EXPECT_EQ(q, "'" + std::string(48, 'x') + "...' (100000 characters)");
}
