// A command written again (its ack was late) reaches the executor once per writer and seq.
#include <gtest/gtest.h>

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
