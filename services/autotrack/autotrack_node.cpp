// Autotrack node: one track error per receiver sample, on its own loop thread; acquisition requests.
#include "autotrack_node.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>

#include "autotrack_core.hpp"
#include "dds/ack.hpp"
#include "pointing/spiral_scan.hpp"

namespace meridian::autotrack {

using namespace std::chrono_literals;
namespace msg = meridian::msg;
namespace topic = meridian::dds::topic;
namespace fields = meridian::dds::fields;
using meridian::node::Await;

static_assert(static_cast<int>(msg::PHASE_FAILED) == static_cast<int>(Phase::kFailed));
static_assert(static_cast<int>(msg::TRACK_SATURATED) == static_cast<int>(TrackCause::kSaturated));

struct AutotrackNode::Impl {
  meridian::node::Node& node;
  std::string antenna;
  AutotrackParams p;
  meridian::dds::Reader<msg::Receiver> receiver;
  meridian::dds::Reader<msg::Encoder> encoder;
  meridian::dds::Reader<msg::AcquireRequest> requests;
  meridian::dds::Writer<msg::TrackError> track_writer;
  meridian::dds::Writer<msg::AutotrackState> state_writer;
  meridian::dds::Writer<msg::ModeCommand> mode_writer;
  meridian::dds::Writer<msg::PointingRequest> pointing_writer;
  meridian::node::AlarmWriter alarms;
  meridian::dds::AckWriter acks;
  meridian::node::Waiter waiter;  // samples drive this loop, not clock ticks
  msg::TrackError track{};
  msg::AutotrackState astate{};
  Acquisition acq;
  msg::AcquireRequest scheduled{};
  bool has_scheduled = false;
  meridian::time::TaiNs now = 0;  // the stamp of the receiver sample in hand
  meridian::time::TaiNs encoder_tai = 0;
  double axis2 = 0.0, agc = 0.0, scan_v = 0.0, scan_r = 0.0;
  bool signal = false;
  std::uint64_t out_seq = 0, acq_seq = 0, encoder_tick = 0;

  explicit Impl(meridian::node::Node& n)
      : node(n),
        antenna(n.antenna()),
        p(AutotrackParams::from_station(n.station())),
        receiver(n.participant().reader<topic::Receiver>()),
        encoder(n.participant().reader<topic::Encoder>()),
        requests(n.participant().reader<topic::AutotrackRequest>()),
        track_writer(n.participant().writer<topic::TrackError>()),
        state_writer(n.participant().writer<topic::AutotrackState>()),
        mode_writer(n.participant().writer<topic::ServoMode>()),
        pointing_writer(n.participant().writer<topic::PointingRequest>()),
        alarms(n.participant(), n.antenna(), "meridian-autotrack"),
        acks(meridian::dds::AckWriter::make<topic::AutotrackAck, topic::AutotrackRequest>(n.participant(),
                                                                                          n.antenna())) {
    n.prepare(waiter);
    waiter.add(receiver).add(encoder).add(requests);
    track.antenna(antenna);
    astate.antenna(antenna);
  }

  void take_encoder() {
    msg::Encoder e;
    while (encoder.take(e)) {
      if (e.antenna() != antenna || e.tai_ns() < encoder_tai) continue;  // a repeat is never newer
      axis2 = e.axis()[1].angle_rad();
      encoder_tick = e.tick();
      encoder_tai = e.tai_ns();
    }
  }

  void publish_state(Phase phase, const std::string& text) {
    astate.tai_ns(now);
    astate.seq(astate.seq() + 1);
    astate.phase(static_cast<msg::AcquirePhase>(static_cast<int>(phase)));
    astate.text(text);
    astate.signal(signal);
    astate.agc_v(agc);
    state_writer.write(astate);
    spdlog::info("autotrack {}: {}", phase_name(phase), text);
  }

  void alarm(const std::string& code, bool active, const std::string& text) {
    alarms.set(code, active, active ? msg::SEVERITY_WARNING : msg::SEVERITY_INFO, text, now);
  }

  void take_requests() {
    msg::AcquireRequest q;
    while (requests.take(q)) {
      if (q.antenna() != antenna) {
        acks.send(now, q.seq(), msg::ACK_REJECTED,
                  "request for antenna " + fields::quoted(q.antenna()) + ", this is '" + antenna + "'");
        continue;
      }
      if (q.action() == msg::ACQUIRE_STOP) {
        if (acq.phase() == Phase::kScanning) send_scan(false);
        acq.stop();
        acks.send(now, q.seq(), msg::ACK_DONE, "acquisition stopped");
        publish_state(Phase::kIdle, "acquisition stopped");
        continue;
      }
      if (q.action() != msg::ACQUIRE_START) {
        acks.send(now, q.seq(), msg::ACK_REJECTED,
                  "action " + std::to_string(static_cast<int>(q.action())) + " is not an acquisition action");
        continue;
      }
      if (q.then_mode() != msg::MODE_AUTOTRACK && q.then_mode() != msg::MODE_AUGMENT) {
        acks.send(now, q.seq(), msg::ACK_REJECTED,
                  "then_mode " + std::to_string(static_cast<int>(q.then_mode())) +
                      ": an acquisition ends in MODE_AUTOTRACK or MODE_AUGMENT");
        continue;
      }
      if (const std::string why = meridian::pointing::SpiralScan::check(
              q.scan_velocity_rad_s(), q.scan_radius_rad(), "scan_velocity_rad_s", "scan_radius_rad");
          !why.empty()) {
        acks.send(now, q.seq(), msg::ACK_REJECTED, why);
        continue;
      }
      if (q.at_tai_ns() > now) {
        // Scheduled in station time: started with the first receiver sample at or after it.
        scheduled = q;
        has_scheduled = true;
        acks.send(now, q.seq(), msg::ACK_ACCEPTED, "scheduled at " + meridian::time::iso_utc(q.at_tai_ns()));
        continue;
      }
      start(q);
    }
  }

  void start(const msg::AcquireRequest& q) {
    // Checked when taken (SpiralScan::check): 0 asks for the station's default.
    scan_v = q.scan_velocity_rad_s() != 0 ? q.scan_velocity_rad_s() : p.scan_velocity_rad_s;
    scan_r = q.scan_radius_rad() != 0 ? q.scan_radius_rad() : p.scan_radius_rad;
    const ThenMode then = q.then_mode() == msg::MODE_AUGMENT ? ThenMode::kAugment : ThenMode::kAutotrack;
    const std::string why =
        std::isfinite(scan_v) && std::isfinite(scan_r) && scan_v > 0 && scan_r > 0
            ? acq.start(now, then, meridian::pointing::SpiralScan(scan_v, scan_r).duration_s())
            : "scan velocity and radius must be finite and > 0";
    if (!why.empty()) {
      acks.send(now, q.seq(), msg::ACK_REJECTED, why);
      return;
    }
    acq_seq = q.seq();
    acks.send(now, q.seq(), msg::ACK_ACCEPTED, "acquiring");
  }

  void send_scan(bool on) {
    msg::PointingRequest r;
    r.antenna(antenna);
    r.tai_ns(now);
    r.seq(++out_seq);
    r.action(on ? msg::POINTING_SCAN_START : msg::POINTING_SCAN_STOP);
    r.value({on ? scan_v : 0.0, on ? scan_r : 0.0});
    pointing_writer.write(r);
  }

  void send_mode(msg::ServoMode mode) {
    msg::ModeCommand m;
    m.antenna(antenna);
    m.tai_ns(now);
    m.seq(++out_seq);
    m.mode(mode);
    m.source("meridian-autotrack");
    mode_writer.write(m);
  }

  void handle(const msg::Receiver& r) {
    now = r.tai_ns();
    if (has_scheduled && scheduled.at_tai_ns() <= now) {
      has_scheduled = false;
      start(scheduled);
    }
    const Track t = convert(p, {r.error_x_v(), r.error_y_v(), r.agc_v(), r.lock()}, axis2);
    track.tai_ns(r.tai_ns());
    track.seq(track.seq() + 1);
    track.tick(r.tick());
    track.valid(t.valid);
    track.error_rad({t.axis_rad[0], t.axis_rad[1]});
    track.sky_error_rad({t.sky_rad[0], t.sky_rad[1]});
    track.agc_v(r.agc_v());
    track.lock(r.lock());
    track.sensitivity_v_per_rad(p.sensitivity_v_per_rad);
    track.cause(static_cast<msg::TrackCause>(static_cast<int>(t.cause)));
    track.reason(t.valid ? "" : cause_text(t.cause));
    track_writer.write(track);
    agc = r.agc_v();
    if (t.valid != signal) {
      signal = t.valid;
      alarm("autotrack.signal", !signal,
            signal ? "signal acquired" : std::string("loss of signal: ") + cause_text(t.cause));
      node.state().set(signal ? msg::SERVICE_ENABLED : msg::SERVICE_STANDBY,
                       signal ? "track error valid" : std::string("no track: ") + cause_text(t.cause));
    }
    const AcquireActions a = acq.step(now, t);
    if (a.program) send_mode(msg::MODE_PROGRAM);
    if (a.scan_start) send_scan(true);
    if (a.scan_stop) send_scan(false);
    if (a.mode) send_mode(*a.mode == ThenMode::kAugment ? msg::MODE_AUGMENT : msg::MODE_AUTOTRACK);
    if (!a.announce.empty()) {
      publish_state(acq.phase(), a.announce);
      if (acq.phase() == Phase::kAcquired || acq.phase() == Phase::kFailed)
        acks.send(now, acq_seq, acq.phase() == Phase::kAcquired ? msg::ACK_DONE : msg::ACK_REJECTED,
                  a.announce);
    }
  }

  bool receiver_has_data() const {
    eprosima::fastdds::dds::SampleInfo info;
    return receiver.raw()->get_first_untaken_info(&info) ==
           eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
  }

  int run() {
    node.state().set(msg::SERVICE_STANDBY, "no receiver sample yet");
    publish_state(Phase::kIdle, "no acquisition");
    auto& clock = node.clock();
    auto idle = [&] {
      take_requests();
      // The encoder is taken only once its receiver sample is in hand (below); when none is, the encoder
      // reader is drained here so that it does not keep waking the loop.
      if (!receiver_has_data()) take_encoder();
    };
    node.run_on_samples(waiter, receiver, idle, [&](const msg::Receiver& r) {
      // The encoder of the same frame (the gateway writes it just before): in lockstep waited for as long
      // as the gateway lives, so that a run repeats exactly; in real time briefly, else the newest.
      const auto out = clock.await(
          waiter, [&] { take_encoder(); }, [&] { return encoder_tick >= r.tick(); },
          [&] { return encoder.alive_writers() > 0; }, std::chrono::steady_clock::now() + 20ms);
      if (out != Await::kReady) node.stats().late_input();
      node.stats().begin();
      handle(r);
      node.stats().end();
    });
    return 0;
  }
};

AutotrackNode::AutotrackNode(meridian::node::Node& node) : impl_(std::make_unique<Impl>(node)) {}
AutotrackNode::~AutotrackNode() = default;
int AutotrackNode::run() { return impl_->run(); }

}  // namespace meridian::autotrack
