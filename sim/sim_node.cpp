// Sim node: the hardware loop, one for lockstep and real time; only the wait for the drive differs.
#include "sim_node.hpp"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <deque>
#include <optional>

#include "config/text_proto.hpp"
#include "dds/ack.hpp"
#include "hwlink/link.hpp"
#include "receiver.hpp"
#include "time/loop_stats.hpp"
#include "truth/true_target.hpp"

namespace meridian::sim {

using namespace std::chrono_literals;
namespace msg = meridian::msg;
namespace topic = meridian::dds::topic;
using steady = std::chrono::steady_clock;

namespace {
/// The sim's station time (its own tick), for the ServiceState and acks it writes.
class SimTime final : public meridian::time::Clock {
 public:
  explicit SimTime(const HardwareSim*& hw, bool lockstep) : hw_(hw), lockstep_(lockstep) {}
  meridian::time::TaiNs now() const override { return hw_ ? hw_->tai() : 0; }
  bool lockstep() const override { return lockstep_; }

 private:
  const HardwareSim*& hw_;
  bool lockstep_;
};
}  // namespace

struct SimNode::Impl {
  meridian::node::Node& node;
  SimOptions opt;
  std::string antenna;
  double period_s;
  std::unique_ptr<HardwareSim> hw;
  const HardwareSim* hw_view = nullptr;
  SimTime sim_time;
  meridian::dds::Writer<msg::ClockTick> clock_writer;
  meridian::dds::Reader<msg::SimCommand> command_reader;
  // Lockstep only: the drive writers' liveliness says whether anyone will answer a frame.
  meridian::dds::Reader<msg::DriveCommand> drive_watch;
  meridian::dds::AckWriter acks;
  meridian::dds::Writer<msg::SimTruth> truth_writer;
  msg::SimTruth truth;
  std::unique_ptr<meridian::truth::TrueTarget> target;
  std::unique_ptr<ReceiverModel> receiver;
  double receiver_factor = 1.0;                        // the receiver's true sensitivity factor now
  std::unique_ptr<meridian::truth::TrueTarget> tower;  // the station's boresight source, if it has one
  double tower_noise_scale = 1.0;
  bool sky_valid = false;  // this tick's true target direction
  meridian::pointing::Direction sky_dir;
  int listen_fd = -1;
  meridian::hwlink::Connection conn;
  bool started = false;
  struct Hold {
    meridian::time::TaiNs at;
    std::uint64_t seq;
  };
  std::deque<Hold> holds;               // pending, in arrival order
  std::vector<msg::SimCommand> faults;  // scheduled, applied at their tick
  bool held = false;
  std::uint64_t clock_seq = 0;
  std::uint64_t refused = 0;
  std::uint64_t unanswered = 0;
  // Frame out -> answering drive in, on the monotonic clock: the whole station's loop latency.
  meridian::time::DurationSamples latency;
  steady::time_point frame_sent{};
  std::uint64_t frame_tick = 0;

  Impl(meridian::node::Node& n, const SimOptions& o)
      : node(n),
        opt(o),
        antenna(n.antenna()),
        period_s(1.0 / n.rate_hz()),
        sim_time(hw_view, o.lockstep),
        clock_writer(n.participant().writer<topic::Clock>()),
        command_reader(n.participant().reader<topic::SimCommand>()),
        drive_watch(n.participant().reader<topic::Drive>()),
        acks(meridian::dds::AckWriter::make<topic::SimAck, topic::SimCommand>(n.participant(), n.antenna())),
        truth_writer(n.participant().writer<topic::SimTruth>()) {
    n.use_state_clock(sim_time);
    const auto& s = n.station();
    const meridian::time::TaiNs t0 =
        o.lockstep ? meridian::time::parse_iso_utc(o.start_utc) : meridian::time::RealClock().now();
    hw = std::make_unique<HardwareSim>(s, period_s, t0);
    hw_view = hw.get();
    hw->set_initial_angles(o.initial_deg[0] * meridian::config::kDegToRad,
                           o.initial_deg[1] * meridian::config::kDegToRad);
    if (!o.truth_path.empty()) {
      meridian::scenario::TruthSpec spec;
      meridian::config::TextProtoFile file(o.truth_path, spec);
      try {
        target = std::make_unique<meridian::truth::TrueTarget>(spec, s);
      } catch (const std::exception& e) {
        throw std::runtime_error(o.truth_path + ": " + e.what());
      }
    }
    const double noise_mrad = target && target->noise_override_mrad() >= 0 ? target->noise_override_mrad()
                                                                           : s.receiver().noise_rms_mrad();
    receiver = std::make_unique<ReceiverModel>(s.receiver(), noise_mrad * 1e-3, s.receiver().seed());
    receiver_factor = s.receiver().true_sensitivity_factor();
    if (s.receiver().has_boresight()) {
      // The tower through the same true RF axis as the target (the scenario's misalignment, if any).
      meridian::scenario::TruthSpec tower_spec;
      if (!o.truth_path.empty()) {
        meridian::config::TextProtoFile file(o.truth_path, tower_spec);
        tower_spec.clear_target();
        tower_spec.mutable_truth()->clear_signal_loss();
        tower_spec.mutable_truth()->clear_time_error_s();
      }
      tower_spec.set_epoch_utc("2000-01-01T12:00:00Z");
      auto* t = tower_spec.mutable_target();
      t->set_name("boresight tower");
      t->mutable_fixed()->set_az_deg(s.receiver().boresight().az_deg());
      t->mutable_fixed()->set_el_deg(s.receiver().boresight().el_deg());
      tower = std::make_unique<meridian::truth::TrueTarget>(tower_spec, s);
      tower_noise_scale = std::pow(10.0, -s.receiver().boresight().snr_gain_db() / 20.0);
    }
    const int port = o.port > 0 ? o.port : static_cast<int>(s.hardware().port());
    listen_fd = meridian::hwlink::listen_tcp(s.hardware().host(), static_cast<std::uint16_t>(port));
    spdlog::info("meridian-sim: hardware side on {}:{}, {} at {} Hz", s.hardware().host(), port,
                 o.lockstep ? "lockstep (time master)" : "real time", 1.0 / period_s);
    started = !o.wait_start;
    n.waiter().add(command_reader);
  }

  std::uint64_t refused_clients = 0;

  ~Impl() {
    node.restore_state_clock();  // sim_time goes with this object
    if (listen_fd >= 0) ::close(listen_fd);
  }

  /// SIM_START's at_tai_ns: 0 keeps the truth's epoch; otherwise, in real time and before time runs, the
  /// truth moves there. Why it cannot, or "".
  std::string start_epoch(meridian::time::TaiNs at) {
    if (at == 0) return "";
    if (opt.lockstep)
      return "lockstep: scenario time 0 is --start-utc " + opt.start_utc + "; at_tai_ns must be 0";
    if (started) return "time runs already: scenario time 0 cannot move";
    if (!target) return "";
    try {
      target->set_epoch(at);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  }

  void poll_commands() {
    msg::SimCommand c;
    while (command_reader.take(c)) {
      if (c.antenna() != antenna) {
        acks.send(hw->tai(), c.seq(), msg::ACK_REJECTED,
                  "command for antenna '" + c.antenna() + "', this is '" + antenna + "'");
        continue;
      }
      switch (c.action()) {
        case msg::SIM_START:
          // Real time: the runner fixes scenario time 0 once the station is up, and says it here.
          if (const std::string why = start_epoch(c.at_tai_ns()); !why.empty()) {
            acks.send(hw->tai(), c.seq(), msg::ACK_REJECTED, why);
            break;
          }
          if (opt.lockstep) await_servo();
          started = true;
          acks.send(
              hw->tai(), c.seq(), msg::ACK_DONE,
              "started at tick " + std::to_string(hw->tick()) +
                  (target ? "; the truth's scenario time 0 is " + meridian::time::iso_utc(target->epoch())
                          : std::string()));
          break;
        case msg::SIM_STOP:
          acks.send(hw->tai(), c.seq(), msg::ACK_DONE, "stopping at tick " + std::to_string(hw->tick()));
          meridian::node::request_stop();
          break;
        case msg::SIM_HOLD:
          if (c.at_tai_ns() < hw->tai()) {
            acks.send(hw->tai(), c.seq(), msg::ACK_REJECTED,
                      "hold at " + meridian::time::iso_utc(c.at_tai_ns()) + " is in the past (now " +
                          meridian::time::iso_utc(hw->tai()) + ")");
          } else {
            holds.push_back({c.at_tai_ns(), c.seq()});
            acks.send(hw->tai(), c.seq(), msg::ACK_ACCEPTED,
                      "holding at " + meridian::time::iso_utc(c.at_tai_ns()));
          }
          break;
        case msg::SIM_FAULT:
          if (c.at_tai_ns() > hw->tai()) {
            faults.push_back(c);
            acks.send(hw->tai(), c.seq(), msg::ACK_ACCEPTED,
                      "fault " + c.parameter() + " scheduled at " + meridian::time::iso_utc(c.at_tai_ns()));
          } else {
            apply_fault(c);
          }
          break;
        case msg::SIM_RESUME:
          acks.send(hw->tai(), c.seq(), held ? msg::ACK_DONE : msg::ACK_REJECTED,
                    held ? "resumed at tick " + std::to_string(hw->tick()) : "not held");
          held = false;
          break;
        default:
          acks.send(hw->tai(), c.seq(), msg::ACK_REJECTED,
                    "unknown sim action " + std::to_string(static_cast<int>(c.action())));
          break;
      }
    }
  }

  /// Lockstep: time starts only once the servo's drive writer is matched here too (else the first tick
  /// would not wait for it). Waits as the lockstep waits do: the guard is a hang, and counts.
  void await_servo() {
    const auto guard =
        steady::now() + std::chrono::duration_cast<steady::duration>(
                            std::chrono::duration<double>(node.station().servo().lockstep_guard_s()));
    while (drive_watch.matched() == 0 && !meridian::node::stop_requested()) {
      if (steady::now() >= guard) {
        node.clock().count_expired();
        spdlog::error("lockstep: no servo drive matched within {:.0f} s of the start",
                      node.station().servo().lockstep_guard_s());
        return;
      }
      node.waiter().wait_for(
          10ms);  // matching wakes no WaitSet: re-checked at 100 Hz, before time starts only
    }
  }

  void apply_fault(const msg::SimCommand& c) {
    try {
      const std::optional<double> factor = c.by_value() ? std::nullopt : std::optional<double>(c.factor());
      const std::optional<double> value = c.by_value() ? std::optional<double>(c.value()) : std::nullopt;
      const std::string what = c.axis() == 0 && c.parameter() == "true_sensitivity_factor"
                                   ? receiver_fault(factor, value)
                                   : hw->inject(static_cast<int>(c.axis()), c.parameter(), factor, value);
      spdlog::warn("fault at tick {}: {}", hw->tick(), what);
      acks.send(hw->tai(), c.seq(), msg::ACK_DONE,
                "fault at tick " + std::to_string(hw->tick()) + ": " + what);
    } catch (const std::invalid_argument& e) {
      spdlog::error("fault refused: {}", e.what());
      acks.send(hw->tai(), c.seq(), msg::ACK_REJECTED, std::string("fault refused: ") + e.what());
    }
  }

  /// The receiver's true error sensitivity over the nominal: a factor of the station file's
  /// true_sensitivity_factor, or a value; (0, 100].
  std::string receiver_fault(std::optional<double> factor, std::optional<double> value) {
    if (factor.has_value() == value.has_value())
      throw std::invalid_argument("true_sensitivity_factor: give a factor or a value, not both or neither");
    const double nominal = node.station().receiver().true_sensitivity_factor();
    const double v = factor ? nominal * *factor : *value;
    if (!(std::isfinite(v) && v > 0 && v <= 100))
      throw std::invalid_argument("true_sensitivity_factor: " + std::to_string(v) + " is outside (0, 100]");
    const double was = receiver_factor;
    receiver->set_sensitivity_factor(v);
    receiver_factor = v;
    return fmt::format("receiver true_sensitivity_factor {:g} -> {:g}", was, v);
  }

  /// Scheduled faults whose time has come, in arrival order, before the tick's frame.
  void faults_due() {
    for (auto it = faults.begin(); it != faults.end();) {
      if (it->at_tai_ns() <= hw->tai()) {
        apply_fault(*it);
        it = faults.erase(it);
      } else {
        ++it;
      }
    }
  }

  /// A hold whose time has come: the sim stops before this tick.
  bool hold_due() {
    for (auto it = holds.begin(); it != holds.end(); ++it) {
      if (it->at <= hw->tai()) {
        acks.send(hw->tai(), it->seq, msg::ACK_DONE, "held at tick " + std::to_string(hw->tick()));
        spdlog::info("held at tick {} ({})", hw->tick(), meridian::time::iso_utc(hw->tai()));
        holds.erase(it);
        return true;
      }
    }
    return false;
  }

  void accept_if_idle(int timeout_ms) {
    if (conn.open()) {
      // One controller at a time: a second one is accepted only to be refused, said and counted.
      const int extra = meridian::hwlink::accept_tcp(listen_fd, 0, -1);
      if (extra >= 0) {
        ::close(extra);
        ++refused_clients;
        spdlog::warn("a second controller connected while one is served: refused ({} so far)",
                     refused_clients);
        node.state().set(msg::SERVICE_ENABLED, "hardware link up; refused " +
                                                   std::to_string(refused_clients) + " second controller(s)");
      }
      return;
    }
    const int fd = meridian::hwlink::accept_tcp(listen_fd, timeout_ms, meridian::node::stop_fd());
    if (fd < 0) return;
    conn = meridian::hwlink::Connection(fd);
    meridian::hw::FromHardware hello;
    hello.mutable_hello()->set_hardware("meridian-sim");
    hello.mutable_hello()->set_antenna(antenna);
    hello.mutable_hello()->set_period_s(period_s);
    hello.mutable_hello()->set_protocol_version(meridian::hwlink::kProtocolVersion);
    if (!conn.send(hello)) conn.close();
    spdlog::info("gateway connected at tick {}", hw->tick());
    node.state().set(msg::SERVICE_ENABLED, "hardware link up");
  }

  void drop(const std::string& why) {
    spdlog::warn("gateway link dropped at tick {}: {}", hw->tick(), why);
    conn.close();
    hw->drop_recordings();
    node.state().set(msg::SERVICE_STANDBY, "hardware link down: " + why);
  }

  void publish_truth() {
    truth.antenna(antenna);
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
    truth.drive_age_s(std::min(hw->since_valid_drive_s(), 1e9));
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
    t.antenna(antenna);
    t.tai_ns(hw->tai());
    t.seq(++clock_seq);
    t.tick(hw->tick());
    t.period_s(period_s);
    clock_writer.write(t);
  }

  // Handles one message from the gateway; true when it was the drive answering `tick`.
  bool handle(const meridian::hw::ToHardware& m, std::uint64_t tick) {
    if (m.has_burst()) {
      if (m.burst().start_tai_ns() != 0 &&
          m.burst().start_tai_ns() <
              hw->tai() - meridian::time::nanoseconds(meridian::sim::HardwareSim::kHistoryS))
        spdlog::warn("recording of {} asked from {:.3f} s ago: from the oldest kept, {:.0f} s ago",
                     m.burst().channel(), meridian::time::seconds(hw->tai() - m.burst().start_tai_ns()),
                     meridian::sim::HardwareSim::kHistoryS);
      if (auto b = hw->burst(m.burst())) {  // answered now (a refusal, or a supply's samples)
        meridian::hw::FromHardware out;
        *out.mutable_burst() = std::move(*b);
        if (!conn.send(out)) drop("send failed");
      }
      return false;
    }
    if (m.has_drive()) {
      const std::string why = hw->apply(m.drive());
      if (!why.empty()) {
        if (++refused % 100 == 1) spdlog::warn("refused drive: {} ({} so far)", why, refused);
        return false;
      }
      if (m.drive().answers_tick() == frame_tick && frame_sent.time_since_epoch().count() != 0) {
        latency.add(std::chrono::duration<double>(steady::now() - frame_sent).count());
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
    // Scenario time: lockstep's tick 0 is the epoch; real time starts ticking before it.
    const double t_s = opt.lockstep || !target ? static_cast<double>(hw->tick()) * period_s
                                               : meridian::time::seconds(hw->tai() - target->epoch());
    const double a1 = hw->axis(0).state().load_angle_rad, a2 = hw->axis(1).state().load_angle_rad;
    bool signal = target && sky_valid && sky_dir.u > 0.0 && !target->blanked(t_s);
    if (signal) target->offsets(a1, a2, sky_dir, dx, dy);
    // The boresight tower, when it is nearer the beam than the target: the receiver sees the stronger.
    double noise_scale = 1.0;
    if (tower) {
      meridian::pointing::Direction d;
      double tx = M_PI / 2, ty = M_PI / 2;
      if (tower->direction(hw->tai(), d)) tower->offsets(a1, a2, d, tx, ty);
      const double near = 2.0 * receiver->beamwidth_rad();  // beyond its main beam the tower is not seen
      if (tx * tx + ty * ty < std::min(dx * dx + dy * dy, near * near)) {
        dx = tx;
        dy = ty;
        signal = true;
        noise_scale = tower_noise_scale;
      }
    }
    const ReceiverSample rs = receiver->sample(dx, dy, signal, noise_scale);
    auto* rf = out.mutable_frame()->mutable_receiver();
    rf->set_error_x_v(rs.error_x_v);
    rf->set_error_y_v(rs.error_y_v);
    rf->set_agc_v(rs.agc_v);
    rf->set_lock(rs.lock);
    frame_tick = hw->tick();
    frame_sent = steady::now();
    return conn.send(out);
  }

  /// One message from the gateway within timeout_ms; true when it was the drive answering `k`.
  bool receive_one(std::uint64_t k, int timeout_ms) {
    meridian::hw::ToHardware m;
    const auto r = conn.receive(m, timeout_ms, meridian::node::stop_fd());
    if (r == meridian::hwlink::ReadResult::kMessage) return handle(m, k);
    if (r == meridian::hwlink::ReadResult::kClosed) drop("closed by peer");
    if (r == meridian::hwlink::ReadResult::kError) drop(conn.error());
    return false;
  }

  /// Lockstep: the drive answering tick k, waited for as long as the link is up and a drive writer lives
  /// (no wall-time bound but the guard, which counts as a hang). Nobody to drive: time goes on at the real
  /// rate, so that the hardware watchdog acts in sim time.
  void wait_drive_lockstep(std::uint64_t k) {
    auto& clock = node.clock();
    const auto guard =
        steady::now() + std::chrono::duration_cast<steady::duration>(
                            std::chrono::duration<double>(node.station().servo().lockstep_guard_s()));
    bool answered = false;
    while (!answered && conn.open() && !meridian::node::stop_requested()) {
      if (drive_watch.alive_writers() == 0) {
        clock.count_peer_lost();
        break;
      }
      if (steady::now() >= guard) {
        clock.count_expired();
        spdlog::error(
            "lockstep: no drive for tick {} from a live servo in {:.0f} s; going on without it "
            "(this run is not exact)",
            k, node.station().servo().lockstep_guard_s());
        break;
      }
      node.between_waits();
      answered = receive_one(k, 200);  // re-checks the servo's liveliness five times a second
    }
    if (!answered) {
      ++unanswered;
      meridian::node::sleep_for(
          std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(period_s)));
    }
  }

  /// Real time: drives are applied as they arrive until the tick's deadline.
  void wait_drive_realtime(std::uint64_t k, steady::time_point deadline) {
    while (conn.open() && !meridian::node::stop_requested()) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - steady::now());
      if (left.count() <= 0) break;
      receive_one(k, static_cast<int>(left.count()));
    }
    std::this_thread::sleep_until(deadline);
  }

  int run() {
    node.state().set(msg::SERVICE_STANDBY, "waiting for the gateway");
    const auto period = std::chrono::duration_cast<steady::duration>(std::chrono::duration<double>(period_s));
    auto next = steady::now();
    while (!meridian::node::stop_requested()) {
      poll_commands();
      if (!started || held) {
        // Nothing is read from the controller while time stands still, so its leaving is looked for here
        // (while time runs, the tick's receive sees it): a gateway restarted meanwhile is served, not
        // refused as a second controller while the first tick would go to the one that left.
        if (conn.open() && conn.peer_gone()) drop("closed by peer while time stood still");
        accept_if_idle(conn.open() ? 0 : 20);
        node.waiter().wait_for(20ms);  // commands wake it; the link is re-checked 50 times a second
        next = steady::now();
        continue;
      }
      accept_if_idle(0);
      // Real time: frames are stamped from when time started (a START may come long after start-up).
      if (!opt.lockstep && hw->tick() == 0) hw->set_epoch(meridian::time::RealClock().now());
      if (opt.duration_s > 0 && static_cast<double>(hw->tick()) * period_s >= opt.duration_s) break;
      if (hold_due()) {
        held = true;
        continue;
      }
      faults_due();
      const std::uint64_t k = hw->tick();
      node.stats().begin();
      publish_tick();
      if (conn.open() && !send_frame()) drop("send failed");
      node.stats().end();
      if (opt.lockstep) {
        if (conn.open()) {
          wait_drive_lockstep(k);
        } else {
          meridian::node::sleep_for(period);
        }
      } else {
        next += period;
        wait_drive_realtime(k, next);
      }
      hw->advance();
      for (auto& b : hw->take_recorded()) {  // recordings whose last sample came in this tick
        meridian::hw::FromHardware out;
        *out.mutable_burst() = std::move(b);
        if (conn.open() && !conn.send(out)) drop("send failed");
      }
      receiver->advance(period_s);
      node.stats().maybe_publish();
    }
    node.state().set(msg::SERVICE_STOPPED, "stopped at tick " + std::to_string(hw->tick()));
    spdlog::info("frame-to-drive latency: {}; ticks {}, unanswered {}", latency.json(), hw->tick(),
                 unanswered);
    node.stats().set_extra("frame_to_drive", latency.json());
    node.stats().set_extra("ticks", std::to_string(hw->tick()));
    node.stats().set_extra("unanswered", std::to_string(unanswered));
    return 0;
  }
};

SimNode::SimNode(meridian::node::Node& node, const SimOptions& options)
    : impl_(std::make_unique<Impl>(node, options)) {}
SimNode::~SimNode() = default;
int SimNode::run() { return impl_->run(); }

}  // namespace meridian::sim
