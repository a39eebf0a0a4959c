// Gateway node: hardware frames to DDS on the loop thread; drives and burst requests to the hardware on
// the forwarder thread. Everything the two threads share is under one mutex.
#include "gateway_node.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <map>
#include <mutex>
#include <thread>
#include <vector>

#include "dds/fields.hpp"
#include "gateway_core.hpp"
#include "hwlink/link.hpp"

namespace meridian::gateway {

using namespace std::chrono_literals;
namespace msg = meridian::msg;
namespace topic = meridian::dds::topic;

namespace {
/// A cause that repeats (a peer that keeps refusing) is logged once, then counted.
class RepeatedCause {
 public:
  void report(const std::string& cause) {
    if (cause == last_) {
      if (++count_ % 100 == 0) spdlog::warn("{} (repeated {} times)", cause, count_);
      return;
    }
    if (count_ > 1) spdlog::warn("{} (repeated {} times in all)", last_, count_);
    last_ = cause;
    count_ = 1;
    spdlog::warn("{}", cause);
  }
  void clear() {
    last_.clear();
    count_ = 0;
  }
  std::uint64_t count() const { return count_; }
  const std::string& last() const { return last_; }

 private:
  std::string last_;
  std::uint64_t count_ = 0;
};
}  // namespace

struct GatewayNode::Impl {
  meridian::node::Node& node;
  HardwareClock hardware_clock;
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
  meridian::node::AlarmWriter alarms;
  meridian::node::SingleInstance single;
  std::string standing_by;                // the gateway this one yields to ("" when it serves)
  std::vector<std::string> refused_seen;  // later gateways already announced
  bool owned_link = false;  // this gateway has served the antenna: its unavailable samples mean "link lost"
  RepeatedCause faults;
  std::atomic<std::uint64_t> foreign_drives{0};  // drives from a second writer, refused (forwarder thread)
  std::uint64_t foreign_announced = 0;

  Impl(meridian::node::Node& n, int p, HardwareClock c)
      : node(n),
        hardware_clock(c),
        port(static_cast<std::uint16_t>(p > 0 ? p : static_cast<int>(n.station().hardware().port()))),
        encoder(n.participant().writer<topic::Encoder>()),
        receiver(n.participant().writer<topic::Receiver>()),
        health(n.participant().writer<topic::Health>()),
        drives(n.participant().reader<topic::Drive>()),
        burst_requests(n.participant().reader<topic::BurstRequest>()),
        bursts(n.participant().writer<topic::Burst>()),
        alarms(n.participant(), n.antenna(), "meridian-gateway"),
        single(n.participant(), n.state()) {
    params.antenna = n.antenna();
    // The hardware's frames come at the servo's rate or faster: a Hello announcing a slower period
    // than 1.5 station periods is refused, and frame loss is judged against twice the accepted period.
    params.max_period_s = 1.5 / n.station().servo().rate_hz();
    params.tach_gain_v_rad_s = n.station().servo().tach_gain_v_rad_s();
    params.drive_limit_ma = n.station().servo().drive_limit_ma();
  }

  /// Frames dropped as stamped too soon within a second before the link counts as flooded.
  static constexpr int kFloodDrops = 50;
  bool flooded = false;  // the last connection ended in a flood: backed off from like a refusal

  void fault(const std::string& why) {
    node.state().set(msg::SERVICE_FAULT, why);
    faults.report(why);
  }

  /// One gateway per antenna: an earlier one serving the same antenna makes this one stand by (it never
  /// connects or publishes) until that one is gone. Returns true while standing by.
  bool stand_by() {
    const auto v = single.check();
    const auto t = node.clock().now();
    for (const auto& who : v.refused) {
      if (std::find(refused_seen.begin(), refused_seen.end(), who) != refused_seen.end()) continue;
      refused_seen.push_back(who);
      spdlog::warn("a second gateway for antenna '{}' ({}) was told to stand by: this one serves",
                   params.antenna, who);
    }
    if (!v.yield_to.empty()) {
      if (standing_by != v.yield_to) {
        standing_by = v.yield_to;
        const std::string why =
            "another gateway serves antenna '" + params.antenna + "' (" + v.yield_to +
            "): this one stands by, connects to nothing and publishes no hardware samples";
        spdlog::error("{}", why);
        alarms.raise("gateway.duplicate", msg::SEVERITY_SERIOUS, why, t);
        node.state().set(msg::SERVICE_FAULT, why);
      }
      return true;
    }
    if (!standing_by.empty()) {
      spdlog::info("the gateway this one stood by for ({}) is gone: taking over", standing_by);
      alarms.clear("gateway.duplicate", "the other gateway is gone; this one serves", t);
      standing_by.clear();
    }
    if (const auto n = foreign_drives.load(); n != foreign_announced) {
      if (foreign_announced == 0)
        alarms.raise("gateway.second_drive", msg::SEVERITY_SERIOUS,
                     "drive samples from a second writer refused: one servo per antenna", t);
      foreign_announced = n;
    }
    return false;
  }

  int run() {
    auto& state = node.state();
    state.set(msg::SERVICE_STARTING, "connecting to hardware");
    std::thread forwarder([this] { forward(); });
    const auto& hw = node.station().hardware();
    spdlog::info("meridian-gateway: hardware at {}:{}", hw.host(), port);
    // Another gateway of this antenna already running is known before connecting.
    single.settle();
    double backoff = hw.reconnect_min_s();
    auto pause = [&] {
      meridian::node::sleep_for(
          std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(backoff)));
      backoff = std::min(backoff * 2.0, hw.reconnect_max_s());
    };
    while (!meridian::node::stop_requested()) {
      if (stand_by()) {
        meridian::node::sleep_for(200ms);
        continue;
      }
      std::string err;
      const int fd = meridian::hwlink::connect_tcp(hw.host(), port, 500, err);
      if (fd < 0) {
        fault("hardware unreachable: " + err);
        publish_unavailable();
        pause();
        continue;
      }
      {
        std::lock_guard lock(mutex);
        conn = meridian::hwlink::Connection(fd);
        have_frame = false;
      }
      state.set(msg::SERVICE_STANDBY, "connected to hardware, waiting for its Hello");
      const bool served = read_frames();
      {
        std::lock_guard lock(mutex);
        conn.close();
        have_frame = false;
      }
      publish_unavailable();
      // A link that served frames is retried at once; one that never got that far (no or a wrong Hello,
      // garbage, a peer that hangs up) backs off, doubling up to reconnect_max_s.
      if (served && !flooded) {
        backoff = hw.reconnect_min_s();
      } else {
        pause();
      }
    }
    {
      std::lock_guard lock(mutex);
      conn.shutdown();
    }
    forwarder.join();
    if (faults.count() > 1) spdlog::warn("{} (repeated {} times in all)", faults.last(), faults.count());
    return 0;
  }

  /// Serves one connection. Returns whether frames were served after a valid Hello.
  bool read_frames() {
    auto& state = node.state();
    const auto& hw = node.station().hardware();
    double period_s = 1.0 / node.station().servo().rate_hz();
    bool lockstep = true;
    bool hello = false, served = false;
    flooded = false;
    // Real time: a frame stamped less than half a period after the one before is dropped, and more
    // than kFloodDrops of those within a second is a flood (a backlog after a stall is stamped a period
    // apart, and is served).
    std::int64_t last_stamp = 0;
    int too_soon = 0;
    auto window = std::chrono::steady_clock::now();
    const auto hello_until =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(hw.hello_timeout_s());
    while (!meridian::node::stop_requested()) {
      // Before the Hello: hello_timeout_s. Then two accepted periods without a frame make the axes
      // unavailable; in lockstep the sim is the time master and may legitimately wait for the servo's
      // peers, so only a wait beyond the lockstep guard is a fault.
      const auto until =
          !hello ? hello_until
                 : std::chrono::steady_clock::now() +
                       std::chrono::duration<double>(lockstep ? node.station().servo().lockstep_guard_s()
                                                              : 2.0 * period_s);
      meridian::hw::FromHardware m;
      auto r = meridian::hwlink::ReadResult::kTimeout;
      do {
        // In lockstep the wait is cut in 0.2 s steps: a reader that matched late (a restarted service)
        // gets the newest frame's samples again in between.
        node.between_waits();
        const auto left = std::chrono::duration<double>(until - std::chrono::steady_clock::now()).count();
        const double step = hello && !lockstep ? left : std::min(0.2, left);
        r = conn.receive(m, static_cast<int>(std::max(0.0, step) * 1000.0) + 1, meridian::node::stop_fd());
      } while (r == meridian::hwlink::ReadResult::kTimeout && (lockstep || !hello) &&
               !meridian::node::stop_requested() && std::chrono::steady_clock::now() < until);
      if (meridian::node::stop_requested()) return served;
      if (r == meridian::hwlink::ReadResult::kTimeout) {
        if (!hello) {
          fault("no Hello from the hardware within hello_timeout_s (" + std::to_string(hw.hello_timeout_s()) +
                " s)");
          return served;
        }
        fault(lockstep ? "no hardware frame within the lockstep guard"
                       : "no hardware frame within two periods");
        publish_unavailable();
        continue;
      }
      if (r == meridian::hwlink::ReadResult::kClosed) {
        fault(hello ? "hardware closed the connection" : "hardware closed the connection before its Hello");
        return served;
      }
      if (r == meridian::hwlink::ReadResult::kError) {
        fault("malformed message from hardware: " + conn.error());
        return served;
      }
      if (m.has_hello()) {
        if (hello) continue;  // a repeated Hello changes nothing
        if (const std::string why = check_hello(m.hello(), params); !why.empty()) {
          fault("hardware refused: " + why);
          return served;
        }
        hello = true;
        period_s = m.hello().period_s();
        spdlog::info("hardware '{}' antenna '{}' period {} s protocol {}", m.hello().hardware(),
                     m.hello().antenna(), period_s, m.hello().protocol_version());
        continue;
      }
      if (!hello) {
        fault("hardware refused: it sent a message before its Hello");
        return served;
      }
      if (m.has_burst()) {
        publish_burst(m.burst());
        continue;
      }
      if (!m.has_frame()) continue;
      const auto& f = m.frame();
      lockstep = f.lockstep();
      if ((hardware_clock == HardwareClock::kReal && lockstep) ||
          (hardware_clock == HardwareClock::kLockstep && !lockstep)) {
        fault(lockstep ? "hardware refused: a frame claims lockstep, but this gateway runs in real time "
                         "(--hardware-clock real): frames that claim lockstep are not judged for a flood"
                       : "hardware refused: a frame claims real time, but this gateway runs in lockstep "
                         "(--hardware-clock lockstep)");
        publish_unavailable();
        flooded = true;  // backed off from like a refusal
        return served;
      }
      if (f.axis_size() != 2) {
        fault("hardware frame with " + std::to_string(f.axis_size()) +
              (f.axis_size() == 1 ? " axis" : " axes") + ", the mount has 2");
        publish_unavailable();
        continue;
      }
      if (!lockstep) {
        const auto half = static_cast<std::int64_t>(0.5e9 * period_s);  // the Hello's period: checked finite
        if (std::chrono::steady_clock::now() - window > 1s) {
          window = std::chrono::steady_clock::now();
          too_soon = 0;
        }
        // A stamp earlier than the last (the hardware's clock stepped back) is served, and counted: a
        // flood of ever earlier stamps is a flood too.
        const bool back = last_stamp != 0 && f.tai_ns() < last_stamp;
        const bool soon = last_stamp != 0 && !back &&  // the difference unsigned: any stamps, no overflow
                          static_cast<std::uint64_t>(f.tai_ns()) - static_cast<std::uint64_t>(last_stamp) <
                              static_cast<std::uint64_t>(half);
        if ((back || soon) && ++too_soon > kFloodDrops) {
          fault("hardware floods the link: more than " + std::to_string(kFloodDrops) +
                " frames within a second stamped less than half its period (" + std::to_string(period_s) +
                " s) after the one before, or earlier");
          flooded = true;
          return served;
        }
        if (soon) continue;
        last_stamp = f.tai_ns();
      }
      if (stand_by()) return served;  // another gateway serves this antenna
      node.stats().begin();
      {
        std::lock_guard lock(mutex);
        latest = f;
        have_frame = true;
      }
      served = owned_link = true;
      to_encoder(f, params, true, ++encoder_seq, encoder_sample);
      to_receiver(f, params, ++receiver_seq, receiver_sample);
      to_health(f, params, true, ++health_seq, health_sample);
      if (lockstep) {
        // The encoder sample last: a monitor that holds a frame's encoder sample (reliable) and not its
        // health sample (best effort) then knows that one was lost, and paces on (monitor_node.cpp). The
        // receiver's before the health sample, as in real time: the readiness verification pairs them.
        receiver.write(receiver_sample);
        health.write(health_sample);
        encoder.write(encoder_sample);
      } else {
        encoder.write(encoder_sample);  // the servo's input first: the loop's latency
        receiver.write(receiver_sample);
        health.write(health_sample);
      }
      node.stats().end();
      if (const std::string bad = non_finite_axes(f); !bad.empty()) {
        state.set(msg::SERVICE_DEGRADED,
                  "link up; " + bad + ": encoder or tach not finite, published unavailable");
      } else {
        state.set(msg::SERVICE_ENABLED,
                  f.watchdog_tripped() ? "link up; hardware watchdog tripped (brakes set)" : "link up");
      }
      if (faults.count() > 1)
        spdlog::info("link up after: {} (repeated {} times)", faults.last(), faults.count());
      faults.clear();
      node.stats().maybe_publish();
    }
    return served;
  }

  /// "The axes do not answer", only from the gateway that served the antenna (a standing-by or never
  /// connected gateway says nothing on the shared topic).
  void publish_unavailable() {
    if (!owned_link || !standing_by.empty()) return;
    meridian::hw::Frame f;
    {
      std::lock_guard lock(mutex);
      f = latest;
    }
    if (f.axis_size() != 2) f.add_axis(), f.add_axis();
    to_encoder(f, params, false, ++encoder_seq, encoder_sample);
    to_health(f, params, false, ++health_seq, health_sample);
    health.write(health_sample);  // the encoder sample after it, as for a frame in lockstep
    encoder.write(encoder_sample);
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
      b->set_start_tai_ns(r.start_tai_ns());
      std::lock_guard lock(mutex);
      b->set_request_id(++burst_id);
      namespace fields = meridian::dds::fields;
      if (const std::string why = fields::first_of(
              fields::too_long("channel", r.channel()),
              r.rate_hz() > 0 || !std::isfinite(r.rate_hz())
                  ? fields::outside("rate_hz", r.rate_hz(), 0, 12000, "Hz")
                  : "rate_hz = " + fields::num(r.rate_hz()) + " Hz: a burst's rate is above 0",
              r.count() >= 1 && r.count() <= 4096
                  ? std::string()
                  : "count " + std::to_string(r.count()) + " is outside [1, 4096]");
          !why.empty()) {
        refuse_burst_locked(r, "burst: " + why);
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
    out.channel(r.channel().size() <= meridian::dds::fields::kMaxName ? r.channel() : std::string());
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
    // One servo per antenna: drives are taken from one writer; another writer's are refused while that
    // one is heard (a silence of 0.5 s hands the drive to the next writer).
    eprosima::fastdds::dds::InstanceHandle_t owner, writer;
    bool have_owner = false;
    auto owner_heard = std::chrono::steady_clock::now();
    while (!meridian::node::stop_requested()) {
      forward_bursts();
      while (drives.take(d, writer)) {
        if (d.antenna() != params.antenna) continue;
        const auto t = std::chrono::steady_clock::now();
        if (!have_owner || (writer != owner && t - owner_heard > 500ms)) {
          if (have_owner) spdlog::warn("drive now from another writer: the previous one is silent");
          owner = writer;
          have_owner = true;
        }
        if (writer != owner) {
          if (foreign_drives.fetch_add(1) % 100 == 0)
            spdlog::warn("drive from a second writer refused ({} so far): one servo per antenna",
                         foreign_drives.load());
          continue;
        }
        owner_heard = t;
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

GatewayNode::GatewayNode(meridian::node::Node& node, int port, HardwareClock clock)
    : impl_(std::make_unique<Impl>(node, port, clock)) {}
GatewayNode::~GatewayNode() = default;
int GatewayNode::run() { return impl_->run(); }

}  // namespace meridian::gateway
