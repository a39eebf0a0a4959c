// meridian-autotrack: receiver error voltages to angular track errors, one per receiver sample, and the
// acquisition sequence (spiral scan until the AGC crosses the threshold, then AUTOTRACK or AUGMENT).
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <chrono>
#include <cmath>

#include "autotrack_core.hpp"
#include "config/station.hpp"
#include "dds/service.hpp"
#include "hardwarePubSubTypes.h"
#include "pointing/spiral_scan.hpp"
#include "pointingPubSubTypes.h"
#include "servoPubSubTypes.h"
#include "time/loop_stats.hpp"
#include "trackPubSubTypes.h"

namespace {
using namespace std::chrono_literals;
namespace msg = meridian::msg;
namespace topic = meridian::dds::topic;
using meridian::dds::QosClass;
namespace ma = meridian::autotrack;

class Node {
 public:
  Node(const meridian::config::StationFile& s, std::uint32_t domain)
      : antenna_(s.station.name()),
        p_(ma::AutotrackParams::from_station(s.station)),
        participant_(s.profiles_path, domain, "meridian-autotrack"),
        receiver_(participant_.reader<msg::ReceiverPubSubType>(topic::kReceiver, QosClass::kControl)),
        encoder_(participant_.reader<msg::EncoderPubSubType>(topic::kEncoder, QosClass::kControl)),
        requests_(
            participant_.reader<msg::AcquireRequestPubSubType>(topic::kAutotrackRequest, QosClass::kCommand)),
        track_writer_(participant_.writer<msg::TrackErrorPubSubType>(topic::kTrackError, QosClass::kControl)),
        state_writer_(
            participant_.writer<msg::AutotrackStatePubSubType>(topic::kAutotrackState, QosClass::kState)),
        mode_writer_(participant_.writer<msg::ModeCommandPubSubType>(topic::kServoMode, QosClass::kCommand)),
        pointing_writer_(
            participant_.writer<msg::PointingRequestPubSubType>(topic::kPointingRequest, QosClass::kCommand)),
        alarm_writer_(participant_.writer<msg::AlarmPubSubType>(topic::kAlarm, QosClass::kState)),
        acks_(participant_, topic::kAutotrackAck, antenna_, topic::kAutotrackRequest),
        service_(participant_, antenna_, "meridian-autotrack", clock_) {
    track_.antenna(antenna_);
    state_.antenna(antenna_);
  }

  int run() {
    service_.set(msg::SERVICE_STANDBY, "no receiver sample yet");
    publish_state("IDLE", "no acquisition");
    while (!meridian::dds::stop_requested()) {
      take_requests();
      if (!receiver_.wait(50ms)) continue;
      msg::Receiver r;
      while (receiver_.take(r)) {
        if (r.antenna() != antenna_) continue;
        // The encoder of the same frame (the gateway writes it just before), waited for briefly, so that a
        // lockstep run repeats exactly; the newest one when it does not come.
        take_encoder();
        const auto until = std::chrono::steady_clock::now() + 20ms;
        while (encoder_tick_ < r.tick() && std::chrono::steady_clock::now() < until) {
          encoder_.wait(2ms);
          take_encoder();
        }
        const auto started = std::chrono::steady_clock::now();
        handle(r);
        compute_.add(std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count());
      }
    }
    service_.set(msg::SERVICE_STOPPED, "stopped");
    spdlog::info("receiver sample -> track error: {}", compute_.json());
    return 0;
  }

 private:
  void take_encoder() {
    msg::Encoder e;
    while (encoder_.take(e)) {
      if (e.antenna() != antenna_) continue;
      axis2_ = e.axis()[1].angle_rad();
      encoder_tick_ = e.tick();
    }
  }

  void publish_state(const std::string& phase, const std::string& text) {
    state_.tai_ns(now_);
    state_.seq(state_.seq() + 1);
    state_.phase(phase);
    state_.text(text);
    state_.signal(signal_);
    state_.agc_v(agc_);
    state_writer_.write(state_);
    spdlog::info("autotrack {}: {}", phase, text);
  }

  void alarm(const std::string& code, bool active, const std::string& text) {
    msg::Alarm a;
    a.antenna(antenna_);
    a.code(code);
    a.tai_ns(now_);
    a.seq(++alarm_seq_);
    a.source("meridian-autotrack");
    a.severity(active ? 1 : 0);
    a.active(active);
    a.text(text);
    alarm_writer_.write(a);
  }

  void take_requests() {
    msg::AcquireRequest q;
    while (requests_.take(q)) {
      if (q.antenna() != antenna_) {
        acks_.send(now_, q.seq(), msg::ACK_REJECTED, "request for antenna '" + q.antenna() + "'");
        continue;
      }
      if (q.action() == msg::ACQUIRE_STOP) {
        if (acq_.phase() == ma::Phase::kScanning) send_scan(false);
        acq_.stop();
        acks_.send(now_, q.seq(), msg::ACK_DONE, "acquisition stopped");
        publish_state("IDLE", "acquisition stopped");
        continue;
      }
      if (q.at_tai_ns() > now_) {
        // Scheduled in station time: started with the first receiver sample at or after it.
        scheduled_ = q;
        has_scheduled_ = true;
        acks_.send(now_, q.seq(), msg::ACK_ACCEPTED,
                   "scheduled at " + meridian::time::iso_utc(q.at_tai_ns()));
        continue;
      }
      start(q);
    }
  }

  void start(const msg::AcquireRequest& q) {
    scan_v_ = q.scan_velocity_rad_s() > 0 ? q.scan_velocity_rad_s() : p_.scan_velocity_rad_s;
    scan_r_ = q.scan_radius_rad() > 0 ? q.scan_radius_rad() : p_.scan_radius_rad;
    const std::string why =
        std::isfinite(scan_v_) && std::isfinite(scan_r_) && scan_v_ > 0 && scan_r_ > 0
            ? acq_.start(now_, q.then_mode(), meridian::pointing::SpiralScan(scan_v_, scan_r_).duration_s())
            : "scan velocity and radius must be > 0";
    if (!why.empty()) {
      acks_.send(now_, q.seq(), msg::ACK_REJECTED, why);
      return;
    }
    acq_seq_ = q.seq();
    acks_.send(now_, q.seq(), msg::ACK_ACCEPTED, "acquiring");
  }

  void send_scan(bool start) {
    msg::PointingRequest r;
    r.antenna(antenna_);
    r.tai_ns(now_);
    r.seq(++out_seq_);
    r.action(start ? msg::POINTING_SCAN_START : msg::POINTING_SCAN_STOP);
    r.value({start ? scan_v_ : 0.0, start ? scan_r_ : 0.0});
    pointing_writer_.write(r);
  }

  void send_mode(int mode) {
    msg::ModeCommand m;
    m.antenna(antenna_);
    m.tai_ns(now_);
    m.seq(++out_seq_);
    m.mode(static_cast<msg::ServoMode>(mode));
    m.source("meridian-autotrack");
    mode_writer_.write(m);
  }

  void handle(const msg::Receiver& r) {
    now_ = r.tai_ns();
    if (has_scheduled_ && scheduled_.at_tai_ns() <= now_) {
      has_scheduled_ = false;
      start(scheduled_);
    }
    const ma::Track t = ma::convert(p_, {r.error_x_v(), r.error_y_v(), r.agc_v(), r.lock()}, axis2_);
    track_.tai_ns(r.tai_ns());
    track_.seq(track_.seq() + 1);
    track_.tick(r.tick());
    track_.valid(t.valid);
    track_.error_rad({t.axis_rad[0], t.axis_rad[1]});
    track_.sky_error_rad({t.sky_rad[0], t.sky_rad[1]});
    track_.agc_v(r.agc_v());
    track_.lock(r.lock());
    track_.sensitivity_v_per_rad(p_.sensitivity_v_per_rad);
    track_.reason(t.reason);
    track_writer_.write(track_);
    agc_ = r.agc_v();
    if (t.valid != signal_) {
      signal_ = t.valid;
      alarm("autotrack.signal", !signal_,
            signal_ ? "signal acquired" : std::string("loss of signal: ") + t.reason);
      service_.set(signal_ ? msg::SERVICE_ENABLED : msg::SERVICE_STANDBY,
                   signal_ ? "track error valid" : std::string("no track: ") + t.reason);
      spdlog::info("autotrack: {}", signal_ ? "signal" : std::string("no signal: ") + t.reason);
    }
    const ma::AcquireActions a = acq_.step(now_, t);
    if (a.program) send_mode(3);
    if (a.scan_start) send_scan(true);
    if (a.scan_stop) send_scan(false);
    if (a.mode >= 0) send_mode(a.mode);
    if (!a.announce.empty()) {
      publish_state(ma::phase_name(acq_.phase()), a.announce);
      if (acq_.phase() == ma::Phase::kAcquired || acq_.phase() == ma::Phase::kFailed)
        acks_.send(now_, acq_seq_, acq_.phase() == ma::Phase::kAcquired ? msg::ACK_DONE : msg::ACK_REJECTED,
                   a.announce);
    }
  }

  std::string antenna_;
  ma::AutotrackParams p_;
  meridian::time::RealClock clock_;
  meridian::dds::Participant participant_;
  meridian::dds::Reader<msg::Receiver> receiver_;
  meridian::dds::Reader<msg::Encoder> encoder_;
  meridian::dds::Reader<msg::AcquireRequest> requests_;
  meridian::dds::Writer<msg::TrackError> track_writer_;
  meridian::dds::Writer<msg::AutotrackState> state_writer_;
  meridian::dds::Writer<msg::ModeCommand> mode_writer_;
  meridian::dds::Writer<msg::PointingRequest> pointing_writer_;
  meridian::dds::Writer<msg::Alarm> alarm_writer_;
  meridian::dds::AckWriter acks_;
  meridian::dds::ServiceStateWriter service_;
  msg::TrackError track_{};
  msg::AutotrackState state_{};
  ma::Acquisition acq_;
  msg::AcquireRequest scheduled_{};
  bool has_scheduled_ = false;
  meridian::time::DurationSamples compute_;
  meridian::time::TaiNs now_ = 0;
  double axis2_ = 0.0, agc_ = 0.0, scan_v_ = 0.0, scan_r_ = 0.0;
  bool signal_ = false;
  std::uint64_t alarm_seq_ = 0, out_seq_ = 0, acq_seq_ = 0, encoder_tick_ = 0;
};
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"meridian-autotrack: receiver errors to track errors; acquisition by spiral scan"};
  std::string station_path;
  int domain = -1;
  app.add_option("--station", station_path, "station file")->required();
  app.add_option("--domain", domain, "DDS domain (default: the station file's)");
  CLI11_PARSE(app, argc, argv);
  meridian::dds::install_stop_handlers();
  try {
    const auto station = meridian::config::load_station(station_path);
    const auto d = domain >= 0 ? static_cast<std::uint32_t>(domain) : station.station.dds().domain();
    Node node(station, d);
    spdlog::info("meridian-autotrack: {} domain {}", station.station.name(), d);
    return node.run();
  } catch (const std::exception& e) {
    spdlog::error("meridian-autotrack: {}", e.what());
    return 1;
  }
}
