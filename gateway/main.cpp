// meridian-gateway: the only process that talks to hardware. Hardware protocol client <-> DDS.
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <map>
#include <mutex>
#include <thread>

#include "config/station.hpp"
#include "dds/service.hpp"
#include "gateway_core.hpp"
#include "hardwarePubSubTypes.h"
#include "hwlink/link.hpp"

namespace {

using namespace std::chrono_literals;
namespace msg = meridian::msg;
namespace topic = meridian::dds::topic;
using meridian::dds::QosClass;

class Gateway {
 public:
  Gateway(const meridian::config::StationFile& s, std::uint32_t domain, std::uint16_t port)
      : station_(s),
        port_(port),
        participant_(s.profiles_path, domain, "meridian-gateway"),
        encoder_(participant_.writer<msg::EncoderPubSubType>(topic::kEncoder, QosClass::kControl)),
        receiver_(participant_.writer<msg::ReceiverPubSubType>(topic::kReceiver, QosClass::kControl)),
        health_(participant_.writer<msg::HealthPubSubType>(topic::kHealth, QosClass::kTelemetry)),
        drive_(participant_.reader<msg::DriveCommandPubSubType>(topic::kDrive, QosClass::kControl)),
        burst_requests_(
            participant_.reader<msg::BurstRequestPubSubType>(topic::kBurstRequest, QosClass::kCommand)),
        bursts_(participant_.writer<msg::RawBurstPubSubType>(topic::kBurst, QosClass::kCommand)),
        state_(participant_, s.station.name(), "meridian-gateway", clock_) {
    params_.antenna = s.station.name();
    params_.tach_gain_v_rad_s = s.station.servo().tach_gain_v_rad_s();
    params_.drive_limit_ma = s.station.servo().drive_limit_ma();
  }

  int run() {
    state_.set(msg::SERVICE_STARTING, "connecting to hardware");
    std::thread forwarder([this] { forward_drives(); });
    const auto& hw = station_.station.hardware();
    double backoff = hw.reconnect_min_s();
    while (!meridian::dds::stop_requested()) {
      std::string err;
      const int fd = meridian::hwlink::connect_tcp(hw.host(), port_, 500, err);
      if (fd < 0) {
        state_.set(msg::SERVICE_FAULT, "hardware unreachable: " + err);
        publish_unavailable();
        std::this_thread::sleep_for(std::chrono::duration<double>(backoff));
        backoff = std::min(backoff * 2.0, hw.reconnect_max_s());
        continue;
      }
      backoff = hw.reconnect_min_s();
      {
        std::lock_guard lock(send_mutex_);
        conn_ = meridian::hwlink::Connection(fd);
        have_frame_ = false;
      }
      spdlog::info("connected to hardware at {}:{}", hw.host(), port_);
      read_frames();
      {
        std::lock_guard lock(send_mutex_);
        conn_.close();
        have_frame_ = false;
      }
      publish_unavailable();
    }
    {
      std::lock_guard lock(send_mutex_);
      conn_.shutdown();
    }
    forwarder.join();
    state_.set(msg::SERVICE_STOPPED, "stopped");
    return 0;
  }

 private:
  void read_frames() {
    double period_s = 1.0 / station_.station.servo().rate_hz();
    bool lockstep = true;
    while (!meridian::dds::stop_requested()) {
      // Two periods without a frame: the axes are unavailable (lockstep allows for the servo's bounded wait).
      const double timeout_s =
          lockstep ? station_.station.servo().lockstep_wait_s() + 2.0 * period_s : 2.0 * period_s;
      meridian::hw::FromHardware m;
      const auto r = conn_.receive(m, static_cast<int>(timeout_s * 1000.0) + 1);
      if (r == meridian::hwlink::ReadResult::kTimeout) {
        state_.set(msg::SERVICE_FAULT, "no hardware frame within two periods");
        publish_unavailable();
        continue;
      }
      if (r == meridian::hwlink::ReadResult::kClosed) {
        state_.set(msg::SERVICE_FAULT, "hardware closed the connection");
        return;
      }
      if (r == meridian::hwlink::ReadResult::kError) {
        state_.set(msg::SERVICE_FAULT, "malformed message from hardware: " + conn_.error());
        return;
      }
      if (m.has_hello()) {
        period_s = m.hello().period_s() > 0 ? m.hello().period_s() : period_s;
        spdlog::info("hardware '{}' antenna '{}' period {} s", m.hello().hardware(), m.hello().antenna(),
                     period_s);
        if (m.hello().antenna() != params_.antenna) {
          state_.set(msg::SERVICE_FAULT, "hardware is antenna '" + m.hello().antenna() + "', station is '" +
                                             params_.antenna + "'");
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
        state_.set(msg::SERVICE_FAULT, "hardware frame with " + std::to_string(f.axis_size()) + " axes");
        continue;
      }
      {
        std::lock_guard lock(send_mutex_);
        latest_ = f;
        have_frame_ = true;
      }
      meridian::gateway::to_encoder(f, params_, true, ++encoder_seq_, encoder_sample_);
      encoder_.write(encoder_sample_);
      meridian::gateway::to_receiver(f, params_, ++receiver_seq_, receiver_sample_);
      receiver_.write(receiver_sample_);
      meridian::gateway::to_health(f, params_, true, ++health_seq_, health_sample_);
      health_.write(health_sample_);
      state_.set(msg::SERVICE_ENABLED,
                 f.watchdog_tripped() ? "link up; hardware watchdog tripped (brakes set)" : "link up");
    }
  }

  void publish_unavailable() {
    meridian::hw::Frame f;
    {
      std::lock_guard lock(send_mutex_);
      f = latest_;
    }
    if (f.axis_size() != 2) f.add_axis(), f.add_axis();
    meridian::gateway::to_encoder(f, params_, false, ++encoder_seq_, encoder_sample_);
    encoder_.write(encoder_sample_);
    meridian::gateway::to_health(f, params_, false, ++health_seq_, health_sample_);
    health_.write(health_sample_);
  }

  void publish_burst(const meridian::hw::RawBurst& b) {
    msg::RawBurst out;
    std::uint64_t request_seq = 0;
    {
      std::lock_guard lock(send_mutex_);
      const auto it = burst_ids_.find(b.request_id());
      if (it == burst_ids_.end()) return;  // not ours, or answered already
      request_seq = it->second;
      burst_ids_.erase(it);
    }
    out.antenna(params_.antenna);
    out.tai_ns(b.first_tai_ns());
    out.seq(++burst_seq_);
    out.request_seq(request_seq);
    out.channel(b.channel());
    out.rate_hz(b.rate_hz());
    out.first_tai_ns(b.first_tai_ns());
    out.error(b.error());
    const int n = std::min(b.samples_size(), 4096);
    out.samples().assign(b.samples().begin(), b.samples().begin() + n);
    bursts_.write(out);
  }

  void forward_bursts() {
    msg::BurstRequest r;
    while (burst_requests_.take(r)) {
      if (r.antenna() != params_.antenna) continue;
      meridian::hw::ToHardware out;
      auto* b = out.mutable_burst();
      b->set_channel(r.channel());
      b->set_rate_hz(r.rate_hz());
      b->set_count(r.count());
      std::lock_guard lock(send_mutex_);
      b->set_request_id(++burst_id_);
      if (!(std::isfinite(r.rate_hz()) && r.rate_hz() > 0 && r.rate_hz() <= 12000 && r.count() >= 1 &&
            r.count() <= 4096)) {
        refuse_burst(r, "burst needs 0 < rate_hz <= 12000 and 1 <= count <= 4096");
        continue;
      }
      if (!have_frame_ || !conn_.open()) {
        refuse_burst(r, "hardware link down");
        continue;
      }
      burst_ids_[burst_id_] = r.seq();
      if (burst_ids_.size() > 64) burst_ids_.erase(burst_ids_.begin());  // hardware that never answered
      if (!conn_.send(out)) refuse_burst(r, "send to hardware failed: " + conn_.error());
    }
  }

  void refuse_burst(const msg::BurstRequest& r, const std::string& why) {
    msg::RawBurst out;
    out.antenna(params_.antenna);
    out.tai_ns(clock_.now());
    out.seq(++burst_seq_);
    out.request_seq(r.seq());
    out.channel(r.channel());
    out.rate_hz(r.rate_hz());
    out.error(why);
    bursts_.write(out);
  }

  void forward_drives() {
    msg::DriveCommand d;
    std::uint64_t refused = 0;
    while (!meridian::dds::stop_requested()) {
      forward_bursts();
      if (!drive_.wait(50ms)) continue;
      while (drive_.take(d)) {
        meridian::hw::ToHardware out;
        std::lock_guard lock(send_mutex_);
        const std::string why =
            meridian::gateway::to_hardware(d, params_, latest_.tick(), have_frame_ && conn_.open(), out);
        if (!why.empty()) {
          if (++refused % 100 == 1) spdlog::warn("drive not forwarded: {} ({} so far)", why, refused);
          continue;
        }
        if (!conn_.send(out)) spdlog::warn("drive send failed: {}", conn_.error());
      }
    }
  }

  const meridian::config::StationFile& station_;
  std::uint16_t port_;
  meridian::time::RealClock clock_;
  meridian::dds::Participant participant_;
  meridian::dds::Writer<msg::Encoder> encoder_;
  meridian::dds::Writer<msg::Receiver> receiver_;
  meridian::dds::Writer<msg::Health> health_;
  meridian::dds::Reader<msg::DriveCommand> drive_;
  meridian::dds::Reader<msg::BurstRequest> burst_requests_;
  meridian::dds::Writer<msg::RawBurst> bursts_;
  std::map<std::uint32_t, std::uint64_t> burst_ids_;
  std::uint32_t burst_id_ = 0;
  std::uint64_t burst_seq_ = 0;
  meridian::dds::ServiceStateWriter state_;
  meridian::gateway::GatewayParams params_;
  std::mutex send_mutex_;
  meridian::hwlink::Connection conn_;
  meridian::hw::Frame latest_;
  bool have_frame_ = false;
  msg::Encoder encoder_sample_;
  msg::Receiver receiver_sample_;
  msg::Health health_sample_;
  std::uint64_t encoder_seq_ = 0, receiver_seq_ = 0, health_seq_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"meridian-gateway: hardware protocol <-> DDS"};
  std::string station_path;
  int domain = -1;
  int port = -1;
  app.add_option("--station", station_path, "station file")->required();
  app.add_option("--domain", domain, "DDS domain (default: the station file's)");
  app.add_option("--port", port, "hardware TCP port (default: the station file's)");
  CLI11_PARSE(app, argc, argv);
  meridian::dds::install_stop_handlers();
  try {
    const auto station = meridian::config::load_station(station_path);
    const auto d = domain >= 0 ? static_cast<std::uint32_t>(domain) : station.station.dds().domain();
    const auto p =
        static_cast<std::uint16_t>(port > 0 ? port : static_cast<int>(station.station.hardware().port()));
    Gateway gw(station, d, p);
    spdlog::info("meridian-gateway: {} domain {} hardware {}:{}", station.station.name(), d,
                 station.station.hardware().host(), p);
    return gw.run();
  } catch (const std::exception& e) {
    spdlog::error("meridian-gateway: {}", e.what());
    return 1;
  }
}
