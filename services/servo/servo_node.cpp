// Servo node: readers and writers around ServoCore, one loop for lockstep and real time.
#include "servo_node.hpp"

#include <spdlog/fmt/fmt.h>
#include <spdlog/spdlog.h>

#include <array>
#include <chrono>
#include <cmath>
#include <map>

#include "dds/ack.hpp"
#include "servo_core.hpp"

namespace meridian::servo {

using namespace std::chrono_literals;
namespace msg = meridian::msg;
namespace topic = meridian::dds::topic;
namespace fields = meridian::dds::fields;
using meridian::node::Await;

static_assert(static_cast<int>(msg::MODE_STANDBY) == static_cast<int>(ServoMode::kStandby));
static_assert(static_cast<int>(msg::MODE_MANUAL_RATE) == static_cast<int>(ServoMode::kManualRate));
static_assert(static_cast<int>(msg::MODE_MANUAL_POSITION) == static_cast<int>(ServoMode::kManualPosition));
static_assert(static_cast<int>(msg::MODE_PROGRAM) == static_cast<int>(ServoMode::kProgram));
static_assert(static_cast<int>(msg::MODE_AUTOTRACK) == static_cast<int>(ServoMode::kAutotrack));
static_assert(static_cast<int>(msg::MODE_AUGMENT) == static_cast<int>(ServoMode::kAugment));
static_assert(static_cast<int>(msg::MODE_STOW) == static_cast<int>(ServoMode::kStow));
static_assert(static_cast<int>(msg::MODE_TEST) == static_cast<int>(ServoMode::kTest));
static_assert(static_cast<int>(msg::MODE_FAULT) == static_cast<int>(ServoMode::kFault));
static_assert(static_cast<int>(msg::CAUSE_AUTOTRACK_RESUMED) + 1 == static_cast<int>(Cause::kCount),
              "idl/servo.idl ServoCause and servo_core.hpp Cause must list the same causes in order");
static_assert(static_cast<int>(msg::CAUSE_SIGNAL_LOST_PROGRAM) ==
              static_cast<int>(Cause::kSignalLostProgram));

struct ServoNode::Impl {
  meridian::node::Node& node;
  std::string antenna;
  ServoCore core;
  meridian::dds::Reader<msg::Encoder> encoder_reader;
  meridian::dds::Reader<msg::ModeCommand> mode_reader;
  meridian::dds::Reader<msg::AxisCommand> pointing_reader;
  meridian::dds::Reader<msg::TrackError> track_reader;
  meridian::dds::Reader<msg::Correction> correction_reader;
  meridian::dds::Reader<msg::MonitorPace> pace_reader;
  meridian::dds::Writer<msg::DriveCommand> drive_writer;
  meridian::dds::Writer<msg::ServoStatus> status_writer;
  meridian::dds::AckWriter acks;
  meridian::node::AlarmWriter alarms;
  meridian::node::SingleInstance single;
  std::string standing_by;  // an earlier servo of this antenna drives it: this one writes no drive
  std::vector<std::string> refused_seen;
  msg::Encoder encoder{};
  bool have_encoder = false;
  // One gateway per antenna: encoder samples are taken from one writer; a second writer's are refused
  // (counted, alarmed) while the first is fresh (stale_hold_s of station time hands over).
  eprosima::fastdds::dds::InstanceHandle_t encoder_owner;
  bool have_encoder_owner = false;
  std::uint64_t foreign_encoders = 0;
  msg::AxisCommand pointing{};
  bool have_pointing = false;
  msg::TrackError track{};
  bool have_track = false;
  msg::Correction correction{};
  bool have_correction = false;
  // Lockstep: the monitor's pace (its newest judged frame and mode command) and the newest command seq
  // taken from each participant, by GUID prefix. Waited for on a waiter of its own (the pace and the
  // commands), so that the main loop is not woken by a pace it does not wait for.
  meridian::node::Waiter pace_waiter;
  msg::MonitorPace pace{};
  eprosima::fastdds::dds::InstanceHandle_t pace_writer;
  bool have_pace = false;
  std::map<std::array<unsigned char, 12>, std::uint64_t> command_seq_from;
  meridian::time::TaiNs answered_tai = 0;  // the stamp of the frame the last iteration answered
  msg::DriveCommand drive{};
  msg::ServoStatus status{};
  double jitter_max_s = 0.0;
  ServoMode last_mode = ServoMode::kStandby;
  Cause last_cause = Cause::kStartup;

  Impl(meridian::node::Node& n, const ServoNodeOptions& o)
      : node(n),
        antenna(n.antenna()),
        core([&] {
          auto p = ServoParams::from_station(n.station(), n.rate_hz());
          if (o.feed_forward >= 0) p.rate_feed_forward = p.accel_feed_forward = o.feed_forward == 1;
          return p;
        }()),
        encoder_reader(n.participant().reader<topic::Encoder>()),
        mode_reader(n.participant().reader<topic::ServoMode>()),
        pointing_reader(n.participant().reader<topic::PointingCommand>()),
        track_reader(n.participant().reader<topic::TrackError>()),
        correction_reader(n.participant().reader<topic::Correction>()),
        pace_reader(n.participant().reader<topic::MonitorPace>()),
        drive_writer(n.participant().writer<topic::Drive>()),
        status_writer(n.participant().writer<topic::ServoStatus>()),
        acks(meridian::dds::AckWriter::make<topic::ServoAck, topic::ServoMode>(n.participant(), n.antenna())),
        alarms(n.participant(), n.antenna(), "meridian-servo"),
        single(n.participant(), n.state()) {
    n.waiter()
        .add(encoder_reader)
        .add(mode_reader)
        .add(pointing_reader)
        .add(track_reader)
        .add(correction_reader);
    pace_waiter.add(pace_reader).add(mode_reader);
    drive.antenna(antenna);
    status.antenna(antenna);
  }

  meridian::time::TaiNs now() const { return node.clock().now(); }

  void ack(std::uint64_t command_seq, msg::AckStatus st, const std::string& reason) {
    acks.send(now(), command_seq, st, reason);
  }

  /// Why a mode command was refused, naming the value that was wrong where one was.
  std::string refusal(const ModeRequest& r, Cause why) const {
    const auto& p = core.params();
    std::string detail;
    for (std::size_t i = 0; i < 2 && detail.empty(); ++i) {
      const std::string field = "value[" + std::to_string(i) + "]";
      switch (why) {
        case Cause::kNonFiniteValue:
          detail = fields::not_finite(field.c_str(), r.value[i]);
          break;
        case Cause::kOutsideLimits:
          detail =
              fields::outside(field.c_str(), r.value[i], p.limits[i].min_rad, p.limits[i].max_rad, "rad");
          break;
        case Cause::kRateAboveLimit:
          detail = fields::outside(field.c_str(), r.value[i], -p.manual_rate_limit_rad_s,
                                   p.manual_rate_limit_rad_s, "rad/s");
          break;
        case Cause::kBrakeTestDriveTooLarge:
          if (std::abs(r.value[i]) > p.drive_limit_ma)
            detail = fields::outside(field.c_str(), r.value[i], -p.drive_limit_ma, p.drive_limit_ma, "mA");
          break;
        default:
          break;
      }
    }
    return detail.empty() ? std::string(cause_text(why)) : detail + ": " + cause_text(why);
  }

  static std::array<unsigned char, 12> participant_of(const eprosima::fastdds::dds::InstanceHandle_t& h) {
    std::array<unsigned char, 12> p{};
    for (std::size_t i = 0; i < p.size(); ++i) p[i] = h.value[i];
    return p;
  }

  void take_commands() {
    msg::ModeCommand c;
    eprosima::fastdds::dds::InstanceHandle_t writer;
    while (mode_reader.take(c, writer)) {
      auto& newest = command_seq_from[participant_of(writer)];
      newest = std::max(newest, c.seq());
      if (!standing_by.empty()) {
        spdlog::warn("command {} from '{}' ignored: standing by for {}", c.seq(), c.source(), standing_by);
        continue;  // the servo that drives answers it
      }
      if (c.antenna() != antenna) {
        ack(c.seq(), msg::ACK_REJECTED,
            "command for antenna " + fields::quoted(c.antenna()) + ", this servo drives '" + antenna + "'");
        continue;
      }
      if (const auto why = fields::too_long("source", c.source()); !why.empty()) {
        ack(c.seq(), msg::ACK_REJECTED, why);
        continue;
      }
      if (c.fault_reset()) {
        spdlog::info("command {} from '{}': reset FAULT", c.seq(), c.source());
        if (const auto why = core.reset_fault(c.seq())) {
          ack(c.seq(), msg::ACK_REJECTED, cause_text(*why));
        } else {
          ack(c.seq(), msg::ACK_ACCEPTED, "reset asked: next tick, if the cause is gone");
        }
        continue;
      }
      const auto m = static_cast<int>(c.mode());
      spdlog::info(
          "command {} from '{}': {}{}", c.seq(), c.source(),
          m >= 0 && m <= static_cast<int>(ServoMode::kFault) ? mode_name(static_cast<ServoMode>(m)) : "?",
          c.at_tai_ns() ? " at " + meridian::time::iso_utc(c.at_tai_ns()) : std::string());
      if (m < 0 || m > static_cast<int>(ServoMode::kFault)) {
        ack(c.seq(), msg::ACK_REJECTED, "mode " + std::to_string(m) + " is not a servo mode");
        continue;
      }
      ModeRequest r;
      r.mode = static_cast<ServoMode>(m);
      r.value = {c.value()[0], c.value()[1]};
      r.brake_test = c.brake_test();
      if (const auto why = core.request(r, c.at_tai_ns(), c.seq())) {
        ack(c.seq(), msg::ACK_REJECTED, refusal(r, *why));
      } else {
        ack(c.seq(), msg::ACK_ACCEPTED,
            c.at_tai_ns() ? "scheduled at " + meridian::time::iso_utc(c.at_tai_ns()) : "accepted");
      }
    }
  }

  void take_encoders() {
    msg::Encoder e;
    eprosima::fastdds::dds::InstanceHandle_t writer;
    while (encoder_reader.take(e, writer)) {
      if (e.antenna() != antenna) continue;
      const bool owner_stale =
          have_encoder && meridian::time::seconds(e.tai_ns() - encoder.tai_ns()) > core.params().stale_hold_s;
      if (!have_encoder_owner || (writer != encoder_owner && owner_stale)) {
        if (have_encoder_owner) spdlog::warn("encoder now from another writer: the previous one went stale");
        encoder_owner = writer;
        have_encoder_owner = true;
      }
      if (writer != encoder_owner) {
        if (foreign_encoders++ == 0) {
          const std::string why = "encoder samples of antenna '" + antenna +
                                  "' from a second writer refused: one gateway per antenna";
          spdlog::error("{}", why);
          alarms.raise("servo.second_encoder", msg::SEVERITY_SERIOUS, why, now());
        }
        continue;
      }
      // The newest by its stamp (a repeat sent to a late reader is never newer).
      if (have_encoder && e.tai_ns() < encoder.tai_ns()) continue;
      encoder = e;
      have_encoder = true;
    }
  }

  /// One servo per antenna: of two, the later stands by (writes no drive, says why) until the other
  /// is gone.
  bool stand_by() {
    const auto v = single.check();
    for (const auto& who : v.refused) {
      if (std::find(refused_seen.begin(), refused_seen.end(), who) != refused_seen.end()) continue;
      refused_seen.push_back(who);
      spdlog::warn("a second servo for antenna '{}' ({}) was told to stand by: this one drives", antenna,
                   who);
    }
    if (!v.yield_to.empty()) {
      if (standing_by != v.yield_to) {
        standing_by = v.yield_to;
        const std::string why = "another servo drives antenna '" + antenna + "' (" + v.yield_to +
                                "): this one stands by and writes no drive";
        spdlog::error("{}", why);
        alarms.raise("servo.duplicate", msg::SEVERITY_SERIOUS, why, now());
        // Its last status and drive are not the antenna's: never sent again to a late reader.
        node.participant().forget_last_samples();
      }
      return true;
    }
    if (!standing_by.empty()) {
      spdlog::info("the servo this one stood by for ({}) is gone: taking over in STANDBY", standing_by);
      alarms.clear("servo.duplicate", "the other servo is gone; this one drives", now());
      standing_by.clear();
    }
    return false;
  }

  // The pointing command, track error and augment correction (the newest of each).
  void take_inputs() {
    take_encoders();
    msg::AxisCommand c;
    while (pointing_reader.take(c)) {
      if (c.antenna() != antenna || (have_pointing && c.tai_ns() < pointing.tai_ns())) continue;
      pointing = c;
      have_pointing = true;
    }
    msg::TrackError t;
    while (track_reader.take(t)) {
      if (t.antenna() != antenna || (have_track && t.tai_ns() < track.tai_ns())) continue;
      track = t;
      have_track = true;
    }
    msg::Correction k;
    while (correction_reader.take(k)) {
      if (k.antenna() != antenna || (have_correction && k.tai_ns() < correction.tai_ns())) continue;
      correction = k;
      have_correction = true;
    }
  }

  ServoInput input() const {
    ServoInput in;
    in.now = now();
    in.encoder_tai = have_encoder ? encoder.tai_ns() : 0;
    if (have_pointing) {
      in.program.tai = pointing.tai_ns();
      in.program.valid = pointing.valid();
      for (std::size_t i = 0; i < 2; ++i) {
        in.program.position_rad[i] = pointing.axis()[i].position_rad();
        in.program.velocity_rad_s[i] = pointing.axis()[i].velocity_rad_s();
        in.program.accel_rad_s2[i] = pointing.axis()[i].accel_rad_s2();
      }
    }
    if (have_track) {
      in.track.tai = track.tai_ns();
      in.track.valid = track.valid();
      in.track.error_rad = {track.error_rad()[0], track.error_rad()[1]};
    }
    if (have_correction) {
      in.correction.tai = correction.tai_ns();
      in.correction.valid = correction.valid();
      in.correction.correction_rad = {correction.correction_rad()[0], correction.correction_rad()[1]};
      in.correction.rate_rad_s = {correction.rate_rad_s()[0], correction.rate_rad_s()[1]};
    }
    for (std::size_t i = 0; i < 2; ++i) {
      const auto& a = encoder.axis()[i];
      in.axis[i] = AxisInput{a.angle_rad(), a.tach_v(), a.limit_pos(), a.limit_neg(), a.available()};
    }
    in.watchdog_tripped = have_encoder && encoder.watchdog_tripped();
    in.interlock_open = have_encoder && encoder.interlock_open();
    return in;
  }

  /// Alarms for what the servo decided on its own: FAULT (critical, until reset) and a braking for a
  /// stale or invalid input (serious, with the measured age and the loop's jitter, until the input is
  /// good again).
  void announce(const ServoInput& in, const ServoOutput& out, const std::string& reason, double jitter_s) {
    const auto t = now();
    if (cause_faults(out.cause)) alarms.raise("servo.fault", msg::SEVERITY_CRITICAL, reason, t);
    if (out.cause == Cause::kFaultReset) alarms.clear("servo.fault", "FAULT reset by the operator", t);
    auto age_s = [&](meridian::time::TaiNs stamp) {
      return stamp == 0 ? std::string("never received")
                        : fmt::format("{:.3f} s old", meridian::time::seconds(t - stamp));
    };
    const std::string timing = fmt::format("loop jitter {:.1f} ms (max {:.1f} ms), {} overruns",
                                           jitter_s * 1e3, jitter_max_s * 1e3, node.clock().overruns());
    switch (out.cause) {
      case Cause::kEncoderStaleBraked:
      case Cause::kEncoderInvalidBraked:
        alarms.raise("servo.input_brake", msg::SEVERITY_SERIOUS,
                     fmt::format("{}: encoder {}; {}", reason, age_s(in.encoder_tai), timing), t);
        break;
      case Cause::kPointingStaleBraked:
        alarms.raise("servo.input_brake", msg::SEVERITY_SERIOUS,
                     fmt::format("{}: pointing command {}; {}", reason, age_s(in.program.tai), timing), t);
        break;
      default:
        if (active_mode(out.mode)) alarms.clear("servo.input_brake", "inputs good: " + reason, t);
        break;
    }
  }

  static bool active_mode(ServoMode m) { return m != ServoMode::kStandby && m != ServoMode::kFault; }

  /// Lockstep: the inputs of tick k from every matched writer, waited for as long as each writer lives.
  void await_inputs(const meridian::node::Tick& tk) {
    auto& clock = node.clock();
    auto& w = node.waiter();
    const auto never = std::chrono::steady_clock::time_point::max();
    // (The frame of tick k carries t_k; an "unavailable" sample the gateway repeats carries an older
    // stamp.)
    const auto enc = clock.await(
        w, [&] { take_inputs(); },
        [&] { return have_encoder && encoder.tick() >= tk.k && encoder.tai_ns() >= tk.tai; },
        [&] { return encoder_reader.alive_writers() > 0; }, never);
    bool late = enc != Await::kReady;
    // A matched pointing, autotrack or augment service answers every tick too: its sample of tick k is
    // waited for, so that the modes that use it follow the same input in every run.
    auto input = [&](const auto& reader, const auto& have, const auto& sample) {
      if (late || reader.matched() == 0) return;
      const auto r = clock.await(
          w, [&] { take_inputs(); }, [&] { return have && sample.tick() >= tk.k; },
          [&] { return reader.alive_writers() > 0; }, never);
      late = late || r == Await::kNewerTick || r == Await::kExpired || r == Await::kStop;
    };
    input(pointing_reader, have_pointing, pointing);
    input(track_reader, have_track, track);
    input(correction_reader, have_correction, correction);
    if (!late) late = !await_pace();
    if (late) node.stats().late_input();
  }

  void take_pace() {
    msg::MonitorPace p;
    eprosima::fastdds::dds::InstanceHandle_t writer;
    while (pace_reader.take(p, writer)) {
      if (p.antenna() != antenna) continue;
      pace = p;
      pace_writer = writer;
      have_pace = true;
    }
  }

  /// Lockstep, while the monitor's pace is active: its pace of the frame the last tick answered, and every
  /// mode command it wrote before that pace, so that an ask or a safety action it decided on frame k-1
  /// takes effect at tick k in every run. A monitor that died is not waited for (its pace is forgotten
  /// until it writes again); false only when the wait was cut short otherwise (the guard, a newer tick).
  bool await_pace() {
    if (pace_reader.matched() == 0) return true;
    take_pace();
    if (!have_pace || !pace.active()) return true;
    auto paced = [&] {
      if (!pace.active()) return true;
      const auto it = command_seq_from.find(participant_of(pace_writer));
      const std::uint64_t taken = it == command_seq_from.end() ? 0 : it->second;
      return pace.tai_ns() >= answered_tai && taken >= pace.command_seq();
    };
    const auto r = node.clock().await(
        pace_waiter,
        [&] {
          take_commands();
          take_pace();
        },
        paced, [&] { return pace_reader.alive_writers() > 0; }, std::chrono::steady_clock::time_point::max());
    if (r == Await::kReady) return true;
    have_pace = false;
    return r == Await::kPeerGone;
  }

  void iterate(std::uint64_t tick) {
    node.stats().begin();
    take_commands();
    take_inputs();
    const bool yielded = stand_by();
    const ServoInput in = input();
    const ServoOutput out = core.step(in);
    if (yielded) {
      // Standing by: the core follows the encoder in STANDBY; nothing is written but the state.
      node.state().set(msg::SERVICE_FAULT,
                       "standing by: another servo drives antenna '" + antenna + "' (" + standing_by + ")");
      node.stats().end();
      return;
    }
    for (std::size_t i = 0; i < out.outcome_count; ++i) {
      const auto& o = out.outcomes[i];
      const char* asked = mode_name(o.mode);
      switch (o.kind) {
        case ServoOutput::Outcome::kDone:
          ack(o.id, msg::ACK_DONE, std::string("in effect: ") + mode_name(out.mode));
          spdlog::info("command {} ({}) in effect: {}", o.id, asked, mode_name(out.mode));
          break;
        case ServoOutput::Outcome::kSuperseded:
          ack(o.id, msg::ACK_SUPERSEDED, cause_text(o.cause));
          spdlog::info("command {} ({}) superseded in the same tick", o.id, asked);
          break;
        case ServoOutput::Outcome::kRefused:
          ack(o.id, msg::ACK_REJECTED, cause_text(o.cause));
          spdlog::info("command {} ({}) refused when due: {}", o.id, asked, cause_text(o.cause));
          break;
      }
    }
    drive.tai_ns(now());
    drive.seq(drive.seq() + 1);
    drive.tick(tick);
    // A non-finite drive on either axis sets the brakes of both: the pair goes safe together.
    const bool finite = std::isfinite(out.axis[0].valve_ma) && std::isfinite(out.axis[1].valve_ma);
    for (std::size_t i = 0; i < 2; ++i) {
      drive.valve_ma()[i] = finite ? out.axis[i].valve_ma : 0.0;
      drive.brake_release()[i] = finite && out.axis[i].brake_release;
      drive.enable()[i] = finite && out.axis[i].enable;
    }
    drive_writer.write(drive);  // a refused write is counted in the loop statistics and logged
    if (have_encoder) answered_tai = encoder.tai_ns();

    const auto& clock = node.clock();
    const double measured = clock.lockstep() ? clock.period_s() : clock.last_interval_s();
    const double jitter = clock.last_jitter_s();
    jitter_max_s = std::max(jitter_max_s, jitter);
    status.tai_ns(now());
    status.seq(status.seq() + 1);
    status.tick(tick);
    status.mode(static_cast<msg::ServoMode>(static_cast<int>(out.mode)));
    for (std::size_t i = 0; i < 2; ++i) {
      auto& s = status.axis()[i];
      const auto& o = out.axis[i];
      s.command_rad(o.command_rad);
      s.angle_rad(encoder.axis()[i].angle_rad());
      s.error_rad(o.error_rad);
      s.rate_command_rad_s(o.velocity_rad_s);
      s.drive_ma(drive.valve_ma()[i]);
      s.saturated(o.saturated);
      s.limited(o.limited);
      s.brake_engaged(!drive.brake_release()[i]);
    }
    status.period_s(measured);
    status.jitter_s(jitter);
    status.jitter_max_s(jitter_max_s);
    status.overruns(clock.overruns());
    status.late_inputs(node.stats().late_inputs());
    status.cause(static_cast<msg::ServoCause>(static_cast<int>(out.cause)));
    status.fault_axis(static_cast<std::int16_t>(out.fault_axis + 1));
    const std::string reason = out.fault_axis >= 0 ? std::string(cause_text(out.cause)) + " (axis " +
                                                         std::to_string(out.fault_axis + 1) + ")"
                                                   : std::string(cause_text(out.cause));
    status.reason(reason);
    status_writer.write(status);
    node.stats().end();
    if (out.mode != last_mode || out.cause != last_cause || !finite) {
      spdlog::info("servo mode {} ({})", mode_name(out.mode), reason);
      announce(in, out, reason, jitter);
      last_mode = out.mode;
      last_cause = out.cause;
    }
    node.state().set(out.mode == ServoMode::kStandby ? msg::SERVICE_STANDBY
                     : out.mode == ServoMode::kFault ? msg::SERVICE_FAULT
                                                     : msg::SERVICE_ENABLED,
                     std::string(mode_name(out.mode)) + ": " + reason);
    node.stats().maybe_publish();
  }

  int run() {
    auto& clock = node.clock();
    // Ready only when the loop's paths are matched (encoder in, drive out, and the clock in lockstep), so
    // that a scenario's tick 0 is not lost to discovery. Bounded: without a gateway the servo still runs,
    // holding STANDBY with the reason.
    node.state().set(msg::SERVICE_STARTING, "waiting for the encoder, drive and clock paths to match");
    auto matched = [&] {
      return encoder_reader.matched() > 0 && drive_writer.matched() > 0 &&
             (!clock.lockstep() || node.clock_writers() > 0);
    };
    // Another servo of this antenna already running is known before any drive is written.
    single.settle();
    const auto until = std::chrono::steady_clock::now() + 10s;
    while (!matched() && std::chrono::steady_clock::now() < until && !meridian::node::stop_requested())
      node.waiter().wait_for(20ms);  // matching wakes no WaitSet: re-checked at 50 Hz during start-up only
    node.state().set(msg::SERVICE_STANDBY,
                     matched() ? "STANDBY: start-up" : "STANDBY: no gateway matched yet");
    // Real time: each iteration answers the newest hardware frame as soon as its encoder arrives; a
    // fallback 1.25 periods after the previous iteration stands behind it, so that with no input the loop
    // still runs (and the stale-input rules act) at the servo rate.
    clock.set_fallback(1.25);
    std::uint64_t last_answered = UINT64_MAX;
    meridian::node::Tick tk;
    // Every reader on the waiter is drained on each wake (a reader left with data would wake it again).
    auto on_wake = [&] {
      take_commands();  // commands scheduled before time starts are acknowledged at once
      take_inputs();
      return !clock.lockstep() && have_encoder && encoder.tick() != last_answered;
    };
    while (clock.next(tk, node.waiter(), on_wake)) {
      std::uint64_t tick = tk.k;
      if (clock.lockstep()) {
        await_inputs(tk);
      } else {
        take_encoders();
        if (!have_encoder || encoder.tick() == last_answered) node.stats().late_input();
        if (have_encoder) tick = encoder.tick();
        last_answered = have_encoder ? encoder.tick() : last_answered;
      }
      iterate(tick);
    }
    return 0;
  }
};

ServoNode::ServoNode(meridian::node::Node& node, const ServoNodeOptions& options)
    : impl_(std::make_unique<Impl>(node, options)) {}
ServoNode::~ServoNode() = default;
int ServoNode::run() { return impl_->run(); }

}  // namespace meridian::servo
