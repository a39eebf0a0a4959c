// Gateway node: hardware frames to DDS on the loop thread; drives and burst requests to the hardware on
// the forwarder thread. Everything the two threads share is under one mutex.
#include "gateway_node.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <mutex>
#include <thread>

#include "gateway_core.hpp"
#include "hwlink/link.hpp"

namespace meridian::gateway {

using namespace std::chrono_literals;
namespace msg = meridian::msg;
namespace topic = meridian::dds::topic;

struct GatewayNode::Impl {
  meridian::node::Node& node;
  std::uint16_t port;
  meridian::dds::Writer<msg::Encoder> encoder;
  meridian::dds::Writer<msg::Receiver> receiver;
  meridian::dds::Writer<msg::Health> health;
  meridian::dds::Reader<msg::DriveCommand> drives;
  meridian::dds::Reader<msg::BurstRequest> burst_requests;
  meridian::dds::Writer<msg::RawBurst> bursts;
  GatewayParams params;
  std::mutex mutex;  // conn (send half), latest, have_frame, burst ids and burst numbering
  meridian::hwlink::Connection conn;
  meridian::hw::Frame latest;
  bool have_frame = false;
  std::map<std::uint32_t, std::uint64_t> burst_ids;
  std::uint32_t burst_id = 0;
  std::uint64_t burst_seq = 0;
  msg::Encoder encoder_sample;
  msg::Receiver receiver_sample;
  msg::Health health_sample;
  std::uint64_t encoder_seq = 0, receiver_seq = 0, health_seq = 0;

  Impl(meridian::node::Node& n, int p)
      : node(n),
        port(static_cast<std::uint16_t>(p > 0 ? p : static_cast<int>(n.station().hardware().port()))),
        encoder(n.participant().writer<topic::Encoder>()),
        receiver(n.participant().writer<topic::Receiver>()),
        health(n.participant().writer<topic::Health>()),
        drives(n.participant().reader<topic::Drive>()),
        burst_requests(n.participant().reader<topic::BurstRequest>()),
        bursts(n.participant().writer<topic::Burst>()) {
    params.antenna = n.antenna();
    params.tach_gain_v_rad_s = n.station().servo().tach_gain_v_rad_s();
    params.drive_limit_ma = n.station().servo().drive_limit_ma();
  }

  int run() {
    auto& state = node.state();
    state.set(msg::SERVICE_STARTING, "connecting to hardware");
    std::thread forwarder([this] { forward(); });
    const auto& hw = node.station().hardware();
    spdlog::info("meridian-gateway: hardware at {}:{}", hw.host(), port);
    double backoff = hw.reconnect_min_s();
    while (!meridian::node::stop_requested()) {
      std::string err;
      const int fd = meridian::hwlink::connect_tcp(hw.host(), port, 500, err);
      if (fd < 0) {
        state.set(msg::SERVICE_FAULT, "hardware unreachable: " + err);
        publish_unavailable();
        meridian::node::sleep_for(std::chrono::duration_cast<std::chrono::nanoseconds>(
            std::chrono::duration<double>(backoff)));
        backoff = std::min(backoff * 2.0, hw.reconnect_max_s());
        continue;
      }
      backoff = hw.reconnect_min_s();
      {
        std::lock_guard lock(mutex);
        conn = meridian::hwlink::Connection(fd);
        have_frame = false;
      }
      spdlog::info("connected to hardware at {}:{}", hw.host(), port);
      state.set(msg::SERVICE_STANDBY, "hardware link up, no frame yet");
      read_frames();
      {
        std::lock_guard lock(mutex);
        conn.close();
        have_frame = false;
      }
      publish_unavailable();
    }
    {
      std::lock_guard lock(mutex);
      conn.shutdown();
    }
    forwarder.join();
    return 0;
  }

  void read_frames() {
    auto& state = node.state();
    double period_s = 1.0 / node.station().servo().rate_hz();
    bool lockstep = true;
    while (!meridian::node::stop_requested()) {
      // Two periods without a frame: the axes are unavailable. In lockstep the sim is the time master and
      // may legitimately wait for the servo's peers; only a wait beyond the lockstep guard is a fault.
      const double timeout_s = lockstep ? node.station().servo().lockstep_guard_s() : 2.0 * period_s;
      meridian::hw::FromHardware m;
      auto r = meridian::hwlink::ReadResult::kTimeout;
      const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
      do {
        // In lockstep the wait is cut in 0.2 s steps: a reader that matched late (a restarted service)
        // gets the newest frame's samples again in between.
        node.between_waits();
        const auto left = std::chrono::duration<double>(until - std::chrono::steady_clock::now()).count();
        r = conn.receive(m, static_cast<int>(std::min(lockstep ? 0.2 : timeout_s, std::max(0.0, left)) * 1000.0) + 1,
                         meridian::node::stop_fd());
      } while (r == meridian::hwlink::ReadResult::kTimeout && lockstep && !meridian::node::stop_requested() &&
               std::chrono::steady_clock::now() < until);
      if (meridian::node::stop_requested()) return;
      if (r == meridian::hwlink::ReadResult::kTimeout) {
        state.set(msg::SERVICE_FAULT, lockstep ? "no hardware frame within the lockstep guard"
                                               : "no hardware frame within two periods");
        publish_unavailable();
        continue;
      }
      if (r == meridian::hwlink::ReadResult::kClosed) {
        state.set(msg::SERVICE_FAULT, "hardware closed the connection");
        return;
      }
      if (r == meridian::hwlink::ReadResult::kError) {
        state.set(msg::SERVICE_FAULT, "malformed message from hardware: " + conn.error());
        return;
      }
      if (m.has_hello()) {
        period_s = m.hello().period_s() > 0 && std::isfinite(m.hello().period_s()) ? m.hello().period_s() : period_s;
        spdlog::info("hardware '{}' antenna '{}' period {} s", m.hello().hardware(), m.hello().antenna(),
                     period_s);
        if (m.hello().antenna() != params.antenna) {
          state.set(msg::SERVICE_FAULT, "hardware is antenna '" + m.hello().antenna() + "', station is '" +
                                            params.antenna + "'");
          return;
        }
        continue;
      }
      if (m.has_burst()) {
        publish_burst(m.burst());
        continue;
      }
      if (!m.has_frame()) continue;
      const auto& f = m.frame();
      lockstep = f.lockstep();
      if (f.axis_size() != 2) {
        state.set(msg::SERVICE_FAULT, "hardware frame with " + std::to_string(f.axis_size()) + " axes");
        continue;
      }
      node.stats().begin();
      {
        std::lock_guard lock(mutex);
        latest = f;
        have_frame = true;
      }
      to_encoder(f, params, true, ++encoder_seq, encoder_sample);
      encoder.write(encoder_sample);
      to_receiver(f, params, ++receiver_seq, receiver_sample);
      receiver.write(receiver_sample);
      to_health(f, params, true, ++health_seq, health_sample);
      health.write(health_sample);
      node.stats().end();
      state.set(msg::SERVICE_ENABLED,
                f.watchdog_tripped() ? "link up; hardware watchdog tripped (brakes set)" : "link up");
      node.stats().maybe_publish();
    }
  }

  void publish_unavailable() {
    meridian::hw::Frame f;
    {
      std::lock_guard lock(mutex);
      f = latest;
    }
    if (f.axis_size() != 2) f.add_axis(), f.add_axis();
    to_encoder(f, params, false, ++encoder_seq, encoder_sample);
    encoder.write(encoder_sample);
    to_health(f, params, false, ++health_seq, health_sample);
    health.write(health_sample);
  }

  void publish_burst(const meridian::hw::RawBurst& b) {
    msg::RawBurst out;
    {
      std::lock_guard lock(mutex);
      const auto it = burst_ids.find(b.request_id());
      if (it == burst_ids.end()) return;  // not ours, or answered already
      out.request_seq(it->second);
      burst_ids.erase(it);
      out.seq(++burst_seq);
    }
    out.antenna(params.antenna);
    out.tai_ns(b.first_tai_ns());
    out.channel(b.channel());
    out.rate_hz(b.rate_hz());
    out.first_tai_ns(b.first_tai_ns());
    out.error(b.error());
    const int n = std::min(b.samples_size(), 4096);
    out.samples().assign(b.samples().begin(), b.samples().begin() + n);
    bursts.write(out);
  }

  void forward_bursts() {
    msg::BurstRequest r;
    while (burst_requests.take(r)) {
      if (r.antenna() != params.antenna) continue;
      meridian::hw::ToHardware out;
      auto* b = out.mutable_burst();
      b->set_channel(r.channel());
      b->set_rate_hz(r.rate_hz());
      b->set_count(r.count());
      std::lock_guard lock(mutex);
      b->set_request_id(++burst_id);
      if (!(std::isfinite(r.rate_hz()) && r.rate_hz() > 0 && r.rate_hz() <= 12000 && r.count() >= 1 &&
            r.count() <= 4096)) {
        refuse_burst_locked(r, "burst needs 0 < rate_hz <= 12000 and 1 <= count <= 4096");
        continue;
      }
      if (!have_frame || !conn.open()) {
        refuse_burst_locked(r, "hardware link down");
        continue;
      }
      burst_ids[burst_id] = r.seq();
      if (burst_ids.size() > 64) burst_ids.erase(burst_ids.begin());  // hardware that never answered
      if (!conn.send(out)) refuse_burst_locked(r, "send to hardware failed: " + conn.send_error());
    }
  }

  void refuse_burst_locked(const msg::BurstRequest& r, const std::string& why) {
    msg::RawBurst out;
    out.antenna(params.antenna);
    out.tai_ns(node.clock().now());
    out.seq(++burst_seq);
    out.request_seq(r.seq());
    out.channel(r.channel());
    out.rate_hz(r.rate_hz());
    out.error(why);
    bursts.write(out);
  }

  /// The forwarder thread: drives and burst requests, woken by their arrival or the stop.
  void forward() {
    meridian::node::Waiter w;
    w.add(drives).add(burst_requests);
    msg::DriveCommand d;
    std::uint64_t refused = 0;
    while (!meridian::node::stop_requested()) {
      forward_bursts();
      while (drives.take(d)) {
        meridian::hw::ToHardware out;
        std::lock_guard lock(mutex);
        const std::string why = to_hardware(d, params, latest.tick(), have_frame && conn.open(), out);
        if (!why.empty()) {
          if (++refused % 100 == 1) spdlog::warn("drive not forwarded: {} ({} so far)", why, refused);
          continue;
        }
        if (!conn.send(out)) spdlog::warn("drive send failed: {}", conn.send_error());
      }
      w.wait_for(1s);
    }
  }
};

GatewayNode::GatewayNode(meridian::node::Node& node, int port) : impl_(std::make_unique<Impl>(node, port)) {}
GatewayNode::~GatewayNode() = default;
int GatewayNode::run() { return impl_->run(); }

}  // namespace meridian::gateway
