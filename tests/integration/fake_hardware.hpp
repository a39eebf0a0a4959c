// A hardware peer written by the test: it listens where the gateway connects, says (or does not say)
// Hello, sends real-time frames whose axes a callback fills, and records the drives that come back. It
// lets a test be the hostile or failing antenna that meridian-sim never is.
#pragma once
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <google/protobuf/io/zero_copy_stream_impl_lite.h>
#include <google/protobuf/util/delimited_message_util.h>

#include "hardware.pb.h"
#include "hwlink/link.hpp"
#include "time/clock.hpp"

namespace meridian::testing {

class FakeHardware {
 public:
  struct Drive {
    std::uint64_t tick = 0;
    double valve_ma[2] = {0, 0};
    bool brake_release[2] = {false, false};
  };
  /// What the peer does on each connection.
  struct Behaviour {
    bool send_hello = true;
    meridian::hw::Hello hello;  // sent first when send_hello
    std::string garbage;        // bytes sent instead of anything else when not empty
    bool frames = true;         // frames at `period_s` after the Hello
    double period_s = 0.05;
    int axes = 2;                 // axes in each frame
    bool flood = false;           // frames back to back, each stamped now, never paced
    int step_back_at = 0;         // from this frame on, stamps 200 ms earlier (a clock stepped back)
    bool claim_lockstep = false;  // frames say lockstep (a real-time gateway must refuse them)
    // After this many good frames: the raw bytes of `cut_bytes`, or the first half of the next frame
    // when empty; then the peer hangs up (0: never).
    int cut_after = 0;
    std::string cut_bytes;
  };
  using FillAxes = std::function<void(std::uint64_t tick, meridian::hw::Frame& frame, const Drive& last)>;

  FakeHardware(std::uint16_t port, Behaviour b, FillAxes fill)
      : behaviour_(std::move(b)),
        fill_(std::move(fill)),
        listen_fd_(meridian::hwlink::listen_tcp("127.0.0.1", port)) {
    thread_ = std::thread([this] { serve(); });
  }
  ~FakeHardware() {
    stop_ = true;
    thread_.join();
    ::close(listen_fd_);
  }
  int connections() const { return connections_.load(); }
  /// What the peer does from its next connection on; the one it serves now is hung up.
  void set_behaviour(Behaviour b) {
    std::lock_guard lock(mutex_);
    behaviour_ = std::move(b);
    ++generation_;
  }
  std::vector<Drive> drives() const {
    std::lock_guard lock(mutex_);
    return drives_;
  }
  static meridian::hw::Hello hello(const std::string& antenna, double period_s = 0.05,
                                   std::uint32_t version = meridian::hwlink::kProtocolVersion) {
    meridian::hw::Hello h;
    h.set_hardware("fake-hardware");
    h.set_antenna(antenna);
    h.set_period_s(period_s);
    h.set_protocol_version(version);
    return h;
  }

 private:
  void serve() {
    while (!stop_) {
      const int fd = meridian::hwlink::accept_tcp(listen_fd_, 50);
      if (fd < 0) continue;
      ++connections_;
      meridian::hwlink::Connection conn(fd);
      Behaviour b;
      std::uint64_t generation = 0;
      {
        std::lock_guard lock(mutex_);
        b = behaviour_;
        generation = generation_;
      }
      if (!b.garbage.empty()) {
        [[maybe_unused]] const auto n = ::write(fd, b.garbage.data(), b.garbage.size());
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
        continue;  // the gateway hangs up (or this side does)
      }
      if (b.send_hello) {
        meridian::hw::FromHardware m;
        *m.mutable_hello() = b.hello;
        if (!conn.send(m)) continue;
      }
      run_frames(conn, fd, b, generation);
    }
  }

  void run_frames(meridian::hwlink::Connection& conn, int fd, const Behaviour& b, std::uint64_t generation) {
    const auto period = std::chrono::duration<double>(b.period_s);
    auto next = std::chrono::steady_clock::now();
    Drive last;
    for (std::uint64_t k = 0; !stop_ && generation_ == generation; ++k) {
      if (b.frames) {
        meridian::hw::FromHardware m;
        auto* f = m.mutable_frame();
        f->set_tick(k);
        f->set_tai_ns(meridian::time::RealClock().now() -
                      (b.step_back_at > 0 && static_cast<int>(k) >= b.step_back_at ? 200'000'000LL : 0));
        f->set_period_s(b.period_s);
        f->set_lockstep(b.claim_lockstep);
        for (int i = 0; i < std::max(b.axes, 2); ++i) f->add_axis();
        f->mutable_health()->set_interlocks_ok(true);
        f->mutable_health()->set_breakers_ok(true);
        fill_(k, *f, last);
        while (f->axis_size() > b.axes) f->mutable_axis()->RemoveLast();
        if (b.cut_after > 0 && static_cast<int>(k) == b.cut_after) {
          std::string bytes = b.cut_bytes;
          if (bytes.empty()) {
            google::protobuf::io::StringOutputStream out(&bytes);
            google::protobuf::util::SerializeDelimitedToZeroCopyStream(m, &out);
            bytes.resize(bytes.size() / 2);
          }
          [[maybe_unused]] const auto n = ::write(fd, bytes.data(), bytes.size());
          std::this_thread::sleep_for(std::chrono::milliseconds(200));
          return;  // hang up
        }
        if (!conn.send(m)) return;
        if (b.flood) continue;
      }
      next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
      // Drives until the next frame is due.
      for (;;) {
        const auto left =
            std::chrono::duration_cast<std::chrono::milliseconds>(next - std::chrono::steady_clock::now());
        if (left.count() <= 0) break;
        meridian::hw::ToHardware in;
        const auto r = conn.receive(in, static_cast<int>(left.count()));
        if (r == meridian::hwlink::ReadResult::kClosed || r == meridian::hwlink::ReadResult::kError) return;
        if (r == meridian::hwlink::ReadResult::kMessage && in.has_drive() && in.drive().axis_size() == 2) {
          Drive d;
          d.tick = in.drive().answers_tick();
          for (int i = 0; i < 2; ++i) {
            d.valve_ma[i] = in.drive().axis(i).enable() ? in.drive().axis(i).valve_ma() : 0.0;
            d.brake_release[i] = in.drive().axis(i).enable() && in.drive().axis(i).brake_release();
          }
          last = d;
          std::lock_guard lock(mutex_);
          drives_.push_back(d);
        }
      }
    }
  }

  Behaviour behaviour_;
  std::atomic<std::uint64_t> generation_{0};
  FillAxes fill_;
  int listen_fd_;
  std::atomic<bool> stop_{false};
  std::atomic<int> connections_{0};
  mutable std::mutex mutex_;
  std::vector<Drive> drives_;
  std::thread thread_;
};

}  // namespace meridian::testing
