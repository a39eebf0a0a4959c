// Predict node: one request at a time on the loop thread; a refused request leaves the active table.
#include "predict_node.hpp"

#include <spdlog/spdlog.h>

#include <chrono>

#include "dds/ack.hpp"
#include "predict_core.hpp"

namespace meridian::predict {

using namespace std::chrono_literals;
namespace msg = meridian::msg;
namespace topic = meridian::dds::topic;

static_assert(static_cast<int>(msg::TARGET_TLE) == static_cast<int>(TargetKind::kTle));
static_assert(static_cast<int>(msg::TARGET_MOON) == static_cast<int>(TargetKind::kMoon));
static_assert(static_cast<int>(msg::TARGET_FIXED_XY) == static_cast<int>(TargetKind::kFixedXy));
static_assert(static_cast<int>(msg::TARGET_CIRCULAR) == static_cast<int>(TargetKind::kCircular));

struct PredictNode::Impl {
  meridian::node::Node& node;
  std::string antenna;
  meridian::astro::GeodeticSite site;
  meridian::astro::Weather weather;
  double mask_rad;
  meridian::dds::Reader<msg::TargetRequest> requests;
  meridian::dds::AckWriter acks;
  meridian::dds::Writer<msg::PredictTable> tables;
  msg::PredictTable table;
  std::uint64_t table_seq = 0;

  explicit Impl(meridian::node::Node& n)
      : node(n),
        antenna(n.antenna()),
        requests(n.participant().reader<topic::PredictRequest>()),
        acks(meridian::dds::AckWriter::make<topic::PredictAck, topic::PredictRequest>(n.participant(), n.antenna())),
        tables(n.participant().writer<topic::PredictTable>()) {
    const auto& s = n.station();
    site = {s.site().latitude_deg() * meridian::config::kDegToRad,
            s.site().longitude_deg() * meridian::config::kDegToRad, s.site().height_m()};
    const auto& w = s.weather();
    weather = {w.pressure_hpa(), w.temperature_c(), w.relative_humidity(), w.wavelength_um()};
    mask_rad = s.site().elevation_mask_deg() * meridian::config::kDegToRad;
    n.waiter().add(requests);
    table.antenna(antenna);
  }

  void ack(const msg::TargetRequest& r, msg::AckStatus st, const std::string& why) {
    acks.send(node.clock().now(), r.seq(), st, why);
  }

  static Request to_core(const msg::TargetRequest& r) {
    Request req;
    req.kind = static_cast<TargetKind>(static_cast<int>(r.kind()));
    req.name = r.name();
    req.text = r.text();
    req.norad = r.norad();
    req.ra_rad = r.ra_rad();
    req.dec_rad = r.dec_rad();
    req.pm_ra_rad_yr = r.pm_ra_rad_yr();
    req.pm_dec_rad_yr = r.pm_dec_rad_yr();
    req.fixed1_rad = r.fixed1_rad();
    req.fixed2_rad = r.fixed2_rad();
    req.circular.height_km = r.circular_height_km();
    req.circular.cross_track_km = r.circular_cross_track_km();
    req.circular.track_az_rad = r.circular_track_az_rad();
    req.circular.tca = r.circular_tca_tai_ns();
    req.from = r.from_tai_ns();
    req.to = r.to_tai_ns();
    return req;
  }

  void handle(const msg::TargetRequest& r) {
    if (r.antenna() != antenna) {
      ack(r, msg::ACK_REJECTED, "request for antenna '" + r.antenna() + "', this is '" + antenna + "'");
      return;
    }
    ack(r, msg::ACK_ACCEPTED, "computing");
    Table out;
    const std::string why = build_table(to_core(r), site, out, weather, mask_rad);
    if (!why.empty()) {
      spdlog::warn("target request {} refused: {}", r.seq(), why);
      ack(r, msg::ACK_REJECTED, why);  // the active table, if any, stays as it was
      return;
    }
    table.tai_ns(node.clock().now());
    table.seq(++table_seq);
    table.request_seq(r.seq());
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
    node.state().set(msg::SERVICE_ENABLED, "target " + out.target);
    ack(r, msg::ACK_DONE, "table of " + std::to_string(out.rows.size()) + " rows for " + out.target);
  }

  int run() {
    node.state().set(msg::SERVICE_STANDBY, "no target");
    while (!meridian::node::stop_requested()) {
      msg::TargetRequest r;
      bool any = false;
      while (requests.take(r)) {
        any = true;
        node.stats().begin();
        handle(r);
        node.stats().end();
      }
      if (any) node.stats().maybe_publish(true);
      node.waiter().wait_for(1s);
    }
    return 0;
  }
};

PredictNode::PredictNode(meridian::node::Node& node) : impl_(std::make_unique<Impl>(node)) {}
PredictNode::~PredictNode() = default;
int PredictNode::run() { return impl_->run(); }

}  // namespace meridian::predict
