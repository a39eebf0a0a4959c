// meridianctl's command path: write a command once its executor matched, repeat it until answered, wait
// for the ack.
#pragma once
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <iostream>
#include <string>
#include <thread>

#include "dds/participant.hpp"
#include "idl_json.hpp"
#include "node/stop.hpp"
#include "tool_json.hpp"

namespace meridian::tools {

using namespace std::chrono_literals;

/// A window of `seconds` for listening to a topic that, once its first writer matches, stays open at least
/// kSettle past that match: kept samples (the state class's, for late joiners) come just after discovery,
/// which a busy machine can bring near the window's end, and a late match must not read as silence.
/// seconds <= 0: open until stopped.
class ListenWindow {
 public:
  static constexpr auto kSettle = std::chrono::milliseconds(500);
  explicit ListenWindow(double seconds)
      : forever_(seconds <= 0),
        end_(std::chrono::steady_clock::now() +
             std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                 std::chrono::duration<double>(seconds))) {}
  /// Whether to listen on, given the reader's writers now.
  template <class Reader>
  bool open(const Reader& reader) {
    const auto now = std::chrono::steady_clock::now();
    if (!matched_ && reader.matched() > 0) {
      matched_ = true;
      end_ = std::max(end_, now + kSettle);
    }
    return !meridian::node::stop_requested() && (forever_ || now < end_);
  }

 private:
  bool forever_;
  bool matched_ = false;
  std::chrono::steady_clock::time_point end_;
};

/// Writes a command once its executor matches, then waits for its ack: 0 done, 4 rejected, 3 nobody there
/// or no ack within `wait_s`. `accepted_is_enough`: a command that is done later (a scheduled one).
template <class CommandTag, class AckTag>
int send_and_wait(meridian::dds::Participant& p, typename CommandTag::Type& r, const std::string& what,
                  double wait_s = 10.0) {
  auto writer = p.writer<CommandTag>();
  auto acks = p.reader<AckTag>();
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(wait_s);
  while ((writer.matched() == 0 || acks.matched() == 0) && std::chrono::steady_clock::now() < end &&
         !meridian::node::stop_requested())
    std::this_thread::sleep_for(20ms);
  if (writer.matched() == 0) {
    std::cerr << "meridianctl " << what << ": nobody listens on " << CommandTag::name << " (domain "
              << p.domain() << ")\n";
    return 3;
  }
  // Let discovery settle: the count of command readers unchanged for 300 ms and an ack writer matched for
  // each of them (every executor answers; a reader that only records lets this wait 1.5 s at most). The
  // command class is never replayed, so a reader that matches after the write sees only the repeats below.
  for (auto [n, since] = std::pair{writer.matched(), std::chrono::steady_clock::now()};
       std::chrono::steady_clock::now() < end && !meridian::node::stop_requested();) {
    std::this_thread::sleep_for(20ms);
    const auto stable = std::chrono::steady_clock::now() - since;
    if (writer.matched() != n) {
      n = writer.matched();
      since = std::chrono::steady_clock::now();
    } else if (acks.matched() > 0 && stable >= 300ms && (acks.matched() >= n || stable >= 1500ms)) {
      break;
    }
  }
  if (!writer.write(r)) {
    std::cerr << "meridianctl " << what << ": DDS refused the command\n";
    return 3;
  }
  // Until the first answer the command is written again every second: the executor may have matched
  // after the write (discovery on a busy machine is not bounded by the settling above), and it answers
  // each (writer, seq) once.
  bool answered = false;
  auto resend_at = std::chrono::steady_clock::now() + 1s;
  while (std::chrono::steady_clock::now() < end && !meridian::node::stop_requested()) {
    meridian::msg::CommandAck ack;
    if (!answered && std::chrono::steady_clock::now() >= resend_at) {
      writer.write(r);
      resend_at += 1s;
    }
    if (!acks.wait(100ms)) continue;
    while (acks.take(ack)) {
      if (ack.command_seq() != r.seq() || ack.antenna() != r.antenna()) continue;  // another's answer
      answered = true;
      std::cout << short_name(meridian::msg::to_string(ack.status())) << ": " << ack.reason() << "\n";
      if (ack.status() == meridian::msg::ACK_REJECTED || ack.status() == meridian::msg::ACK_SUPERSEDED)
        return 4;
      if (ack.status() == meridian::msg::ACK_DONE) return 0;
    }
  }
  std::cerr << "meridianctl " << what << ": no ack within " << wait_s << " s\n";
  return 3;
}

inline std::uint64_t command_seq() {
  return static_cast<std::uint64_t>(std::chrono::system_clock::now().time_since_epoch().count());
}

}  // namespace meridian::tools
