// Pointing node.
#include "pointing_node.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <thread>

#include "clockPubSubTypes.h"
#include "dds/ack.hpp"
#include "hardwarePubSubTypes.h"
#include "pointingPubSubTypes.h"
#include "pointing_core.hpp"
#include "predictPubSubTypes.h"
#include "time/clock.hpp"
#include "time/loop_stats.hpp"

#include <fstream>

namespace meridian::pointing {

using namespace std::chrono_literals;
namespace msg = meridian::msg;
namespace topic = meridian::dds::topic;
namespace fields = meridian::dds::fields;

namespace {
msg::PlanStrategy wire_strategy(Strategy s) {
  switch (s) {
    case Strategy::kDirect:
      return msg::STRATEGY_DIRECT;
    case Strategy::kPassThrough:
      return msg::STRATEGY_PASS_THROUGH;
    case Strategy::kFlip:
      return msg::STRATEGY_FLIP;
  }
  return msg::STRATEGY_NONE;
}
static_assert(static_cast<int>(msg::SEVERITY_SERIOUS) == static_cast<int>(Severity::kSerious));
static_assert(static_cast<int>(msg::PLAN_LIMIT) == static_cast<int>(EventCode::kLimit));
static_assert(static_cast<int>(msg::PLAN_END) == static_cast<int>(EventCode::kEnd));
static_assert(static_cast<int>(msg::PLAN_XY_KEYHOLE) == static_cast<int>(EventCode::kXyKeyhole));
}  // namespace

struct PointingNode::Impl {
  meridian::node::Node& node;
  std::string antenna;
  PointingCore core;
  meridian::dds::Reader<msg::PredictTable> table_reader;
  meridian::dds::Reader<msg::Encoder> encoder_reader;
  meridian::dds::Reader<msg::PointingRequest> request_reader;
  meridian::dds::Writer<msg::AxisCommand> command_writer;
  meridian::dds::Writer<msg::PointingState> state_writer;
  meridian::node::AlarmWriter alarms;
  meridian::dds::AckWriter acks;
  msg::AxisCommand command{};
  msg::PointingState pstate{};
  std::vector<std::string> raised;      // alarm codes of the current plan
  std::string follow;                   // "" = any table
  msg::TargetRequest active_request{};  // behind the plan: published for a restarted predict service
  std::uint64_t table_request_seq = 0;
  double axis1_now = 0.0;
  std::uint64_t non_finite = 0;
  std::vector<msg::PointingRequest> pending;  // scheduled requests

  explicit Impl(meridian::node::Node& n)
      : node(n),
        antenna(n.antenna()),
        core(PointingParams::from_station(n.station())),
        table_reader(n.participant().reader<topic::PredictTable>()),
        encoder_reader(n.participant().reader<topic::Encoder>()),
        request_reader(n.participant().reader<topic::PointingRequest>()),
        command_writer(n.participant().writer<topic::PointingCommand>()),
        state_writer(n.participant().writer<topic::PointingState>()),
        alarms(n.participant(), n.antenna(), "meridian-pointing"),
        acks(meridian::dds::AckWriter::make<topic::PointingAck, topic::PointingRequest>(n.participant(),
                                                                                        n.antenna())) {
    n.waiter().add(table_reader).add(request_reader);
    command.antenna(antenna);
    pstate.antenna(antenna);
  }

  meridian::time::TaiNs now() const { return node.clock().now(); }

  void alarm(const std::string& code, msg::Severity severity, bool active, const std::string& text,
             meridian::time::TaiNs from = 0, meridian::time::TaiNs to = 0) {
    alarms.set(code, active, severity, text, now(), from, to);
  }

  void publish_state() {
    pstate.tai_ns(now());
    pstate.seq(pstate.seq() + 1);
    const PassPlan* p = core.plan();
    pstate.target(p ? p->target : "");
    pstate.follow(follow);
    pstate.table_request_seq(table_request_seq);
    pstate.plan_from_tai_ns(p ? p->t0() : 0);
    pstate.plan_to_tai_ns(p ? p->t_end() : 0);
    pstate.strategy(p ? wire_strategy(p->strategy) : msg::STRATEGY_NONE);
    pstate.wrap_turns(p ? p->wrap_turns : 0);
    pstate.culmination_el_rad(p ? p->max_el_rad : 0.0);
    pstate.culmination_tai_ns(p ? p->culmination : 0);
    pstate.planned_error_max_rad(p ? p->planned_error_max_rad : 0.0);
    pstate.feasible(p ? p->feasible : false);
    pstate.time_bias_s(core.time_bias_s());
    pstate.position_bias_rad({core.position_bias()[0], core.position_bias()[1]});
    pstate.scanning(core.scanning());
    pstate.scan_velocity_rad_s(core.scan_velocity());
    pstate.scan_radius_rad(core.scan_radius());
    pstate.events().clear();
    if (p) {
      for (const auto& e : p->events) {
        if (pstate.events().size() >= 64) break;
        msg::PointingEvent pe;
        pe.severity(static_cast<msg::Severity>(static_cast<int>(e.severity)));
        pe.code(static_cast<msg::PlanEventCode>(static_cast<int>(e.code)));
        pe.text(e.text);
        pe.from_tai_ns(e.from);
        pe.to_tai_ns(e.to);
        pstate.events().push_back(pe);
      }
    }
    pstate.request(p ? active_request : msg::TargetRequest{});
    state_writer.write(pstate);
  }

  void replan_alarms() {
    for (const auto& code : raised) alarm(code, msg::SEVERITY_INFO, false, "cleared: new plan");
    raised.clear();
    const PassPlan* p = core.plan();
    if (!p) return;
    int i = 0;
    for (const auto& e : p->events) {
      spdlog::log(e.severity == Severity::kInfo ? spdlog::level::info : spdlog::level::warn,
                  "plan {}: {} {} ({} .. {})", p->target, event_code_name(e.code), e.text,
                  meridian::time::iso_utc(e.from), meridian::time::iso_utc(e.to));
      if (e.severity == Severity::kInfo) continue;
      const std::string code = std::string("pointing.") + event_code_name(e.code) + "." + std::to_string(i++);
      alarm(code, static_cast<msg::Severity>(static_cast<int>(e.severity)), true, p->target + ": " + e.text,
            e.from, e.to);
      raised.push_back(code);
    }
  }

  void take_encoder() {
    msg::Encoder e;
    while (encoder_reader.take(e)) {
      if (e.antenna() != antenna || !e.axis()[0].available() || !std::isfinite(e.axis()[0].angle_rad()))
        continue;
      axis1_now = e.axis()[0].angle_rad();
    }
  }

  void load_table(const msg::PredictTable& t) {
    // The same table again (a restarted predict service resuming the request pointing keeps): the plan
    // in flight stays.
    if (core.plan() && t.request_seq() == table_request_seq && t.target() == core.plan()->target &&
        t.rows().size() == core.plan()->size()) {
      spdlog::info("predict table {} for {} is the one flown (request {}): plan kept", t.seq(), t.target(),
                   t.request_seq());
      return;
    }
    std::vector<TableRow> rows;
    rows.reserve(t.rows().size());
    for (const auto& r : t.rows()) rows.push_back({r.tai_ns(), r.az_rad(), r.el_rad()});
    const std::string why = core.load(t.target(), rows, t.refracted(), axis1_now, now());
    if (!why.empty()) {
      spdlog::warn("predict table {} refused: {}", t.seq(), why);
      alarm("pointing.table", msg::SEVERITY_SERIOUS, true, why);
      raised.push_back("pointing.table");
      return;
    }
    table_request_seq = t.request_seq();
    active_request = t.request();
    const PassPlan* p = core.plan();
    spdlog::info("planned {}: {} rows from {}, {}, wrap {} turns, culmination {:.2f} deg at {}, feasible {}",
                 p->target, p->size(), meridian::time::iso_utc(p->t0()), strategy_name(p->strategy),
                 p->wrap_turns, p->max_el_rad * 57.29577951308232, meridian::time::iso_utc(p->culmination),
                 p->feasible);
    replan_alarms();
    publish_state();
  }

  void take_tables() {
    msg::PredictTable t;
    while (table_reader.take(t)) {
      if (t.antenna() != antenna) continue;
      if (!follow.empty() && t.target() != follow) {
        spdlog::info("predict table for {} ignored: following {}", t.target(), follow);
        continue;
      }
      load_table(t);
    }
  }

  void take_requests() {
    msg::PointingRequest r;
    while (request_reader.take(r)) {
      if (r.antenna() != antenna) {
        acks.send(now(), r.seq(), msg::ACK_REJECTED,
                  "request for antenna " + fields::quoted(r.antenna()) + ", this is '" + antenna + "'");
        continue;
      }
      if (r.at_tai_ns() > now()) {
        // Scheduled in station time (a lockstep scenario's requests arrive before time starts).
        acks.send(now(), r.seq(), msg::ACK_ACCEPTED,
                  "scheduled at " + meridian::time::iso_utc(r.at_tai_ns()));
        pending.push_back(r);
        continue;
      }
      apply(r);
    }
  }

  /// Scheduled requests whose time has come, in time order.
  void apply_due() {
    std::stable_sort(pending.begin(), pending.end(),
                     [](const msg::PointingRequest& a, const msg::PointingRequest& b) {
                       return a.at_tai_ns() < b.at_tai_ns();
                     });
    while (!pending.empty() && pending.front().at_tai_ns() <= now()) {
      apply(pending.front());
      pending.erase(pending.begin());
    }
  }

  void apply(const msg::PointingRequest& r) {
    auto ack = [&](msg::AckStatus st, const std::string& why) { acks.send(now(), r.seq(), st, why); };
    const double v0 = r.value()[0], v1 = r.value()[1];
    if (const std::string why =
            fields::first_of(fields::not_finite("value[0]", v0), fields::not_finite("value[1]", v1),
                             fields::too_long("target", r.target()));
        !why.empty()) {
      ack(msg::ACK_REJECTED, why);
      return;
    }
    switch (r.action()) {
      case msg::POINTING_FOLLOW:
        follow = r.target();
        ack(msg::ACK_DONE, follow.empty() ? "following any predict table" : "following " + follow);
        break;
      case msg::POINTING_RELEASE:
        core.clear();
        replan_alarms();
        ack(msg::ACK_DONE, "plan released");
        break;
      case msg::POINTING_TIME_BIAS:
        if (const std::string why = fields::outside("value[0]", v0, -600, 600, "s"); !why.empty()) {
          ack(msg::ACK_REJECTED, "time bias: " + why);
          return;
        }
        core.set_time_bias(v0);
        ack(msg::ACK_DONE, "time bias " + std::to_string(v0) + " s");
        break;
      case msg::POINTING_POSITION_BIAS:
        if (const std::string why = fields::first_of(fields::outside("value[0]", v0, -0.0873, 0.0873, "rad"),
                                                     fields::outside("value[1]", v1, -0.0873, 0.0873, "rad"));
            !why.empty()) {
          ack(msg::ACK_REJECTED, "position bias (at most 5 deg): " + why);
          return;
        }
        core.set_position_bias(v0, v1);
        ack(msg::ACK_DONE, "position bias set");
        break;
      case msg::POINTING_SCAN_START: {
        const std::string why = core.start_scan(now(), v0, v1);
        if (!why.empty()) {
          ack(msg::ACK_REJECTED, why);
          return;
        }
        ack(msg::ACK_DONE, "spiral scan started");
        break;
      }
      case msg::POINTING_SCAN_STOP:
        core.stop_scan();
        ack(msg::ACK_DONE, "scan stopped");
        break;
      default:
        ack(msg::ACK_REJECTED,
            "action " + std::to_string(static_cast<int>(r.action())) + " is not a pointing action");
        return;
    }
    publish_state();
  }

  void iterate(std::uint64_t tick) {
    node.stats().begin();
    take_tables();
    take_requests();
    apply_due();
    take_encoder();
    const bool was_scanning = core.scanning();
    const Demand d = core.step(now());
    if (was_scanning && !core.scanning()) publish_state();
    bool finite = true;
    for (const auto& a : d.axis)
      finite = finite && std::isfinite(a.position_rad) && std::isfinite(a.velocity_rad_s) &&
               std::isfinite(a.accel_rad_s2);
    command.tai_ns(now());
    command.seq(command.seq() + 1);
    command.tick(tick);
    command.valid(d.valid && finite);
    command.tracking(d.tracking);
    command.scanning(d.scanning);
    command.limited(d.limited);
    command.target(core.plan() ? core.plan()->target : "");
    command.time_bias_s(core.time_bias_s());
    command.position_bias_rad(core.position_bias());
    for (std::size_t i = 0; i < 2; ++i) {
      auto& a = command.axis()[i];
      a.position_rad(finite ? d.axis[i].position_rad : 0.0);
      a.velocity_rad_s(finite ? d.axis[i].velocity_rad_s : 0.0);
      a.accel_rad_s2(finite ? d.axis[i].accel_rad_s2 : 0.0);
    }
    if (!finite && ++non_finite % 100 == 1)
      spdlog::error("non-finite pointing command withheld ({})", non_finite);
    command_writer.write(command);
    node.stats().end();
    node.state().set(d.valid ? msg::SERVICE_ENABLED : msg::SERVICE_STANDBY,
                     d.valid ? (d.tracking ? "tracking " : "holding for ") + command.target() : "no plan");
    node.stats().maybe_publish();
  }

  int run() {
    node.state().set(msg::SERVICE_STANDBY, "no plan");
    publish_state();
    // Every tick (lockstep: each meridian/clock tick; real time: the loop rate) one command. Tables and
    // requests are taken while waiting too, so that a plan exists before time starts.
    meridian::node::Tick tk;
    auto on_wake = [&] {
      take_tables();
      take_requests();
      return false;
    };
    while (node.clock().next(tk, node.waiter(), on_wake)) iterate(tk.k);
    node.stats().set_extra("non_finite", std::to_string(non_finite));
    return 0;
  }
};

PointingNode::PointingNode(meridian::node::Node& node) : impl_(std::make_unique<Impl>(node)) {}
PointingNode::~PointingNode() = default;
int PointingNode::run() { return impl_->run(); }

}  // namespace meridian::pointing
