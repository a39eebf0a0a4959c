// Predict node: one request at a time on the loop thread; a refused request leaves the active table.
#include "predict_node.hpp"

#include <spdlog/spdlog.h>

#include <chrono>

#include "dds/ack.hpp"
#include "predict_core.hpp"
#include "predict_wire.hpp"

namespace meridian::predict {

using namespace std::chrono_literals;
namespace msg = meridian::msg;
namespace topic = meridian::dds::topic;

struct PredictNode::Impl {
  meridian::node::Node& node;
  std::string antenna;
  meridian::astro::GeodeticSite site;
  meridian::astro::Weather weather;
  double mask_rad;
  meridian::astro::EnvInterpolation env_interpolation;
  double beamwidth_rad;  // the receiver's half-power width: 1.2 lambda / D
  meridian::dds::Reader<msg::TargetRequest> requests;
  meridian::dds::AckWriter acks;
  meridian::dds::Writer<msg::PredictTable> tables;
  meridian::dds::Reader<msg::PointingState> pointing_states;
  // The table as built and as published, kept from one request to the next at the largest a table can
  // be (kMaxRows), made and touched at start-up: a service that runs for months holds the same memory
  // whatever it is asked, and neither buffer is reallocated by a request.
  Table work;
  msg::PredictTable table;
  std::uint64_t table_seq = 0;
  bool answered = false;  // a request was answered (or resumed) since start

  Impl(meridian::node::Node& n, meridian::astro::EnvInterpolation how)
      : node(n),
        antenna(n.antenna()),
        requests(n.participant().reader<topic::PredictRequest>()),
        acks(meridian::dds::AckWriter::make<topic::PredictAck, topic::PredictRequest>(n.participant(),
                                                                                      n.antenna())),
        tables(n.participant().writer<topic::PredictTable>()),
        pointing_states(n.participant().reader<topic::PointingState>()) {
    const auto& s = n.station();
    site = {s.site().latitude_deg() * meridian::config::kDegToRad,
            s.site().longitude_deg() * meridian::config::kDegToRad, s.site().height_m()};
    const auto& w = s.weather();
    weather = {w.pressure_hpa(), w.temperature_c(), w.relative_humidity(), w.wavelength_um()};
    mask_rad = s.site().elevation_mask_deg() * meridian::config::kDegToRad;
    env_interpolation = how;
    beamwidth_rad = meridian::config::beamwidth_rad(s.receiver());
    spdlog::info(
        "meridian-predict: ENV vectors by the {} interpolation; a spacing that errs by more than {:.3f} deg "
        "(a tenth of the beam) is warned of",
        how == meridian::astro::EnvInterpolation::kVector ? "vector" : "angle (the 1972 report's)",
        0.1 * beamwidth_rad * meridian::config::kRadToDeg);
    n.waiter().add(requests).add(pointing_states);
    table.antenna(antenna);
    work.rows.resize(static_cast<std::size_t>(kMaxRows));
    work.rows.clear();
    table.rows().resize(static_cast<std::size_t>(kMaxRows));
    table.rows().clear();
  }

  void ack(const msg::TargetRequest& r, msg::AckStatus st, const std::string& why) {
    acks.send(node.clock().now(), r.seq(), st, why);
  }

  /// A restarted predict service has forgotten its target: the pointing service keeps the request behind
  /// the plan it flies on the state class, and this resumes it (once, before any new request).
  void resume_from_pointing() {
    msg::PointingState ps;
    while (pointing_states.take(ps)) {
      if (answered || ps.antenna() != antenna || ps.target().empty() || ps.request().seq() == 0) continue;
      spdlog::info("resuming the target the pointing service flies: {} (request {})", ps.target(),
                   ps.request().seq());
      handle(ps.request(), true);
    }
  }

  void handle(const msg::TargetRequest& r, bool resumed = false) {
    answered = true;
    if (!resumed) ack(r, msg::ACK_ACCEPTED, "computing");
    Table& out = work;
    // "Now" is the asker's station time (the request's stamp): a table wholly before it is refused.
    Request req = from_wire(r);
    req.env_interpolation = env_interpolation;
    req.beamwidth_rad = beamwidth_rad;
    const std::string why = build_table(req, site, out, weather, mask_rad, r.tai_ns());
    if (!why.empty()) {
      spdlog::warn("target request {} refused: {}", r.seq(), why);
      ack(r, msg::ACK_REJECTED, why);  // the active table, if any, stays as it was
      return;
    }
    table.tai_ns(node.clock().now());
    table.seq(++table_seq);
    table.request_seq(r.seq());
    table.request(r);
    table.target(out.target);
    table.kind(r.kind());
    table.refracted(
        r.kind() == msg::TARGET_FIXED_AZEL || r.kind() == msg::TARGET_FIXED_XY ||
        ((r.kind() == msg::TARGET_STAR || r.kind() == msg::TARGET_SUN || r.kind() == msg::TARGET_MOON) &&
         weather.pressure_hpa > 0.0));
    table.rows().clear();
    for (const auto& row : out.rows) {
      msg::PredictRow pr;
      pr.tai_ns(row.tai);
      pr.az_rad(row.az_rad);
      pr.el_rad(row.el_rad);
      pr.x_rad(row.x_rad);
      pr.y_rad(row.y_rad);
      pr.range_km(row.range_km);
      pr.range_rate_km_s(row.range_rate_km_s);
      table.rows().push_back(pr);
    }
    if (!tables.write(table)) {
      ack(r, msg::ACK_REJECTED, "DDS refused the table");
      return;
    }
    node.state().set(msg::SERVICE_ENABLED, (resumed ? "target (resumed) " : "target ") + out.target);
    if (resumed) return;
    if (!out.warning.empty()) spdlog::warn("target request {}: {}", r.seq(), out.warning);
    ack(r, msg::ACK_DONE,
        "table of " + std::to_string(out.rows.size()) + " rows for " + out.target +
            (out.warning.empty() ? "" : "; warning: " + out.warning));
  }

  int run() {
    node.state().set(msg::SERVICE_STANDBY, "no target");
    node.run_on_samples(
        node.waiter(), requests, [&] { resume_from_pointing(); },
        [&](const msg::TargetRequest& r) {
          node.stats().begin();
          handle(r);
          node.stats().end();
          node.stats().maybe_publish(true);
        });
    return 0;
  }
};

PredictNode::PredictNode(meridian::node::Node& node, meridian::astro::EnvInterpolation how)
    : impl_(std::make_unique<Impl>(node, how)) {}
PredictNode::~PredictNode() = default;
int PredictNode::run() { return impl_->run(); }

}  // namespace meridian::predict
