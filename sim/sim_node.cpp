// Sim node: lockstep and real-time hardware loop.
#include "sim_node.hpp"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include "clockPubSubTypes.h"
#include "commonPubSubTypes.h"
#include "config/text_proto.hpp"
#include "dds/service.hpp"
#include "hwlink/link.hpp"
#include "receiver.hpp"
#include "simPubSubTypes.h"
#include "time/clock.hpp"
#include "time/loop_stats.hpp"
#include "true_target.hpp"

#include <fstream>

namespace meridian::sim {

using namespace std::chrono_literals;
namespace msg = meridian::msg;

struct SimNode::Impl {
  const meridian::config::StationFile& station;
  SimOptions opt;
  meridian::time::RealClock real_clock;
  std::unique_ptr<HardwareSim> hw;
  meridian::dds::Participant participant;
  meridian::dds::Writer<msg::ClockTick> clock_writer;
  meridian::dds::Reader<msg::SimCommand> command_reader;
  meridian::dds::AckWriter acks;
  meridian::dds::Writer<msg::SimTruth> truth_writer;
  msg::SimTruth truth;
  std::unique_ptr<meridian::dds::ServiceStateWriter> state;
  std::unique_ptr<TrueTarget> target;
  std::unique_ptr<ReceiverModel> receiver;
  bool sky_valid = false;  // this tick's true target direction
  meridian::pointing::Direction sky_dir;
  int listen_fd = -1;
  meridian::hwlink::Connection conn;
  bool started = false;
  std::uint64_t clock_seq = 0;
  std::uint64_t refused = 0;
  // Frame out -> answering drive in, on the monotonic clock: the whole station's loop latency.
  meridian::time::DurationSamples latency;
  std::chrono::steady_clock::time_point frame_sent{};
  std::uint64_t frame_tick = 0;

  Impl(const meridian::config::StationFile& s, const SimOptions& o)
      : station(s),
        opt(o),
        participant(s.profiles_path, o.domain, "meridian-sim"),
        clock_writer(participant.writer<msg::ClockTickPubSubType>(meridian::dds::topic::kClock,
                                                                  meridian::dds::QosClass::kControl)),
        command_reader(participant.reader<msg::SimCommandPubSubType>(meridian::dds::topic::kSimCommand,
                                                                     meridian::dds::QosClass::kCommand)),
        acks(participant, meridian::dds::topic::kSimAck, s.station.name(), meridian::dds::topic::kSimCommand),
        truth_writer(participant.writer<msg::SimTruthPubSubType>(meridian::dds::topic::kSimTruth,
                                                                 meridian::dds::QosClass::kControl)) {
    const meridian::time::TaiNs t0 =
        o.lockstep ? meridian::time::parse_iso_utc(o.start_utc) : real_clock.now();
    hw = std::make_unique<HardwareSim>(s.station, o.period_s, t0);
    hw->set_initial_angles(o.initial_deg[0] * meridian::config::kDegToRad,
                           o.initial_deg[1] * meridian::config::kDegToRad);
    state = std::make_unique<meridian::dds::ServiceStateWriter>(participant, s.station.name(), "meridian-sim",
                                                                real_clock);
    if (!o.truth_path.empty()) {
      meridian::scenario::TruthSpec spec;
      meridian::config::TextProtoFile file(o.truth_path, spec);
      try {
        target = std::make_unique<TrueTarget>(spec, s.station);
      } catch (const std::exception& e) {
        throw std::runtime_error(o.truth_path + ": " + e.what());
      }
    }
    const double noise_mrad = target && target->noise_override_mrad() >= 0
                                  ? target->noise_override_mrad()
                                  : s.station.receiver().noise_rms_mrad();
    receiver =
        std::make_unique<ReceiverModel>(s.station.receiver(), noise_mrad * 1e-3, s.station.receiver().seed());

    listen_fd = meridian::hwlink::listen_tcp(o.host, o.port);
    started = !o.wait_start;
  }

  void poll_commands() {
    msg::SimCommand c;
    while (command_reader.take(c)) {
      if (c.antenna() != station.station.name()) {
        acks.send(hw->tai(), c.seq(), msg::ACK_REJECTED,
                  "command for antenna '" + c.antenna() + "', this is '" + station.station.name() + "'");
      } else if (c.action() == msg::SIM_START) {
        started = true;
        acks.send(hw->tai(), c.seq(), msg::ACK_DONE, "started at tick " + std::to_string(hw->tick()));
      } else {
        meridian::dds::request_stop();
        acks.send(hw->tai(), c.seq(), msg::ACK_DONE, "stopping");
      }
    }
  }

  void accept_if_idle(int timeout_ms) {
    if (conn.open()) return;
    const int fd = meridian::hwlink::accept_tcp(listen_fd, timeout_ms);
    if (fd < 0) return;
    conn = meridian::hwlink::Connection(fd);
    meridian::hw::FromHardware hello;
    hello.mutable_hello()->set_hardware("meridian-sim");
    hello.mutable_hello()->set_antenna(station.station.name());
    hello.mutable_hello()->set_period_s(opt.period_s);
    hello.mutable_hello()->set_protocol_version(1);
    if (!conn.send(hello)) conn.close();
    spdlog::info("gateway connected at tick {}", hw->tick());
    state->set(msg::SERVICE_ENABLED, "hardware link up");
  }

  void drop(const std::string& why) {
    spdlog::warn("gateway link dropped at tick {}: {}", hw->tick(), why);
    conn.close();
    state->set(msg::SERVICE_STANDBY, "hardware link down: " + why);
  }

  void publish_truth() {
    truth.antenna(station.station.name());
    truth.tai_ns(hw->tai());
    truth.seq(truth.seq() + 1);
    truth.tick(hw->tick());
    for (int i = 0; i < 2; ++i) {
      const auto& st = hw->axis(i).state();
      auto& a = truth.axis()[static_cast<std::size_t>(i)];
      a.angle_rad(st.load_angle_rad);
      a.rate_rad_s(st.load_rate_rad_s);
      a.motor_angle_rad(st.motor_angle_rad);
      a.brake_level(st.brake_level);
      a.valve_current_ma(st.valve_current_ma);
      a.load_pressure_pa(st.load_pressure_pa);
    }
    truth.watchdog_tripped(hw->watchdog_tripped());
    truth.link_up(conn.open());
    truth.receiver_noise_rad({receiver->noise().value()[0], receiver->noise().value()[1]});
    meridian::pointing::Direction d;
    const bool valid = target && target->direction(hw->tai(), d);
    sky_valid = valid;
    sky_dir = d;
    truth.target_valid(valid);
    if (target) {
      const auto rf = target->rf_axis(truth.axis()[0].angle_rad(), truth.axis()[1].angle_rad());
      double az = 0, el = 0;
      meridian::pointing::azel_from_direction(rf, az, el);
      truth.rf_az_rad(az);
      truth.rf_el_rad(el);
      if (valid) {
        meridian::pointing::azel_from_direction(d, az, el);
        truth.target_az_rad(az);
        truth.target_el_rad(el);
        truth.pointing_error_rad(meridian::pointing::separation(d, rf));
      }
    }
    truth_writer.write(truth);
  }

  void publish_tick() {
    publish_truth();
    msg::ClockTick t;
    t.antenna(station.station.name());
    t.tai_ns(hw->tai());
    t.seq(++clock_seq);
    t.tick(hw->tick());
    t.period_s(opt.period_s);
    clock_writer.write(t);
  }

  // Handles one message from the gateway; true when it was the drive answering `tick`.
  bool handle(const meridian::hw::ToHardware& m, std::uint64_t tick) {
    if (m.has_burst()) {
      meridian::hw::FromHardware out;
      *out.mutable_burst() = hw->burst(m.burst());
      if (!conn.send(out)) drop("send failed");
      return false;
    }
    if (m.has_drive()) {
      const std::string why = hw->apply(m.drive());
      if (!why.empty()) {
        if (++refused % 100 == 1) spdlog::warn("refused drive: {} ({} so far)", why, refused);
        return false;
      }
      if (m.drive().answers_tick() == frame_tick && frame_sent.time_since_epoch().count() != 0) {
        latency.add(std::chrono::duration<double>(std::chrono::steady_clock::now() - frame_sent).count());
        frame_sent = {};
      }
      return m.drive().answers_tick() == tick;
    }
    return false;
  }

  bool send_frame() {
    meridian::hw::FromHardware out;
    *out.mutable_frame() = hw->frame(opt.lockstep);
    // The receiver sees the true target through the beam of the true RF axis.
    double dx = M_PI / 2, dy = M_PI / 2;
    const double t_s = static_cast<double>(hw->tick()) * opt.period_s;
    const bool signal = target && sky_valid && sky_dir.u > 0.0 && !target->blanked(t_s);
    if (signal)
      target->offsets(hw->axis(0).state().load_angle_rad, hw->axis(1).state().load_angle_rad, sky_dir, dx,
                      dy);
    const ReceiverSample rs = receiver->sample(dx, dy, signal);
    auto* rf = out.mutable_frame()->mutable_receiver();
    rf->set_error_x_v(rs.error_x_v);
    rf->set_error_y_v(rs.error_y_v);
    rf->set_agc_v(rs.agc_v);
    rf->set_lock(rs.lock);
    frame_tick = hw->tick();
    frame_sent = std::chrono::steady_clock::now();
    return conn.send(out);
  }

  int run_lockstep() {
    const auto wait = std::chrono::duration<double>(station.station.servo().lockstep_wait_s());
    bool unanswered = false;
    while (!meridian::dds::stop_requested()) {
      poll_commands();
      accept_if_idle(conn.open() ? 0 : 5);
      if (!started) {
        std::this_thread::sleep_for(5ms);
        continue;
      }
      if (opt.duration_s > 0 && hw->tick() * opt.period_s >= opt.duration_s) break;
      const std::uint64_t k = hw->tick();
      publish_tick();
      if (conn.open()) {
        if (!send_frame()) drop("send failed");
      }
      if (conn.open()) {
        // Lockstep: wait (bounded) for the drive that answers tick k. After a tick went unanswered the
        // bound shrinks to one period, so a silent controller lets time run at the real rate (and the
        // watchdog act) instead of crawling at one tick per lockstep_wait_s.
        const auto bound =
            unanswered ? std::chrono::duration<double>(opt.period_s) : std::chrono::duration<double>(wait);
        const auto deadline = std::chrono::steady_clock::now() +
                              std::chrono::duration_cast<std::chrono::steady_clock::duration>(bound);
        bool answered = false;
        while (!answered && conn.open() && !meridian::dds::stop_requested()) {
          const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
              deadline - std::chrono::steady_clock::now());
          if (left.count() <= 0) break;
          meridian::hw::ToHardware m;
          const auto r = conn.receive(m, static_cast<int>(std::min<long>(left.count(), 100)));
          if (r == meridian::hwlink::ReadResult::kMessage) {
            answered = handle(m, k);
          } else if (r == meridian::hwlink::ReadResult::kClosed) {
            drop("closed by peer");
          } else if (r == meridian::hwlink::ReadResult::kError) {
            drop(conn.error());
          }
        }
        if (!answered && !unanswered) spdlog::warn("tick {} unanswered within the lockstep bound", k);
        unanswered = !answered;
      } else {
        // Nobody drives: time goes on at the real rate so that the watchdog acts in sim time.
        std::this_thread::sleep_for(std::chrono::duration<double>(opt.period_s));
      }
      hw->advance();
      receiver->advance(opt.period_s);
    }
    return 0;
  }

  int run_realtime() {
    const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(opt.period_s));
    auto next = std::chrono::steady_clock::now();
    while (!meridian::dds::stop_requested()) {
      poll_commands();
      accept_if_idle(0);
      if (opt.duration_s > 0 && hw->tick() * opt.period_s >= opt.duration_s) break;
      publish_tick();
      if (conn.open() && !send_frame()) drop("send failed");
      next += period;
      // Take commands until the tick's deadline, then integrate the period with the latest drive.
      while (conn.open()) {
        const auto left =
            std::chrono::duration_cast<std::chrono::milliseconds>(next - std::chrono::steady_clock::now());
        if (left.count() <= 0) break;
        meridian::hw::ToHardware m;
        const auto r = conn.receive(m, static_cast<int>(left.count()));
        if (r == meridian::hwlink::ReadResult::kMessage) {
          handle(m, hw->tick());
        } else if (r == meridian::hwlink::ReadResult::kClosed) {
          drop("closed by peer");
        } else if (r == meridian::hwlink::ReadResult::kError) {
          drop(conn.error());
        }
      }
      std::this_thread::sleep_until(next);
      hw->advance();
      receiver->advance(opt.period_s);
    }
    return 0;
  }
};

SimNode::SimNode(const meridian::config::StationFile& station, const SimOptions& options)
    : impl_(std::make_unique<Impl>(station, options)) {}
SimNode::~SimNode() {
  if (impl_ && impl_->listen_fd >= 0) ::close(impl_->listen_fd);
}

int SimNode::run() {
  impl_->state->set(msg::SERVICE_STANDBY, "waiting for the gateway");
  const int rc = impl_->opt.lockstep ? impl_->run_lockstep() : impl_->run_realtime();
  impl_->state->set(msg::SERVICE_STOPPED, "stopped at tick " + std::to_string(impl_->hw->tick()));
  spdlog::info("frame-to-drive latency: {}", impl_->latency.json());
  if (!impl_->opt.stats_path.empty()) {
    std::ofstream(impl_->opt.stats_path)
        << "{\"frame_to_drive\":" << impl_->latency.json() << ",\"ticks\":" << impl_->hw->tick() << "}\n";
  }
  return rc;
}

}  // namespace meridian::sim
