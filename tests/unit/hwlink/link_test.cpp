// Delimited protobuf over a stream socket, and what happens to garbage and closed peers.
#include "hwlink/link.hpp"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include "hardware.pb.h"

namespace mh = meridian::hwlink;

TEST(HwLink, FramesCrossInBothDirections) {
  int sv[2];
  ASSERT_EQ(socketpair(AF_UNIX, SOCK_STREAM, 0, sv), 0);
  mh::Connection a(sv[0]), b(sv[1]);
  for (std::uint64_t k = 0; k < 100; ++k) {
    meridian::hw::FromHardware m;
    m.mutable_frame()->set_tick(k);
    m.mutable_frame()->add_axis()->set_encoder_rad(0.001 * k);
    ASSERT_TRUE(a.send(m));
  }
  for (std::uint64_t k = 0; k < 100; ++k) {
    meridian::hw::FromHardware m;
    ASSERT_EQ(b.receive(m, 1000), mh::ReadResult::kMessage);
    EXPECT_EQ(m.frame().tick(), k);
    EXPECT_DOUBLE_EQ(m.frame().axis(0).encoder_rad(), 0.001 * k);
  }
  meridian::hw::FromHardware m;
  EXPECT_EQ(b.receive(m, 10), mh::ReadResult::kTimeout);
}

TEST(HwLink, GarbageIsAnErrorNotACrash) {
  int sv[2];
  ASSERT_EQ(socketpair(AF_UNIX, SOCK_STREAM, 0, sv), 0);
  mh::Connection b(sv[1]);
  const unsigned char junk[] = {0x05, 0xff, 0xff, 0xff, 0xff, 0xff};  // length 5, then not a message
  ASSERT_EQ(write(sv[0], junk, sizeof junk), static_cast<ssize_t>(sizeof junk));
  meridian::hw::FromHardware m;
  EXPECT_EQ(b.receive(m, 200), mh::ReadResult::kError);
  EXPECT_FALSE(b.error().empty());
  const unsigned char huge[] = {0xff, 0xff, 0xff, 0xff, 0x0f};  // a 4 GiB length prefix
  ASSERT_EQ(write(sv[0], huge, sizeof huge), static_cast<ssize_t>(sizeof huge));
  EXPECT_EQ(b.receive(m, 200), mh::ReadResult::kError);
  close(sv[0]);
}

TEST(HwLink, ClosedPeerIsReported) {
  int sv[2];
  ASSERT_EQ(socketpair(AF_UNIX, SOCK_STREAM, 0, sv), 0);
  mh::Connection b(sv[1]);
  close(sv[0]);
  meridian::hw::FromHardware m;
  EXPECT_EQ(b.receive(m, 200), mh::ReadResult::kClosed);
}

TEST(HwLink, APeerThatLeftIsSeenWithoutReadingEvenWithBytesUnread) {
  // Over loopback TCP, as the sim and the gateway are linked.
  const int listener = mh::listen_tcp("127.0.0.1", 0);
  sockaddr_in at{};
  socklen_t len = sizeof at;
  ASSERT_EQ(getsockname(listener, reinterpret_cast<sockaddr*>(&at), &len), 0);
  std::string err;
  const int client = mh::connect_tcp("127.0.0.1", ntohs(at.sin_port), 1000, err);
  ASSERT_GE(client, 0) << err;
  mh::Connection served(mh::accept_tcp(listener, 1000));
  ASSERT_TRUE(served.open());
  EXPECT_FALSE(served.peer_gone());
  meridian::hw::ToHardware d;
  d.mutable_drive()->set_answers_tick(7);
  {
    mh::Connection c(client);
    ASSERT_TRUE(c.send(d));
    EXPECT_FALSE(served.peer_gone());  // bytes waiting are not a peer gone
  }                                    // closed, with its drive unread
  bool gone = false;                   // the FIN crosses loopback at once; looked for a while all the same
  for (int i = 0; i < 200 && !gone; ++i) {
    gone = served.peer_gone();
    if (!gone) usleep(10000);
  }
  EXPECT_TRUE(gone);
  EXPECT_TRUE(mh::Connection().peer_gone());
  close(listener);
}

TEST(HwLink, ConnectToNothingFailsWithTheAddress) {
  std::string err;
  EXPECT_EQ(mh::connect_tcp("127.0.0.1", 1, 200, err), -1);
  EXPECT_NE(err.find("127.0.0.1:1"), std::string::npos);
}
