// Servo node: readers and writers around ServoCore.
#include "servo_node.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <optional>
#include <thread>

#include "clockPubSubTypes.h"
#include "commonPubSubTypes.h"
#include "dds/service.hpp"
#include "hardwarePubSubTypes.h"
#include "pointingPubSubTypes.h"
#include "servoPubSubTypes.h"
#include "servo_core.hpp"
#include "time/clock.hpp"
#include "time/loop_stats.hpp"
#include "trackPubSubTypes.h"

#include <fstream>

namespace meridian::servo {

using namespace std::chrono_literals;
namespace msg = meridian::msg;
namespace topic = meridian::dds::topic;
using meridian::dds::QosClass;

static_assert(static_cast<int>(msg::MODE_STANDBY) == static_cast<int>(ServoMode::kStandby));
static_assert(static_cast<int>(msg::MODE_MANUAL_RATE) == static_cast<int>(ServoMode::kManualRate));
static_assert(static_cast<int>(msg::MODE_MANUAL_POSITION) == static_cast<int>(ServoMode::kManualPosition));
static_assert(static_cast<int>(msg::MODE_PROGRAM) == static_cast<int>(ServoMode::kProgram));
static_assert(static_cast<int>(msg::MODE_AUTOTRACK) == static_cast<int>(ServoMode::kAutotrack));
static_assert(static_cast<int>(msg::MODE_AUGMENT) == static_cast<int>(ServoMode::kAugment));
static_assert(static_cast<int>(msg::MODE_STOW) == static_cast<int>(ServoMode::kStow));
static_assert(static_cast<int>(msg::MODE_TEST) == static_cast<int>(ServoMode::kTest));
static_assert(static_cast<int>(msg::MODE_FAULT) == static_cast<int>(ServoMode::kFault));

struct ServoNode::Impl {
  const meridian::config::StationFile& station;
  ServoNodeOptions opt;
  std::string antenna;
  meridian::time::RealClock real_clock;
  meridian::time::TaiNs sim_now = 0;
  ServoCore core;
  meridian::dds::Participant participant;
  meridian::dds::Reader<msg::Encoder> encoder_reader;
  meridian::dds::Reader<msg::ModeCommand> mode_reader;
  meridian::dds::Reader<msg::ClockTick> clock_reader;
  meridian::dds::Reader<msg::AxisCommand> pointing_reader;
  meridian::dds::Reader<msg::TrackError> track_reader;
  meridian::dds::Reader<msg::Correction> correction_reader;
  meridian::dds::Writer<msg::DriveCommand> drive_writer;
  meridian::dds::Writer<msg::ServoStatus> status_writer;
  meridian::dds::AckWriter acks;
  std::unique_ptr<meridian::dds::ServiceStateWriter> state;
  msg::Encoder encoder{};
  bool have_encoder = false;
  msg::AxisCommand pointing{};
  bool have_pointing = false;
  msg::TrackError track{};
  bool have_track = false;
  msg::Correction correction{};
  bool have_correction = false;
  msg::DriveCommand drive{};
  msg::ServoStatus status{};
  std::uint64_t last_tick = 0;
  bool have_tick = false;
  std::optional<msg::ClockTick> pending_tick;
  // Loop statistics.
  std::chrono::steady_clock::time_point last_iteration{};
  double jitter_max_s = 0.0;
  std::uint64_t overruns = 0;
  std::uint64_t late_inputs = 0;
  ServoMode last_mode = ServoMode::kStandby;
  meridian::time::DurationSamples jitter_samples;
  meridian::time::DurationSamples compute_samples;  // encoder taken -> drive written

  Impl(const meridian::config::StationFile& s, const ServoNodeOptions& o)
      : station(s),
        opt(o),
        antenna(s.station.name()),
        core([&] {
          auto p = ServoParams::from_station(s.station, o.rate_hz);
          if (o.feed_forward >= 0) p.rate_feed_forward = p.accel_feed_forward = o.feed_forward == 1;
          return p;
        }()),
        participant(s.profiles_path, o.domain, "meridian-servo"),
        encoder_reader(participant.reader<msg::EncoderPubSubType>(topic::kEncoder, QosClass::kControl)),
        mode_reader(participant.reader<msg::ModeCommandPubSubType>(topic::kServoMode, QosClass::kCommand)),
        clock_reader(participant.reader<msg::ClockTickPubSubType>(topic::kClock, QosClass::kControl)),
        pointing_reader(
            participant.reader<msg::AxisCommandPubSubType>(topic::kPointingCommand, QosClass::kControl)),
        track_reader(participant.reader<msg::TrackErrorPubSubType>(topic::kTrackError, QosClass::kControl)),
        correction_reader(
            participant.reader<msg::CorrectionPubSubType>(topic::kCorrection, QosClass::kControl)),
        drive_writer(participant.writer<msg::DriveCommandPubSubType>(topic::kDrive, QosClass::kControl)),
        status_writer(
            participant.writer<msg::ServoStatusPubSubType>(topic::kServoStatus, QosClass::kTelemetry)),
        acks(participant, topic::kServoAck, s.station.name(), topic::kServoMode) {
    state = std::make_unique<meridian::dds::ServiceStateWriter>(participant, antenna, "meridian-servo",
                                                                real_clock);
    drive.antenna(antenna);
    status.antenna(antenna);
  }

  meridian::time::TaiNs now() const { return opt.lockstep ? sim_now : real_clock.now(); }

  void ack(std::uint64_t command_seq, msg::AckStatus st, const std::string& reason) {
    acks.send(now(), command_seq, st, reason);
  }

  void take_commands() {
    msg::ModeCommand c;
    while (mode_reader.take(c)) {
      if (c.antenna() != antenna) {
        ack(c.seq(), msg::ACK_REJECTED,
            "command for antenna '" + c.antenna() + "', this servo drives '" + antenna + "'");
        continue;
      }
      ModeRequest r;
      r.mode = static_cast<ServoMode>(static_cast<int>(c.mode()));
      r.value = {c.value()[0], c.value()[1]};
      const char* why = core.request(r, c.at_tai_ns(), c.seq());
      if (why) {
        ack(c.seq(), msg::ACK_REJECTED, why);
      } else {
        ack(c.seq(), msg::ACK_ACCEPTED,
            c.at_tai_ns() ? "scheduled at " + meridian::time::iso_utc(c.at_tai_ns()) : "accepted");
      }
    }
  }

  void take_encoders() {
    msg::Encoder e;
    while (encoder_reader.take(e)) {
      if (e.antenna() != antenna) continue;
      encoder = e;
      have_encoder = true;
    }
  }

  // The pointing command, track error and augment correction (the newest of each).
  void take_inputs() {
    msg::AxisCommand c;
    while (pointing_reader.take(c)) {
      if (c.antenna() != antenna) continue;
      pointing = c;
      have_pointing = true;
    }
    msg::TrackError t;
    while (track_reader.take(t)) {
      if (t.antenna() != antenna) continue;
      track = t;
      have_track = true;
    }
    msg::Correction k;
    while (correction_reader.take(k)) {
      if (k.antenna() != antenna) continue;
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
    return in;
  }

  void iterate(std::uint64_t tick, double period_s) {
    const auto started = std::chrono::steady_clock::now();
    take_commands();
    take_inputs();
    const ServoOutput out = core.step(input());
    for (std::size_t i = 0; i < out.applied_count; ++i)
      ack(out.applied[i], msg::ACK_DONE, std::string("in effect: ") + mode_name(out.mode));
    for (std::size_t i = 0; i < out.refused_count; ++i) ack(out.refused[i], msg::ACK_REJECTED, out.reason);
    drive.tai_ns(now());
    drive.seq(drive.seq() + 1);
    drive.tick(tick);
    bool finite = true;
    for (std::size_t i = 0; i < 2; ++i) {
      finite = finite && std::isfinite(out.axis[i].valve_ma);
      drive.valve_ma()[i] = std::isfinite(out.axis[i].valve_ma) ? out.axis[i].valve_ma : 0.0;
      drive.brake_release()[i] = finite && out.axis[i].brake_release;
      drive.enable()[i] = finite && out.axis[i].enable;
    }
    drive_writer.write(drive);
    compute_samples.add(std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count());

    const auto t = std::chrono::steady_clock::now();
    double measured = period_s;
    if (last_iteration.time_since_epoch().count() != 0 && !opt.lockstep) {
      measured = std::chrono::duration<double>(t - last_iteration).count();
    }
    last_iteration = t;
    const double jitter = std::abs(measured - period_s);
    jitter_max_s = std::max(jitter_max_s, jitter);
    if (!opt.lockstep) jitter_samples.add(jitter);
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
    status.overruns(overruns);
    status.late_inputs(late_inputs);
    status.reason(out.reason);
    status_writer.write(status);
    if (out.mode != last_mode || !finite) {
      spdlog::info("servo mode {} ({})", mode_name(out.mode), out.reason);
      last_mode = out.mode;
    }
    state->set(out.mode == ServoMode::kStandby ? msg::SERVICE_STANDBY : msg::SERVICE_ENABLED,
               std::string(mode_name(out.mode)) + ": " + out.reason);
  }

  int run_lockstep() {
    const auto wait = std::chrono::duration<double>(station.station.servo().lockstep_wait_s());
    const double period = core.params().period_s;
    while (!meridian::dds::stop_requested()) {
      // Next clock tick from the sim (one seen while waiting for the last tick's encoder comes first).
      msg::ClockTick tk;
      bool got = false;
      if (pending_tick) {
        tk = *pending_tick;
        pending_tick.reset();
        got = true;
      }
      while (!got && clock_reader.take(tk)) {
        if (tk.antenna() == antenna && (!have_tick || tk.tick() > last_tick)) got = true;
      }
      if (!got) {
        take_commands();  // commands scheduled before time starts are acknowledged at once
        clock_reader.wait(20ms);
        continue;
      }
      // Skip to the newest tick when we fell behind (gateway gone, sim free-running).
      msg::ClockTick newer;
      while (clock_reader.take(newer)) {
        if (newer.antenna() == antenna && newer.tick() > tk.tick()) tk = newer;
      }
      have_tick = true;
      last_tick = tk.tick();
      sim_now = tk.tai_ns();
      // Wait, bounded, for the encoder of this tick; give up early only when a newer tick arrives (a
      // repeated sample of this one is not a reason to answer without the encoder).
      const auto deadline = std::chrono::steady_clock::now() + wait;
      take_encoders();
      // (The frame of tick k carries t_k; an "unavailable" sample the gateway repeats carries an older
      // stamp.)
      // A matched pointing service answers every tick too: its command of tick k is waited for, so that
      // PROGRAM follows the same command in every run.
      take_inputs();
      auto fresh = [&] {
        const bool enc = have_encoder && encoder.tick() >= tk.tick() && encoder.tai_ns() >= tk.tai_ns();
        const bool pt = pointing_reader.matched() == 0 || (have_pointing && pointing.tick() >= tk.tick());
        const bool tr = track_reader.matched() == 0 || (have_track && track.tick() >= tk.tick());
        const bool co =
            correction_reader.matched() == 0 || (have_correction && correction.tick() >= tk.tick());
        return enc && pt && tr && co;
      };
      while (!fresh() && std::chrono::steady_clock::now() < deadline && !meridian::dds::stop_requested()) {
        encoder_reader.wait(1ms);
        take_encoders();
        take_inputs();
        msg::ClockTick next;
        while (clock_reader.take(next)) {
          if (next.antenna() == antenna && next.tick() > tk.tick()) pending_tick = next;
        }
        if (pending_tick) break;
      }
      if (!fresh()) ++late_inputs;
      iterate(tk.tick(), period);
    }
    return 0;
  }

  int run_realtime() {
    // Each iteration answers the newest hardware frame as soon as its encoder sample arrives; an absolute
    // deadline one period and a quarter after the last iteration stands behind it, so that with no input
    // the loop still runs (and the stale-input rules act) at the servo rate. Waiting is on the reader,
    // never in a DDS callback.
    const double period = core.params().period_s;
    const auto step = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(period));
    const auto grace = step + step / 4;
    auto deadline = std::chrono::steady_clock::now() + step;
    std::uint64_t tick = 0, last_answered = UINT64_MAX;
    while (!meridian::dds::stop_requested()) {
      bool fresh = false;
      while (!fresh && !meridian::dds::stop_requested()) {
        const auto now = std::chrono::steady_clock::now();
        if (now >= deadline) break;
        encoder_reader.wait(std::min<std::chrono::steady_clock::duration>(deadline - now, 10ms));
        take_encoders();
        fresh = have_encoder && encoder.tick() != last_answered;
      }
      if (!fresh) {
        ++late_inputs;
        if (have_encoder && std::chrono::steady_clock::now() > deadline + step) {
          ++overruns;  // a whole period beyond the fallback deadline: the loop itself was late
          if (overruns % 100 == 1) spdlog::warn("servo overran its deadline ({} so far)", overruns);
        }
      }
      last_answered = have_encoder ? encoder.tick() : last_answered;
      iterate(have_encoder ? encoder.tick() : tick, period);
      ++tick;
      deadline = std::chrono::steady_clock::now() + grace;
    }
    return 0;
  }
};

ServoNode::ServoNode(const meridian::config::StationFile& station, const ServoNodeOptions& options)
    : impl_(std::make_unique<Impl>(station, options)) {}
ServoNode::~ServoNode() = default;

int ServoNode::run() {
  // Ready only when the loop's paths are matched (encoder in, drive out, and the clock in lockstep), so
  // that a scenario's tick 0 is not lost to discovery. Bounded: without a gateway the servo still runs,
  // holding STANDBY with the reason.
  impl_->state->set(msg::SERVICE_STARTING, "waiting for the encoder, drive and clock paths to match");
  const auto until = std::chrono::steady_clock::now() + 10s;
  auto matched = [&] {
    return impl_->encoder_reader.matched() > 0 && impl_->drive_writer.matched() > 0 &&
           (!impl_->opt.lockstep || impl_->clock_reader.matched() > 0);
  };
  while (!matched() && std::chrono::steady_clock::now() < until && !meridian::dds::stop_requested())
    std::this_thread::sleep_for(10ms);
  impl_->state->set(msg::SERVICE_STANDBY,
                    matched() ? "STANDBY: start-up" : "STANDBY: no gateway matched yet");
  const int rc = impl_->opt.lockstep ? impl_->run_lockstep() : impl_->run_realtime();
  impl_->state->set(msg::SERVICE_STOPPED, "stopped");
  spdlog::info("period jitter: {}; compute: {}; overruns {}", impl_->jitter_samples.json(),
               impl_->compute_samples.json(), impl_->overruns);
  if (!impl_->opt.stats_path.empty()) {
    std::ofstream(impl_->opt.stats_path)
        << "{\"period_jitter\":" << impl_->jitter_samples.json()
        << ",\"compute\":" << impl_->compute_samples.json() << ",\"overruns\":" << impl_->overruns << "}\n";
  }
  return rc;
}

}  // namespace meridian::servo
