// meridian-delay-link IFACE_A IFACE_B DELAY_MS JITTER_MS: a link with latency for the multi-host tests,
// where the kernel has no netem qdisc. It joins two interfaces the way a bridge would, in user space:
// every Ethernet frame that arrives on one leaves on the other DELAY_MS ± JITTER_MS later (uniform; a
// later frame may overtake an earlier one, as with netem's jitter), each direction on its own. Runs until
// SIGTERM or SIGINT, then prints how many frames went each way and the delays they were given. A veth
// hands a frame over before its UDP or TCP checksum is filled in (checksum offload); the relay fills it
// in, as a network card would have, or the receiver would drop the frame.
#include <arpa/inet.h>
#include <linux/if_packet.h>
#include <net/ethernet.h>
#include <net/if.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <queue>
#include <random>
#include <string>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;

volatile sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

[[noreturn]] void die(const std::string& what) {
  std::fprintf(stderr, "meridian-delay-link: %s: %s\n", what.c_str(), std::strerror(errno));
  std::exit(1);
}

/// A raw socket on `name` that sees every frame arriving there (promiscuous), not the ones it sends.
int open_port(const char* name) {
  const unsigned index = if_nametoindex(name);
  if (index == 0) die(std::string("no interface ") + name);
  const int fd = socket(AF_PACKET, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, htons(ETH_P_ALL));
  if (fd < 0) die("socket(AF_PACKET)");
  sockaddr_ll at{};
  at.sll_family = AF_PACKET;
  at.sll_protocol = htons(ETH_P_ALL);
  at.sll_ifindex = static_cast<int>(index);
  if (bind(fd, reinterpret_cast<sockaddr*>(&at), sizeof at) != 0) die(std::string("bind ") + name);
  packet_mreq promisc{};
  promisc.mr_ifindex = static_cast<int>(index);
  promisc.mr_type = PACKET_MR_PROMISC;
  if (setsockopt(fd, SOL_PACKET, PACKET_ADD_MEMBERSHIP, &promisc, sizeof promisc) != 0)
    die(std::string("promiscuous ") + name);
  const int one = 1;
  if (setsockopt(fd, SOL_PACKET, PACKET_IGNORE_OUTGOING, &one, sizeof one) != 0)
    die("PACKET_IGNORE_OUTGOING");
  if (setsockopt(fd, SOL_PACKET, PACKET_AUXDATA, &one, sizeof one) != 0) die("PACKET_AUXDATA");
  return fd;
}

/// Fills in the checksum of an IPv4 UDP or TCP frame whose checksum the kernel left to the card (the
/// pseudo-header and the segment, RFC 768 and 793). Other frames, and fragments, stay as they are.
void complete_checksum(unsigned char* f, std::size_t n) {
  if (n < 14 + 20 || (f[12] << 8 | f[13]) != 0x0800) return;
  unsigned char* ip = f + 14;
  const std::size_t ihl = static_cast<std::size_t>(ip[0] & 0x0f) * 4;
  const std::size_t total = static_cast<std::size_t>(ip[2] << 8 | ip[3]);
  const bool fragment = ((ip[6] & 0x3f) << 8 | ip[7]) != 0;  // more fragments, or an offset
  if (ihl < 20 || total < ihl || 14 + total > n || fragment) return;
  const unsigned proto = ip[9];
  unsigned char* l4 = ip + ihl;
  const std::size_t len = total - ihl;
  std::size_t at = 0;
  if (proto == 17 && len >= 8) {
    at = 6;
  } else if (proto == 6 && len >= 20) {
    at = 16;
  } else {
    return;
  }
  l4[at] = l4[at + 1] = 0;
  std::uint32_t sum = proto + static_cast<std::uint32_t>(len);
  auto add = [&sum](const unsigned char* p, std::size_t k) {
    for (std::size_t i = 0; i + 1 < k; i += 2) sum += static_cast<std::uint32_t>(p[i] << 8 | p[i + 1]);
    if (k & 1) sum += static_cast<std::uint32_t>(p[k - 1] << 8);
  };
  add(ip + 12, 8);  // source and destination addresses
  add(l4, len);
  while (sum >> 16) sum = (sum & 0xffff) + (sum >> 16);
  std::uint16_t c = static_cast<std::uint16_t>(~sum & 0xffff);
  if (proto == 17 && c == 0) c = 0xffff;  // UDP: 0 would mean "no checksum"
  l4[at] = static_cast<unsigned char>(c >> 8);
  l4[at + 1] = static_cast<unsigned char>(c & 0xff);
}

struct Frame {
  Clock::time_point release;
  int to;  // the port it leaves by (0 or 1)
  std::vector<unsigned char> bytes;
  bool operator>(const Frame& o) const { return release > o.release; }
};

struct Direction {
  unsigned long long frames = 0, dropped = 0;
  double delay_sum_ms = 0, delay_min_ms = 1e9, delay_max_ms = 0;
};

}  // namespace

int main(int argc, char** argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: meridian-delay-link IFACE_A IFACE_B DELAY_MS JITTER_MS\n");
    return 2;
  }
  char* end = nullptr;
  const double delay_ms = std::strtod(argv[3], &end);
  const bool delay_ok = end != argv[3] && *end == '\0';
  const double jitter_ms = std::strtod(argv[4], &end);
  if (!delay_ok || end == argv[4] || *end != '\0' || !(delay_ms >= 0 && delay_ms <= 10000) ||
      !(jitter_ms >= 0 && jitter_ms <= delay_ms)) {
    std::fprintf(stderr,
                 "meridian-delay-link: DELAY_MS is 0 to 10000 and JITTER_MS 0 to DELAY_MS, not '%s' '%s'\n",
                 argv[3], argv[4]);
    return 2;
  }
  signal(SIGTERM, on_signal);
  signal(SIGINT, on_signal);
  const int port[2] = {open_port(argv[1]), open_port(argv[2])};
  std::mt19937_64 rng(static_cast<unsigned long long>(Clock::now().time_since_epoch().count()));
  std::uniform_real_distribution<double> jitter(-jitter_ms, jitter_ms);
  std::priority_queue<Frame, std::vector<Frame>, std::greater<>> held;
  Direction way[2];  // way[0]: A to B
  std::vector<unsigned char> buf(65536);
  std::fprintf(stderr, "meridian-delay-link: %s <-> %s, %.3f ms +- %.3f ms\n", argv[1], argv[2], delay_ms,
               jitter_ms);
  while (!g_stop) {
    timespec wait{0, 100'000'000};
    if (!held.empty()) {
      const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(held.top().release - Clock::now());
      const long long n = std::max<long long>(0, ns.count());
      wait = {static_cast<time_t>(n / 1'000'000'000), static_cast<long>(n % 1'000'000'000)};
    }
    pollfd fds[2] = {{port[0], POLLIN, 0}, {port[1], POLLIN, 0}};
    if (ppoll(fds, 2, &wait, nullptr) < 0 && errno != EINTR) die("ppoll");
    for (int from = 0; from < 2; ++from) {
      if (!(fds[from].revents & POLLIN)) continue;
      for (;;) {
        iovec io{buf.data(), buf.size()};
        alignas(cmsghdr) unsigned char control[CMSG_SPACE(sizeof(tpacket_auxdata))];
        msghdr m{};
        m.msg_iov = &io;
        m.msg_iovlen = 1;
        m.msg_control = control;
        m.msg_controllen = sizeof control;
        const ssize_t n = recvmsg(port[from], &m, MSG_DONTWAIT | MSG_TRUNC);
        if (n < 0) break;
        if (static_cast<std::size_t>(n) > buf.size()) {  // larger than any frame of a 1500-byte link
          ++way[from].dropped;
          continue;
        }
        for (cmsghdr* c = CMSG_FIRSTHDR(&m); c; c = CMSG_NXTHDR(&m, c)) {
          tpacket_auxdata aux{};
          if (c->cmsg_level != SOL_PACKET || c->cmsg_type != PACKET_AUXDATA) continue;
          std::memcpy(&aux, CMSG_DATA(c), sizeof aux);
          if (aux.tp_status & TP_STATUS_CSUMNOTREADY)
            complete_checksum(buf.data(), static_cast<std::size_t>(n));
        }
        const double d = std::max(0.0, delay_ms + jitter(rng));
        held.push({Clock::now() + std::chrono::nanoseconds(static_cast<long long>(d * 1e6)), 1 - from,
                   std::vector<unsigned char>(buf.begin(), buf.begin() + n)});
        auto& w = way[from];
        ++w.frames;
        w.delay_sum_ms += d;
        w.delay_min_ms = std::min(w.delay_min_ms, d);
        w.delay_max_ms = std::max(w.delay_max_ms, d);
      }
    }
    const auto now = Clock::now();
    while (!held.empty() && held.top().release <= now) {
      const Frame& f = held.top();
      if (send(port[f.to], f.bytes.data(), f.bytes.size(), MSG_DONTWAIT) < 0) ++way[1 - f.to].dropped;
      held.pop();
    }
  }
  for (int i = 0; i < 2; ++i) {
    const auto& w = way[i];
    std::printf("%s -> %s: %llu frames, delay %.3f ms mean (%.3f to %.3f), %llu dropped\n", argv[1 + i],
                argv[2 - i], w.frames, w.frames ? w.delay_sum_ms / static_cast<double>(w.frames) : 0.0,
                w.frames ? w.delay_min_ms : 0.0, w.delay_max_ms, w.dropped);
  }
  return 0;
}
