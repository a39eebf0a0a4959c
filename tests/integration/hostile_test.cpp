// Hostile inputs at the station's doors: every command topic's fields at their worst (non-finite,
// out of range, unknown enum values, oversized text), each written by a peer of its own the way any
// DDS participant on the domain could. Each is refused in its ack with a reason that names the field,
// and the antenna does not move. Real processes over real DDS, the plant is meridian-sim in real time.
#include "harness.hpp"

#include <google/protobuf/io/zero_copy_stream_impl_lite.h>
#include <google/protobuf/util/delimited_message_util.h>
#include <unistd.h>

#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <set>

#include "dds/participant.hpp"
#include "fake_hardware.hpp"
#include "hardwarePubSubTypes.h"
#include "monitorPubSubTypes.h"
#include "pointingPubSubTypes.h"
#include "predictPubSubTypes.h"
#include "servoPubSubTypes.h"
#include "simPubSubTypes.h"
#include "trackPubSubTypes.h"

using meridian::testing::FakeHardware;

namespace {

namespace msg = meridian::msg;
namespace topic = meridian::dds::topic;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

/// A hostile peer: its own participant, a writer of each command topic and a reader of each answer.
struct Peer {
  meridian::dds::Participant p;
  meridian::dds::Writer<msg::ModeCommand> mode = p.writer<topic::ServoMode>();
  meridian::dds::Reader<msg::CommandAck> mode_ack = p.reader<topic::ServoAck>();
  meridian::dds::Writer<msg::TargetRequest> predict = p.writer<topic::PredictRequest>();
  meridian::dds::Reader<msg::CommandAck> predict_ack = p.reader<topic::PredictAck>();
  meridian::dds::Writer<msg::PointingRequest> pointing = p.writer<topic::PointingRequest>();
  meridian::dds::Reader<msg::CommandAck> pointing_ack = p.reader<topic::PointingAck>();
  meridian::dds::Writer<msg::AcquireRequest> autotrack = p.writer<topic::AutotrackRequest>();
  meridian::dds::Reader<msg::CommandAck> autotrack_ack = p.reader<topic::AutotrackAck>();
  meridian::dds::Writer<msg::MonitorRequest> monitor = p.writer<topic::MonitorRequest>();
  meridian::dds::Reader<msg::CommandAck> monitor_ack = p.reader<topic::MonitorAck>();
  meridian::dds::Writer<msg::SimCommand> sim = p.writer<topic::SimCommand>();
  meridian::dds::Reader<msg::CommandAck> sim_ack = p.reader<topic::SimAck>();
  meridian::dds::Writer<msg::BurstRequest> burst = p.writer<topic::BurstRequest>();
  meridian::dds::Reader<msg::RawBurst> burst_answer = p.reader<topic::Burst>();
  std::uint64_t seq = 1000;

  explicit Peer(int domain) : p(kSrc + "/deploy/profiles/meridian.xml", domain, "hostile") {}

  /// Writes `sample` (its seq set) once a second until its answer arrives (the command class is not
  /// replayed to a late reader): see await(). Strings of any length: a typed writer sends what the
  /// sample holds (the generated type's 255-character bound is only its preallocation).
  template <class T, class A>
  std::pair<int, std::string> ask(meridian::dds::Writer<T>& writer, meridian::dds::Reader<A>& reader,
                                  T sample, double seconds = 10) {
    sample.antenna(sample.antenna().empty() ? std::string("sim40") : sample.antenna());
    sample.seq(++seq);
    return await(reader, sample.seq(), seconds, [&] { writer.write(sample); });
  }

  /// Calls write() once a second until the answer to `command_seq` arrives on `reader`, at most
  /// `seconds`; its status and reason, or -1 and "" when none came. An ACCEPTED answer is returned only
  /// when no DONE or REJECTED follows it within two seconds.
  template <class A, class W>
  std::pair<int, std::string> await(meridian::dds::Reader<A>& reader, std::uint64_t command_seq,
                                    double seconds, W write) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    auto next_write = std::chrono::steady_clock::now();
    std::optional<std::pair<int, std::string>> accepted;
    auto accepted_until = until;
    while (std::chrono::steady_clock::now() < std::min(until, accepted_until)) {
      if (!accepted && std::chrono::steady_clock::now() >= next_write) {
        write();
        next_write = std::chrono::steady_clock::now() + std::chrono::seconds(1);
      }
      if (!reader.wait(std::chrono::milliseconds(100))) continue;
      A a;
      while (reader.take(a)) {
        if constexpr (std::is_same_v<A, msg::RawBurst>) {
          if (a.request_seq() == command_seq)
            return {a.error().empty() ? -2 : static_cast<int>(msg::ACK_REJECTED), a.error()};
        } else if (a.command_seq() == command_seq) {
          if (a.status() != msg::ACK_ACCEPTED) return {a.status(), a.reason()};
          accepted = {a.status(), a.reason()};
          accepted_until = std::chrono::steady_clock::now() + std::chrono::seconds(2);
        }
      }
    }
    return accepted ? *accepted : std::pair<int, std::string>{-1, ""};
  }
};

msg::ModeCommand mode(msg::ServoMode m, double v0 = 0, double v1 = 0) {
  msg::ModeCommand c;
  c.mode(m);
  c.value({v0, v1});
  c.source("hostile");
  return c;
}

}  // namespace

TEST(Hostile, CommandFieldsAtTheirWorstAreRefusedInTheAckAndNothingMoves) {
  LocalStation station("hostile-commands");
  const std::string port = std::to_string(meridian::launch::free_tcp_port());
  station.start("meridian-sim", {"--clock", "real", "--port", port, "--initial-deg", "10", "20"});
  station.start("meridian-gateway", {"--port", port});
  station.start("meridian-servo", {"--clock", "real"});
  station.start("meridian-predict");
  station.start("meridian-pointing", {"--clock", "real"});
  station.start("meridian-autotrack", {"--clock", "real"});
  station.start("meridian-monitor",
                {"--clock", "real", "--database", (station.dir / "alarms.sqlite").string()});
  Peer peer(station.lease.domain());
  auto encoders = peer.p.reader<topic::Encoder>();
  auto status = peer.p.reader<topic::ServoStatus>();
  // The servo answers once its encoder is fresh: a harmless STANDBY first, until it is accepted.
  ASSERT_TRUE(eventually(30, [&] {
    const int st = peer.ask(peer.mode, peer.mode_ack, mode(msg::MODE_STANDBY), 2).first;
    return st == msg::ACK_ACCEPTED || st == msg::ACK_DONE;
  })) << read_text(station.dir / "meridian-servo.log");
  // Where the axes are before any hostile command, and every servo mode and axis angle seen afterwards.
  double start[2] = {kNaN, kNaN};
  ASSERT_TRUE(eventually(10, [&] {
    msg::Encoder e;
    while (encoders.take(e))
      if (e.axis()[0].available() && e.axis()[1].available())
        for (int i = 0; i < 2; ++i) start[i] = e.axis()[i].angle_rad();
    return std::isfinite(start[0]);
  }));
  double moved = 0;
  std::set<int> modes;
  auto watch = [&] {
    msg::Encoder e;
    while (encoders.take(e))
      for (int i = 0; i < 2; ++i)
        if (e.axis()[i].available()) moved = std::max(moved, std::abs(e.axis()[i].angle_rad() - start[i]));
    msg::ServoStatus s;
    while (status.take(s)) modes.insert(static_cast<int>(s.mode()));
  };

  struct Case {
    std::string name;
    std::function<std::pair<int, std::string>()> send;
    std::string reason;  // a part of the refusal's reason
  };
  const std::string huge(256 * 1024, 'x');
  std::vector<Case> cases;
  auto servo = [&](const std::string& name, msg::ModeCommand c, const std::string& reason) {
    cases.push_back({"servo " + name, [&, c] { return peer.ask(peer.mode, peer.mode_ack, c); }, reason});
  };
  servo("position NaN", mode(msg::MODE_MANUAL_POSITION, kNaN, 0.3), "not finite");
  servo("position inf", mode(msg::MODE_MANUAL_POSITION, 0.2, -kInf), "not finite");
  servo("position beyond the limits", mode(msg::MODE_MANUAL_POSITION, 1e300, 0), "limit");
  servo("rate NaN", mode(msg::MODE_MANUAL_RATE, kNaN, 0), "not finite");
  servo("rate beyond the axis", mode(msg::MODE_MANUAL_RATE, 50, 0), "rate");
  servo("unknown mode", mode(static_cast<msg::ServoMode>(99)), "not a servo mode");
  servo("negative mode", mode(static_cast<msg::ServoMode>(-3)), "not a servo mode");
  {
    auto c = mode(msg::MODE_MANUAL_POSITION, 0.2, 0.3);
    c.source(huge);
    servo("oversized source", c, "source");
  }
  {
    auto c = mode(msg::MODE_MANUAL_POSITION, 0.2, 0.3);
    c.antenna("sim40-and-some" + std::string(200, 'x'));
    servo("another antenna", c, "antenna");  // the name quoted, cut short
  }

  const auto now_ns = [&] {
    return static_cast<std::int64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                         std::chrono::system_clock::now().time_since_epoch())
                                         .count()) +
           37'000'000'000LL;
  };
  auto predict = [&](const std::string& name, std::function<void(msg::TargetRequest&)> fill,
                     const std::string& reason) {
    cases.push_back({"predict " + name,
                     [&, fill] {
                       msg::TargetRequest r;
                       r.name("hostile");
                       r.kind(msg::TARGET_STAR);
                       r.ra_rad(1.0);
                       r.dec_rad(0.5);
                       r.from_tai_ns(now_ns() + 60'000'000'000LL);
                       r.to_tai_ns(r.from_tai_ns() + 600'000'000'000LL);
                       fill(r);
                       return peer.ask(peer.predict, peer.predict_ack, r);
                     },
                     reason});
  };
  predict(
      "unknown kind", [](auto& r) { r.kind(static_cast<msg::TargetKind>(42)); }, "kind");
  predict(
      "star RA NaN", [](auto& r) { r.ra_rad(kNaN); }, "ra_rad");
  predict(
      "star dec beyond the pole", [](auto& r) { r.dec_rad(2.0); }, "dec_rad");
  predict(
      "proper motion inf", [](auto& r) { r.pm_ra_rad_yr(kInf); }, "pm_ra_rad_yr");
  predict(
      "span backwards", [](auto& r) { r.to_tai_ns(r.from_tai_ns() - 1); }, "to_tai_ns");
  predict(
      "span of a year", [](auto& r) { r.to_tai_ns(r.from_tai_ns() + 31'557'600'000'000'000LL); }, "20000");
  predict(
      "fixed az NaN",
      [](auto& r) {
        r.kind(msg::TARGET_FIXED_AZEL);
        r.fixed1_rad(kNaN);
      },
      "fixed1_rad");
  predict(
      "circular height negative",
      [](auto& r) {
        r.kind(msg::TARGET_CIRCULAR);
        r.circular_height_km(-5);
        r.circular_tca_tai_ns(r.from_tai_ns() + 300'000'000'000LL);
      },
      "circular_height_km");
  predict(
      "TLE of garbage",
      [&](auto& r) {
        r.kind(msg::TARGET_TLE);
        r.text(huge);
      },
      "request:");
  predict(
      "oversized name", [&](auto& r) { r.name(huge); }, "name");

  auto pointing = [&](const std::string& name, msg::PointingAction a, double v0, double v1,
                      const std::string& reason) {
    cases.push_back({"pointing " + name,
                     [&, a, v0, v1] {
                       msg::PointingRequest r;
                       r.action(a);
                       r.value({v0, v1});
                       return peer.ask(peer.pointing, peer.pointing_ack, r);
                     },
                     reason});
  };
  pointing("unknown action", static_cast<msg::PointingAction>(17), 0, 0, "action");
  pointing("time bias NaN", msg::POINTING_TIME_BIAS, kNaN, 0, "value[0]");
  pointing("time bias of a day", msg::POINTING_TIME_BIAS, 86400, 0, "value[0]");
  pointing("position bias inf", msg::POINTING_POSITION_BIAS, 0, kInf, "value[1]");
  pointing("position bias of a radian", msg::POINTING_POSITION_BIAS, 1.0, 0, "value[0]");
  pointing("scan velocity NaN", msg::POINTING_SCAN_START, kNaN, 0, "value[0]");
  pointing("scan radius negative", msg::POINTING_SCAN_START, 0, -0.01, "value[1]");

  auto autotrack = [&](const std::string& name, std::function<void(msg::AcquireRequest&)> fill,
                       const std::string& reason) {
    cases.push_back({"autotrack " + name,
                     [&, fill] {
                       msg::AcquireRequest r;
                       r.action(msg::ACQUIRE_START);
                       r.then_mode(msg::MODE_AUTOTRACK);
                       fill(r);
                       return peer.ask(peer.autotrack, peer.autotrack_ack, r);
                     },
                     reason});
  };
  autotrack(
      "unknown action", [](auto& r) { r.action(static_cast<msg::AcquireAction>(9)); }, "action");
  autotrack(
      "then a manual mode", [](auto& r) { r.then_mode(msg::MODE_MANUAL_RATE); }, "then_mode");
  autotrack(
      "then an unknown mode", [](auto& r) { r.then_mode(static_cast<msg::ServoMode>(1234)); }, "then_mode");
  autotrack(
      "scan velocity NaN", [](auto& r) { r.scan_velocity_rad_s(kNaN); }, "scan_velocity_rad_s");
  autotrack(
      "scan radius inf", [](auto& r) { r.scan_radius_rad(kInf); }, "scan_radius_rad");
  autotrack(
      "scan radius negative", [](auto& r) { r.scan_radius_rad(-1); }, "scan_radius_rad");

  auto monitor = [&](const std::string& name, std::function<void(msg::MonitorRequest&)> fill,
                     const std::string& reason) {
    cases.push_back({"monitor " + name,
                     [&, fill] {
                       msg::MonitorRequest r;
                       r.kind(msg::MONITOR_MUTE);
                       r.code("servo.fault");
                       r.user("hostile");
                       r.why("testing");
                       r.duration_s(60);
                       fill(r);
                       return peer.ask(peer.monitor, peer.monitor_ack, r);
                     },
                     reason});
  };
  monitor(
      "unknown kind", [](auto& r) { r.kind(static_cast<msg::MonitorRequestKind>(66)); }, "kind");
  monitor(
      "mute for NaN seconds", [](auto& r) { r.duration_s(kNaN); }, "duration_s");
  monitor(
      "mute for ever", [](auto& r) { r.duration_s(kInf); }, "duration_s");
  monitor(
      "mute for negative seconds", [](auto& r) { r.duration_s(-60); }, "duration_s");
  monitor(
      "mute without a user", [](auto& r) { r.user(""); }, "user");
  monitor(
      "mute an unknown code", [](auto& r) { r.code("no.such.alarm"); }, "no.such.alarm");
  monitor(
      "oversized user", [&](auto& r) { r.user(huge); }, "user");
  monitor(
      "ack without a user",
      [](auto& r) {
        r.kind(msg::MONITOR_ACK);
        r.user("");
      },
      "user");

  auto sim = [&](const std::string& name, std::function<void(msg::SimCommand&)> fill,
                 const std::string& reason) {
    cases.push_back({"sim " + name,
                     [&, fill] {
                       msg::SimCommand c;
                       c.action(msg::SIM_FAULT);
                       c.axis(1);
                       c.parameter("supply_pressure_pa");
                       c.factor(2);
                       fill(c);
                       return peer.ask(peer.sim, peer.sim_ack, c);
                     },
                     reason});
  };
  sim(
      "fault factor NaN", [](auto& c) { c.factor(kNaN); }, "factor");
  sim(
      "fault factor negative", [](auto& c) { c.factor(-1); }, "factor");
  sim(
      "fault on axis 7", [](auto& c) { c.axis(7); }, "axis");
  sim(
      "fault of an unknown parameter", [](auto& c) { c.parameter("warp_drive"); }, "warp_drive");
  sim(
      "fault value inf",
      [](auto& c) {
        c.by_value(true);
        c.value(kInf);
      },
      "finite");
  sim(
      "unknown action", [](auto& c) { c.action(static_cast<msg::SimAction>(31)); }, "action");

  auto burst = [&](const std::string& name, std::function<void(msg::BurstRequest&)> fill,
                   const std::string& reason) {
    cases.push_back({"burst " + name,
                     [&, fill] {
                       msg::BurstRequest r;
                       r.channel("ac_mains");
                       r.rate_hz(12000);
                       r.count(300);
                       fill(r);
                       return peer.ask(peer.burst, peer.burst_answer, r);
                     },
                     reason});
  };
  burst(
      "rate NaN", [](auto& r) { r.rate_hz(kNaN); }, "rate_hz");
  burst(
      "rate of a MHz", [](auto& r) { r.rate_hz(1e6); }, "rate_hz");
  burst(
      "a million samples", [](auto& r) { r.count(1'000'000); }, "count");
  burst(
      "unknown channel", [](auto& r) { r.channel("the_moon"); }, "the_moon");
  burst(
      "oversized channel", [&](auto& r) { r.channel(huge); }, "channel");

  for (auto& c : cases) {
    const auto [st, reason] = c.send();
    watch();
    EXPECT_EQ(st, msg::ACK_REJECTED) << c.name << ": " << reason;
    EXPECT_NE(reason.find(c.reason), std::string::npos) << c.name << ": '" << reason.substr(0, 300) << "'";
    EXPECT_LT(reason.size(), 1000u) << c.name;  // a refusal names the field; it does not echo it whole
  }
  // Nothing moved: the servo never left STANDBY and the axes stand where they were.
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  watch();
  EXPECT_EQ(modes, std::set<int>{msg::MODE_STANDBY});
  EXPECT_LT(moved, 1e-4);
  // Every service still runs and still takes a good command.
  for (auto& p : station.procs.processes()) EXPECT_TRUE(p->alive()) << p->spec().name;
  const int last = peer.ask(peer.mode, peer.mode_ack, mode(msg::MODE_STANDBY)).first;
  EXPECT_TRUE(last == msg::ACK_ACCEPTED || last == msg::ACK_DONE) << last;
}

namespace {

/// The monitor's newest record of each alarm code (meridian/monitor/alarm: the state class replays them).
std::map<std::string, json> alarms_now(const LocalStation& st) {
  const CmdResult r = run(st.ctl() + "echo meridian/monitor/alarm --count 60 --json --timeout 2");
  std::map<std::string, json> out;
  std::stringstream lines(r.out);
  std::string line;
  while (std::getline(lines, line))
    if (!line.empty() && line[0] == '{') {
      const json a = json::parse(line);
      out[a["code"].get<std::string>()] = a;
    }
  return out;
}

json newest_servo_status(const LocalStation& st) {
  const CmdResult r = run(st.ctl() + "echo meridian/servo/status --count 1 --json --timeout 5");
  const auto at = r.out.find('{');
  return at == std::string::npos ? json::object() : json::parse(r.out.substr(at, r.out.find('\n', at) - at));
}

}  // namespace

TEST(Hostile, AHardwarePeerThatMisbehavesIsRefusedWithAReasonAnAlarmAndABrakedServo) {
  // One station (gateway, servo, monitor) and one hardware peer that turns hostile in each way in turn,
  // after serving good frames with the servo holding a position: a length prefix of 2^31, a frame cut
  // in half by a hang-up, frames with three axes and with one, a flood of frames, a flood whose frames
  // claim lockstep (so as not to be judged for a flood). Each time the gateway
  // survives and says why; where the link stays down, the monitor's link.down alarm carries the reason
  // and the servo brakes.
  LocalStation station("hostile-hardware");
  const auto port = meridian::launch::free_tcp_port();
  FakeHardware::Behaviour good;
  good.hello = FakeHardware::hello("sim40");
  FakeHardware hw(port, good, [](std::uint64_t, meridian::hw::Frame& f, const FakeHardware::Drive& last) {
    for (int i = 0; i < f.axis_size() && i < 2; ++i) {
      f.mutable_axis(i)->set_encoder_rad(i == 0 ? 0.1 : 0.2);
      f.mutable_axis(i)->set_brake_engaged(!last.brake_release[i]);
    }
  });
  // As deployed (the launcher's placement): the hardware's frames must be real time.
  auto& gateway =
      station.start("meridian-gateway", {"--port", std::to_string(port), "--hardware-clock", "real"});
  auto& servo = station.start("meridian-servo", {"--clock", "real"});
  station.start("meridian-monitor",
                {"--clock", "real", "--database", (station.dir / "alarms.sqlite").string()});
  // `lasting`: the fault holds the link down (an alarm, a braked servo). A peer that serves a second of
  // good frames between its cuts keeps the servo's encoder fresh enough to hold: the gateway says why
  // each time, and the servo never moves off its position.
  struct Case {
    std::string name;
    FakeHardware::Behaviour b;
    std::string reason;
    bool lasting;
  };
  std::vector<Case> cases;
  {
    auto b = good;
    b.cut_after = 20;
    b.cut_bytes = std::string("\x80\x80\x80\x80\x08garbage", 12);  // varint 2^31, then bytes
    cases.push_back({"length prefix 2^31", b, "message of 2147483648 bytes exceeds the limit", false});
  }
  {
    auto b = good;
    b.cut_after = 20;  // half a frame, then a hang-up
    cases.push_back({"truncated frame", b, "hardware closed the connection", false});
  }
  {
    auto b = good;
    b.axes = 3;
    cases.push_back({"three axes", b, "hardware frame with 3 axes, the mount has 2", true});
  }
  {
    auto b = good;
    b.axes = 1;
    cases.push_back({"one axis", b, "hardware frame with 1 axis, the mount has 2", true});
  }
  {
    auto b = good;
    b.flood = true;
    cases.push_back({"flood", b, "hardware floods the link", true});
  }
  {
    // The same flood, its frames claiming lockstep (which the flood check does not judge): refused.
    auto b = good;
    b.flood = true;
    b.claim_lockstep = true;
    cases.push_back({"flood claiming lockstep", b, "hardware refused: a frame claims lockstep", true});
  }
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    // Good frames, the link alarm clear, the servo holding where the axes stand (asked again until it
    // does: the hang-up that ends the last case may brake it once more after a first acceptance).
    hw.set_behaviour(good);
    ASSERT_TRUE(eventually(15, [&] {
      const auto a = alarms_now(station);
      return a.count("link.down") == 0 || !a.at("link.down")["active"].get<bool>();
    }));
    json before;
    ASSERT_TRUE(eventually(30,
                           [&] {
                             if (run(station.ctl() + "mode MANUAL_POSITION 5.7296 11.4592").rc != 0)
                               return false;
                             std::this_thread::sleep_for(std::chrono::milliseconds(500));
                             before = newest_servo_status(station);
                             return before["mode"] == "MODE_MANUAL_POSITION";
                           }))
        << before.dump() << read_text(station.dir / "meridian-gateway.log");
    const auto log_before = read_text(station.dir / "meridian-gateway.log").size();
    hw.set_behaviour(c.b);
    // The gateway says why, the monitor's alarm carries it, the servo brakes.
    EXPECT_TRUE(eventually(10, [&] {
      return read_text(station.dir / "meridian-gateway.log").find(c.reason, log_before) != std::string::npos;
    })) << read_text(station.dir / "meridian-gateway.log").substr(log_before);
    if (c.lasting) {
      json link;
      EXPECT_TRUE(eventually(10, [&] {
        const auto a = alarms_now(station);
        if (!a.count("link.down")) return false;
        link = a.at("link.down");
        return link["active"].get<bool>() &&
               link["text"].get<std::string>().find(c.reason) != std::string::npos;
      })) << link.dump();
      json s;
      EXPECT_TRUE(eventually(5, [&] {
        s = newest_servo_status(station);
        return s["mode"] == "MODE_STANDBY" && s["axis"][0]["brake_engaged"] == true &&
               s["axis"][1]["brake_engaged"] == true;
      })) << s.dump();
    } else {
      // Held or braked, never driven off: for three seconds of cuts, every status within 1 mrad.
      const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(3);
      while (std::chrono::steady_clock::now() < until) {
        const json s = newest_servo_status(station);
        if (s.empty()) continue;
        EXPECT_TRUE(s["mode"] == "MODE_MANUAL_POSITION" || s["mode"] == "MODE_STANDBY") << s.dump();
        for (int i = 0; i < 2; ++i)
          EXPECT_LT(std::abs(s["axis"][i]["command_rad"].get<double>() - (i == 0 ? 0.1 : 0.2)), 1e-3)
              << s.dump();
      }
    }
    EXPECT_TRUE(gateway.alive());
    EXPECT_TRUE(servo.alive());
  }
  // And the station serves again once the hardware behaves: a clock that steps back 200 ms is not a
  // flood (the servo judges the stamps' age by its own rules).
  auto stepping = good;
  stepping.step_back_at = 40;
  hw.set_behaviour(stepping);
  EXPECT_TRUE(
      eventually(20, [&] { return run(station.ctl() + "mode MANUAL_POSITION 5.7296 11.4592").rc == 0; }));
  const auto log_before = read_text(station.dir / "meridian-gateway.log").size();
  std::this_thread::sleep_for(std::chrono::seconds(4));
  EXPECT_EQ(read_text(station.dir / "meridian-gateway.log").find("floods", log_before), std::string::npos)
      << read_text(station.dir / "meridian-gateway.log").substr(log_before);
  EXPECT_TRUE(gateway.alive());
}

TEST(Hostile, TheSimRefusesAHostileControllerAndASecondOneWhileItServesTheGateway) {
  // A controller that sends garbage, a length prefix of 2^31 or half a drive, connecting to the sim
  // before the gateway does: each is dropped with the reason and the axes do not move. Then, while the
  // gateway is served, a second controller is refused and the gateway's link stays up.
  LocalStation station("hostile-controller");
  const auto port = meridian::launch::free_tcp_port();
  station.start("meridian-sim",
                {"--clock", "real", "--port", std::to_string(port), "--initial-deg", "10", "20"});
  const fs::path sim_log = station.dir / "meridian-sim.log";
  ASSERT_TRUE(eventually(10, [&] {
    return read_text(sim_log).find("hardware side on") != std::string::npos;
  })) << read_text(sim_log);
  meridian::hw::ToHardware half;
  {
    auto* d = half.mutable_drive();
    d->set_answers_tick(1);
    for (int i = 0; i < 2; ++i) {
      auto* a = d->add_axis();
      a->set_enable(true);
      a->set_valve_ma(5);
      a->set_brake_release(true);
    }
  }
  std::string half_bytes;
  {
    google::protobuf::io::StringOutputStream out(&half_bytes);
    google::protobuf::util::SerializeDelimitedToZeroCopyStream(half, &out);
    half_bytes.resize(half_bytes.size() / 2);
  }
  struct Case {
    std::string name, bytes, reason;
  };
  const std::vector<Case> cases = {
      {"garbage", std::string("\xff\xff\xff\xff\xff\xff\xff\xff\xff\xff garbage", 19),
       "gateway link dropped"},
      {"length prefix 2^31", std::string("\x80\x80\x80\x80\x08garbage", 12), "exceeds the limit"},
      {"half a drive", half_bytes, "gateway link dropped"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const auto before = read_text(sim_log).size();
    std::string err;
    const int fd = meridian::hwlink::connect_tcp("127.0.0.1", port, 2000, err);
    ASSERT_GE(fd, 0) << err;
    [[maybe_unused]] const auto n = ::write(fd, c.bytes.data(), c.bytes.size());
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    ::close(fd);
    EXPECT_TRUE(eventually(5, [&] { return read_text(sim_log).find(c.reason, before) != std::string::npos; }))
        << read_text(sim_log).substr(before);
  }
  // A controller that reads the frames and answers each with a non-finite drive: refused, said, counted.
  {
    const auto before = read_text(sim_log).size();
    std::string err;
    const int fd = meridian::hwlink::connect_tcp("127.0.0.1", port, 2000, err);
    ASSERT_GE(fd, 0) << err;
    meridian::hwlink::Connection conn(fd);
    for (int k = 0; k < 20; ++k) {
      meridian::hw::FromHardware m;
      if (conn.receive(m, 1000) != meridian::hwlink::ReadResult::kMessage) break;
      if (!m.has_frame()) continue;
      meridian::hw::ToHardware d = half;
      d.mutable_drive()->set_answers_tick(m.frame().tick());
      d.mutable_drive()->mutable_axis(0)->set_valve_ma(NAN);
      ASSERT_TRUE(conn.send(d));
    }
    conn.close();
    EXPECT_TRUE(eventually(5, [&] {
      return read_text(sim_log).find("refused drive: non-finite valve drive on axis 1", before) !=
             std::string::npos;
    })) << read_text(sim_log).substr(before);
  }
  // The axes stand where they started (10, 20 deg: the truth, not an encoder).
  const CmdResult truth = run(station.ctl() + "echo meridian/sim/truth --count 1 --json --timeout 5");
  const auto at = truth.out.find('{');
  ASSERT_NE(at, std::string::npos) << truth.out;
  const json t = json::parse(truth.out.substr(at, truth.out.find('\n', at) - at));
  EXPECT_NEAR(t["axis"][0]["angle_rad"].get<double>(), 10 * M_PI / 180, 1e-4) << t.dump();
  EXPECT_NEAR(t["axis"][1]["angle_rad"].get<double>(), 20 * M_PI / 180, 1e-4) << t.dump();
  // The gateway connects and is served; a second controller is refused, the gateway's link stays up.
  station.start("meridian-gateway", {"--port", std::to_string(port)});
  ASSERT_TRUE(
      eventually(15, [&] { return read_text(sim_log).find("gateway connected") != std::string::npos; }));
  const std::string gateway_log_before = read_text(station.dir / "meridian-gateway.log");
  std::string err;
  const int second = meridian::hwlink::connect_tcp("127.0.0.1", port, 2000, err);
  ASSERT_GE(second, 0) << err;
  EXPECT_TRUE(eventually(5, [&] {
    return read_text(sim_log).find("a second controller connected") != std::string::npos;
  })) << read_text(sim_log);
  ::close(second);
  std::this_thread::sleep_for(std::chrono::seconds(1));
  EXPECT_EQ(read_text(station.dir / "meridian-gateway.log").find("link", gateway_log_before.size()),
            std::string::npos)
      << read_text(station.dir / "meridian-gateway.log");
  CmdResult st;  // a status of 2 s on a busy machine may not yet have heard the gateway
  EXPECT_TRUE(eventually(10, [&] {
    st = run(station.ctl() + "status --json --wait 2");
    return st.out.find("hardware link up") != std::string::npos;
  })) << st.out;
}

TEST(Hostile, TheSimServesTheControllerThatReplacedOneThatLeftWhileTimeStoodStill) {
  // A lockstep sim held at tick 0 reads nothing from its controller. A gateway restarted then (the
  // scenario runner's repair of a secure start does so) must be served: before, the sim kept the one that
  // had left, refused the new one as a second controller, and the first ticks went unanswered.
  LocalStation station("hostile-replaced");
  const auto port = meridian::launch::free_tcp_port();
  station.start("meridian-sim", {"--clock", "sim", "--port", std::to_string(port), "--wait-start"});
  const fs::path sim_log = station.dir / "meridian-sim.log";
  ASSERT_TRUE(eventually(10, [&] {
    return read_text(sim_log).find("hardware side on") != std::string::npos;
  })) << read_text(sim_log);
  auto hello_from_sim = [&](meridian::hwlink::Connection& c) {
    meridian::hw::FromHardware m;
    const auto r = c.receive(m, 5000);
    return r == meridian::hwlink::ReadResult::kMessage && m.has_hello();
  };
  for (int k = 1; k <= 3; ++k) {
    SCOPED_TRACE("controller " + std::to_string(k));
    std::string err;
    const int fd = meridian::hwlink::connect_tcp("127.0.0.1", port, 2000, err);
    ASSERT_GE(fd, 0) << err;
    meridian::hwlink::Connection c(fd);
    ASSERT_TRUE(hello_from_sim(c)) << read_text(sim_log);
    // Each leaves with a drive unread: a peer gone is seen whatever it left in the pipe.
    meridian::hw::ToHardware d;
    d.mutable_drive()->set_answers_tick(0);
    ASSERT_TRUE(c.send(d));
  }
  EXPECT_TRUE(eventually(5, [&] {
    return count_of(read_text(sim_log), "closed by peer while time stood still") == 3;
  })) << read_text(sim_log);
  const std::string log = read_text(sim_log);
  EXPECT_EQ(count_of(log, "gateway connected at tick 0"), 3u) << log;
  EXPECT_EQ(log.find("a second controller"), std::string::npos) << log;
}

TEST(Hostile, ARestartedServoNeverExecutesACommandItWasNotThereFor) {
  // The command class is never replayed: a servo killed and started again, or one that joins late, comes
  // up in STANDBY and stays there though the writer of an earlier MANUAL_RATE is still alive and its
  // command still in that writer's history; it answers none of the old commands.
  LocalStation station("hostile-replay");
  const std::string port = std::to_string(meridian::launch::free_tcp_port());
  station.start("meridian-sim", {"--clock", "real", "--port", port, "--initial-deg", "10", "20"});
  station.start("meridian-gateway", {"--port", port});
  auto& servo = station.start("meridian-servo", {"--clock", "real"});
  Peer peer(station.lease.domain());
  auto status = peer.p.reader<topic::ServoStatus>();
  auto truth = peer.p.reader<topic::SimTruth>();
  // A rate that would move both axes by degrees within the test, accepted and in effect.
  std::pair<int, std::string> a;
  ASSERT_TRUE(eventually(30,
                         [&] {
                           a = peer.ask(peer.mode, peer.mode_ack, mode(msg::MODE_MANUAL_RATE, 0.01, -0.01),
                                        2);
                           return a.first == msg::ACK_ACCEPTED || a.first == msg::ACK_DONE;
                         }))
      << a.second << read_text(station.dir / "meridian-servo.log");
  const std::uint64_t old_seq = peer.seq;
  ASSERT_TRUE(eventually(5, [&] {
    msg::ServoStatus s;
    bool rate = false;
    while (status.take(s)) rate = s.mode() == msg::MODE_MANUAL_RATE;
    return rate;
  }));
  auto angles = [&] {
    msg::SimTruth t;
    std::array<double, 2> out{NAN, NAN};
    while (truth.take(t))
      for (std::size_t i = 0; i < 2; ++i) out[i] = t.axis()[i].angle_rad();
    return out;
  };
  servo.signal(SIGKILL);
  ASSERT_TRUE(eventually(5, [&] { return !servo.alive(); }));
  // Braked by the hardware's watchdog with no servo: where the axes stand now is where they must stay.
  std::this_thread::sleep_for(std::chrono::seconds(2));
  {
    msg::ServoStatus s;  // what the killed servo wrote is not the new one's
    while (status.take(s)) {
    }
  }
  const std::array<double, 2> at_restart = angles();  // the newest truth: braked, standing
  servo.start();
  ASSERT_TRUE(std::isfinite(at_restart[0]));
  // Ten seconds of the new servo: STANDBY only, no ack of the old command, the axes where they stood.
  std::set<int> modes;
  std::vector<std::uint64_t> answered;
  double moved = 0;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    msg::ServoStatus s;
    while (status.take(s)) modes.insert(static_cast<int>(s.mode()));
    msg::CommandAck ack;
    while (peer.mode_ack.take(ack)) answered.push_back(ack.command_seq());
    const auto now = angles();
    for (std::size_t i = 0; i < 2; ++i)
      if (std::isfinite(now[i])) moved = std::max(moved, std::abs(now[i] - at_restart[i]));
  }
  EXPECT_EQ(modes, std::set<int>{msg::MODE_STANDBY});
  EXPECT_EQ(std::count(answered.begin(), answered.end(), old_seq), 0) << "the old command was answered again";
  EXPECT_LT(moved, 1e-4);
  // The log is appended to across starts: the old command was taken once, by the first servo.
  const std::string log = read_text(station.dir / "meridian-servo.log");
  EXPECT_EQ(count_of(log, "command " + std::to_string(old_seq) + " from"), 1u) << log;
}
