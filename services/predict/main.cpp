// meridian-predict: target requests in, the active target's 1 s predict table out (state class, so a
// late-joining pointing service gets it). The loop runs on its own thread of control, not in callbacks.
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <chrono>

#include "commonPubSubTypes.h"
#include "config/station.hpp"
#include "dds/service.hpp"
#include "predictPubSubTypes.h"
#include "predict_core.hpp"

namespace {
using namespace std::chrono_literals;
namespace msg = meridian::msg;
namespace topic = meridian::dds::topic;
using meridian::dds::QosClass;
static_assert(static_cast<int>(msg::TARGET_TLE) == static_cast<int>(meridian::predict::TargetKind::kTle));
static_assert(static_cast<int>(msg::TARGET_MOON) == static_cast<int>(meridian::predict::TargetKind::kMoon));
static_assert(static_cast<int>(msg::TARGET_FIXED_XY) ==
              static_cast<int>(meridian::predict::TargetKind::kFixedXy));
static_assert(static_cast<int>(msg::TARGET_CIRCULAR) ==
              static_cast<int>(meridian::predict::TargetKind::kCircular));
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"meridian-predict: predict tables for the station's targets"};
  std::string station_path;
  int domain = -1;
  app.add_option("--station", station_path, "station file")->required();
  app.add_option("--domain", domain, "DDS domain (default: the station file's)");
  CLI11_PARSE(app, argc, argv);
  meridian::dds::install_stop_handlers();
  try {
    const auto station = meridian::config::load_station(station_path);
    const auto d = domain >= 0 ? static_cast<std::uint32_t>(domain) : station.station.dds().domain();
    const std::string antenna = station.station.name();
    const meridian::astro::GeodeticSite site{
        station.station.site().latitude_deg() * meridian::config::kDegToRad,
        station.station.site().longitude_deg() * meridian::config::kDegToRad,
        station.station.site().height_m()};
    const auto& w = station.station.weather();
    const meridian::astro::Weather weather{w.pressure_hpa(), w.temperature_c(), w.relative_humidity(),
                                           w.wavelength_um()};
    const double mask = station.station.site().elevation_mask_deg() * meridian::config::kDegToRad;
    meridian::time::RealClock clock;
    meridian::dds::Participant p(station.profiles_path, d, "meridian-predict");
    auto requests = p.reader<msg::TargetRequestPubSubType>(topic::kPredictRequest, QosClass::kCommand);
    meridian::dds::AckWriter acks(p, topic::kPredictAck, antenna, topic::kPredictRequest);
    auto tables = p.writer<msg::PredictTablePubSubType>(topic::kPredictTable, QosClass::kState);
    meridian::dds::ServiceStateWriter state(p, antenna, "meridian-predict", clock);
    state.set(msg::SERVICE_STANDBY, "no target");
    spdlog::info("meridian-predict: {} domain {}", antenna, d);
    std::uint64_t table_seq = 0;
    auto ack = [&](const msg::TargetRequest& r, msg::AckStatus st, const std::string& why) {
      acks.send(clock.now(), r.seq(), st, why);
    };
    msg::PredictTable table;
    table.antenna(antenna);
    while (!meridian::dds::stop_requested()) {
      if (!requests.wait(200ms)) continue;
      msg::TargetRequest r;
      while (requests.take(r)) {
        if (r.antenna() != antenna) {
          ack(r, msg::ACK_REJECTED, "request for antenna '" + r.antenna() + "', this is '" + antenna + "'");
          continue;
        }
        ack(r, msg::ACK_ACCEPTED, "computing");
        meridian::predict::Request req;
        req.kind = static_cast<meridian::predict::TargetKind>(static_cast<int>(r.kind()));
        req.name = r.name();
        req.text = r.text();
        req.norad = r.norad();
        req.ra_rad = r.ra_rad();
        req.dec_rad = r.dec_rad();
        req.fixed1_rad = r.fixed1_rad();
        req.fixed2_rad = r.fixed2_rad();
        req.circular.height_km = r.circular_height_km();
        req.circular.cross_track_km = r.circular_cross_track_km();
        req.circular.track_az_rad = r.circular_track_az_rad();
        req.circular.tca = r.circular_tca_tai_ns();
        req.from = r.from_tai_ns();
        req.to = r.to_tai_ns();
        meridian::predict::Table out;
        const std::string why = meridian::predict::build_table(req, site, out, weather, mask);
        if (!why.empty()) {
          spdlog::warn("target request {} refused: {}", r.seq(), why);
          ack(r, msg::ACK_REJECTED, why);  // the active table, if any, stays as it was
          continue;
        }
        table.tai_ns(clock.now());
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
          continue;
        }
        state.set(msg::SERVICE_ENABLED, "target " + out.target);
        ack(r, msg::ACK_DONE, "table of " + std::to_string(out.rows.size()) + " rows for " + out.target);
      }
    }
    state.set(msg::SERVICE_STOPPED, "stopped");
    return 0;
  } catch (const std::exception& e) {
    spdlog::error("meridian-predict: {}", e.what());
    return 1;
  }
}
