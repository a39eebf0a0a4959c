// meridian-augment: the augmentation filter (1972 report, section 4.5) between the autotrack service's
// track error and the servo, which adds the correction to the pointing command in AUGMENT.
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <chrono>
#include <cmath>

#include "augment_core.hpp"
#include "config/station.hpp"
#include "dds/service.hpp"
#include "servoPubSubTypes.h"
#include "time/loop_stats.hpp"
#include "trackPubSubTypes.h"

namespace {
using namespace std::chrono_literals;
namespace msg = meridian::msg;
namespace topic = meridian::dds::topic;
using meridian::dds::QosClass;
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"meridian-augment: program-track correction from the filtered track error"};
  std::string station_path;
  int domain = -1;
  double rate_hz = 0.0;
  app.add_option("--station", station_path, "station file")->required();
  app.add_option("--domain", domain, "DDS domain (default: the station file's)");
  app.add_option("--rate-hz", rate_hz, "servo rate the filter is discretised at (default: the station's)");
  CLI11_PARSE(app, argc, argv);
  meridian::dds::install_stop_handlers();
  try {
    const auto station = meridian::config::load_station(station_path);
    const auto& s = station.station;
    const auto d = domain >= 0 ? static_cast<std::uint32_t>(domain) : s.dds().domain();
    const std::string antenna = s.name();
    const double period = 1.0 / (rate_hz > 0 ? rate_hz : s.servo().rate_hz());
    const double kf = s.augment().crossover_rad_s() / 10.0;
    const double limit = s.augment().correction_limit_deg() * meridian::config::kDegToRad;
    std::array<meridian::augment::AugmentFilter, 2> filter{
        meridian::augment::AugmentFilter(kf, period, limit),
        meridian::augment::AugmentFilter(kf, period, limit)};
    meridian::time::RealClock clock;
    meridian::dds::Participant p(station.profiles_path, d, "meridian-augment");
    auto errors = p.reader<msg::TrackErrorPubSubType>(topic::kTrackError, QosClass::kControl);
    auto status = p.reader<msg::ServoStatusPubSubType>(topic::kServoStatus, QosClass::kTelemetry);
    auto writer = p.writer<msg::CorrectionPubSubType>(topic::kCorrection, QosClass::kControl);
    meridian::dds::ServiceStateWriter state(p, antenna, "meridian-augment", clock);
    state.set(msg::SERVICE_STANDBY, "frozen: servo not in AUGMENT");
    spdlog::info("meridian-augment: {} domain {} K_f {:.4f} rad/s at {:.1f} Hz", antenna, d, kf,
                 1.0 / period);
    msg::Correction c;
    c.antenna(antenna);
    bool augmenting = false;
    meridian::time::DurationSamples compute;  // track error taken -> correction written
    while (!meridian::dds::stop_requested()) {
      msg::ServoStatus st;
      while (status.take(st))
        if (st.antenna() == antenna) augmenting = st.mode() == msg::MODE_AUGMENT;
      if (!errors.wait(50ms)) continue;
      msg::TrackError e;
      while (errors.take(e)) {
        if (e.antenna() != antenna) continue;
        const auto started = std::chrono::steady_clock::now();
        while (status.take(st))
          if (st.antenna() == antenna) augmenting = st.mode() == msg::MODE_AUGMENT;
        const bool integrate = augmenting && e.valid();
        for (std::size_t i = 0; i < 2; ++i) {
          c.correction_rad()[i] = filter[i].step(e.error_rad()[i], integrate);
          c.rate_rad_s()[i] = integrate ? filter[i].rate() : 0.0;
        }
        c.tai_ns(e.tai_ns());
        c.seq(c.seq() + 1);
        c.tick(e.tick());
        c.valid(std::isfinite(c.correction_rad()[0]) && std::isfinite(c.correction_rad()[1]));
        c.frozen(!integrate);
        writer.write(c);
        compute.add(std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count());
        state.set(integrate ? msg::SERVICE_ENABLED : msg::SERVICE_STANDBY,
                  integrate ? "integrating"
                            : (augmenting ? "frozen: track error invalid" : "frozen: servo not in AUGMENT"));
      }
    }
    state.set(msg::SERVICE_STOPPED, "stopped");
    spdlog::info("track error -> correction: {}", compute.json());
    return 0;
  } catch (const std::exception& e) {
    spdlog::error("meridian-augment: {}", e.what());
    return 1;
  }
}
